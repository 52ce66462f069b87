#!/usr/bin/env bash
# Checks deploy/systemd/*.service with `systemd-analyze verify` in a scratch root (the system's own units, the
# Speleo binaries stubbed), so it runs on a build machine where nothing is installed. Exit 77 without systemd.
set -euo pipefail
command -v systemd-analyze >/dev/null || { echo "verify-units: no systemd-analyze" >&2; exit 77; }
here=$(cd "$(dirname "$0")" && pwd)
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/usr/local/bin" "$root/usr/bin" "$root/etc/systemd/system" "$root/lib/systemd"
cp -r /lib/systemd/system "$root/lib/systemd/"
for b in speleo-robot speleo-mothership speleo-relay; do printf '#!/bin/sh\n' >"$root/usr/local/bin/$b"; done
printf '#!/bin/sh\n' >"$root/usr/bin/fast-discovery-server"
chmod +x "$root"/usr/local/bin/* "$root/usr/bin/fast-discovery-server"
cp "$here"/*.service "$root/etc/systemd/system/"
cp "$here/speleo-robot@.service" "$root/etc/systemd/system/speleo-robot@1.service"
units=()
for u in speleo-discovery speleo-mothership speleo-relay speleo-earth speleo-robot@1; do
  units+=("/etc/systemd/system/$u.service")
done
out=$(systemd-analyze verify --root="$root" "${units[@]}" 2>&1) || { echo "$out" >&2; exit 1; }
if [ -n "$out" ]; then echo "$out" >&2; exit 1; fi
echo "verify-units: ${#units[@]} units clean"
