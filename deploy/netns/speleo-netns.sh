#!/usr/bin/env bash
# speleo-netns.sh: a multi-host Speleo network on one machine, one network namespace per host.
#
#   speleo-netns.sh check                          exit 0 when namespaces can be made here, else 77 (why on stderr)
#   speleo-netns.sh up PREFIX SUBNET HOST...       (re)create the network; HOST = NAME:OCTET[:RATE[:fwd]]
#   speleo-netns.sh down PREFIX                    remove every namespace PREFIX-* (and stop what runs in them)
#   speleo-netns.sh link PREFIX NAME up|down       take a host's link up or down (an outage)
#   speleo-netns.sh run PREFIX SUBNET HOST... -- CMD...   up, run CMD, always down afterwards (trap)
#
# Layout: namespace PREFIX-br holds bridge br0 = SUBNET.1/24 (where a discovery server can listen); each
# host NAME gets namespace PREFIX-NAME with eth0 = SUBNET.OCTET/24, a veth whose other end v-NAME sits in
# PREFIX-br on the bridge. RATE (e.g. 250kbit, the paper's link) shapes both directions with tc tbf: eth0's
# egress (uplink) and v-NAME's egress (downlink). `fwd` leaves v-NAME off the bridge and adds a second pair
# f-NAME (in PREFIX-br) / b-NAME (on the bridge): a user-space forwarder (speleo-link-forwarder --a v-NAME
# --b f-NAME, run in PREFIX-br) must then copy frames between them, which is where loss and delay come from
# (this kernel has no netem). `up` first removes what a crashed run with the same PREFIX left behind.
#
# Example: speleo-netns.sh up spl120 10.77.120 robot1:11:250kbit robot2:12:250kbit mothership:20
set -euo pipefail

die() {
  echo "speleo-netns: $*" >&2
  exit 2
}

ns_list() {
  ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^$1-" || true
}

check() {
  command -v ip >/dev/null || { echo "speleo-netns: no ip command (iproute2)" >&2; exit 77; }
  command -v tc >/dev/null || { echo "speleo-netns: no tc command (iproute2)" >&2; exit 77; }
  local probe="speleo-probe-$$"
  if ! ip netns add "$probe" 2>/dev/null; then
    echo "speleo-netns: cannot create a network namespace (needs root / CAP_NET_ADMIN)" >&2
    exit 77
  fi
  ip netns del "$probe"
}

down() {
  local prefix=$1 ns pids
  for ns in $(ns_list "$prefix"); do
    # Only processes started inside this run's namespaces: the harness's own children.
    pids=$(ip netns pids "$ns" 2>/dev/null || true)
    if [ -n "$pids" ]; then
      kill -TERM $pids 2>/dev/null || true
      for _ in $(seq 50); do
        pids=$(ip netns pids "$ns" 2>/dev/null || true)
        [ -z "$pids" ] && break
        sleep 0.1
      done
      [ -n "$pids" ] && kill -KILL $pids 2>/dev/null || true
    fi
    ip netns del "$ns"
  done
}

shape() {  # NS DEV RATE: tbf at RATE, a 2 s queue (tbf drops beyond it, as a radio's buffer would)
  local ns=$1 dev=$2 rate=$3 bits bytes
  bits=$(tc_rate_bits "$rate")
  bytes=$((bits / 8 * 2))
  [ "$bytes" -lt 16000 ] && bytes=16000
  ip netns exec "$ns" tc qdisc replace dev "$dev" root tbf rate "$rate" burst 3000 limit "$bytes"
}

tc_rate_bits() {
  case "$1" in
    *kbit) echo $((${1%kbit} * 1000)) ;;
    *mbit) echo $((${1%mbit} * 1000000)) ;;
    *bit) echo "${1%bit}" ;;
    *) die "rate '$1': expected NUMBERkbit, NUMBERmbit or NUMBERbit" ;;
  esac
}

up() {
  local prefix=$1 subnet=$2
  shift 2
  [[ "$prefix" =~ ^[a-z0-9]{1,8}$ ]] || die "PREFIX '$prefix': 1-8 lower-case letters or digits"
  [[ "$subnet" =~ ^[0-9]{1,3}\.[0-9]{1,3}\.[0-9]{1,3}$ ]] || die "SUBNET '$subnet': three octets, e.g. 10.77.0"
  [ $# -gt 0 ] || die "no hosts"
  down "$prefix"
  local br="$prefix-br"
  ip netns add "$br"
  ip -n "$br" link set lo up
  ip -n "$br" link add br0 type bridge
  ip -n "$br" addr add "$subnet.1/24" dev br0
  ip -n "$br" link set br0 up
  local spec name octet rate fwd ns
  for spec in "$@"; do
    IFS=: read -r name octet rate fwd <<<"$spec"
    [[ "$name" =~ ^[a-z0-9]{1,10}$ ]] || die "host '$spec': NAME of 1-10 lower-case letters or digits"
    [[ "$octet" =~ ^[0-9]{1,3}$ ]] && [ "$octet" -ge 2 ] && [ "$octet" -le 254 ] ||
      die "host '$spec': OCTET in 2..254"
    [ -z "$fwd" ] || [ "$fwd" = fwd ] || die "host '$spec': the fourth field may only be 'fwd'"
    ns="$prefix-$name"
    ip netns add "$ns"
    ip -n "$ns" link set lo up
    ip link add "sp$$-$octet" type veth peer name "v-$name" netns "$br"
    ip link set "sp$$-$octet" netns "$ns"
    ip -n "$ns" link set "sp$$-$octet" name eth0
    ip -n "$ns" addr add "$subnet.$octet/24" dev eth0
    ip -n "$ns" link set eth0 up
    ip -n "$br" link set "v-$name" up
    if [ "$fwd" = fwd ]; then
      ip -n "$br" link add "f-$name" type veth peer name "b-$name"
      ip -n "$br" link set "b-$name" master br0
      ip -n "$br" link set "f-$name" up
      ip -n "$br" link set "b-$name" up
      ip -n "$br" link set "v-$name" promisc on
      ip -n "$br" link set "f-$name" promisc on
    else
      ip -n "$br" link set "v-$name" master br0
    fi
    if [ -n "$rate" ]; then
      shape "$ns" eth0 "$rate"
      shape "$br" "v-$name" "$rate"
    fi
    echo "$name $subnet.$octet $ns${rate:+ $rate}${fwd:+ fwd}"
  done
}

link() {
  local prefix=$1 name=$2 state=$3
  [ "$state" = up ] || [ "$state" = down ] || die "link: expected up or down, got '$state'"
  ip -n "$prefix-$name" link set eth0 "$state"
}

cmd=${1:-}
[ -n "$cmd" ] || die "usage: speleo-netns.sh check | up PREFIX SUBNET HOST... | down PREFIX | link PREFIX NAME up|down | run PREFIX SUBNET HOST... -- CMD..."
shift
case "$cmd" in
  check) check ;;
  up) [ $# -ge 3 ] || die "up PREFIX SUBNET HOST..."; up "$@" ;;
  down) [ $# -eq 1 ] || die "down PREFIX"; down "$1" ;;
  link) [ $# -eq 3 ] || die "link PREFIX NAME up|down"; link "$@" ;;
  run)
    prefix=$1
    hosts=()
    while [ $# -gt 0 ] && [ "$1" != -- ]; do hosts+=("$1"); shift; done
    [ $# -gt 1 ] || die "run PREFIX SUBNET HOST... -- CMD..."
    shift
    trap 'down "$prefix"' EXIT INT TERM
    up "${hosts[@]}"
    "$@"
    ;;
  *) die "unknown command '$cmd'" ;;
esac
