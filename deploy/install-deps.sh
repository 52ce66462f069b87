#!/usr/bin/env bash
# Installs every Debian 12 package Speleo needs. Idempotent, non-interactive, quiet when all is present.
# Usage: deploy/install-deps.sh            (as root, or through sudo when available)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git clang-format python3
  libeigen3-dev libpcl-dev liboctomap-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libembree-dev libassimp-dev libtinyxml2-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libpng-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  chromium fonts-dejavu-core
)
# The dashboard (mothership/dashboard) builds with node and npm; Debian's only when none is on the PATH
# (a NodeSource node brings its own npm, which Debian's npm package would conflict with).
command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ $status == "install ok installed" ]] || missing+=("$p")
done
((${#missing[@]} == 0)) && exit 0

sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
