#!/usr/bin/env bash
# Emulated hosts on one machine: network namespaces joined by veth pairs and a bridge (root only).
#
#   scripts/netns_hosts.sh up   PREFIX N [SUBNET]   namespaces PREFIX1..PREFIXN, each with eth0 at
#                                                  10.SUBNET.i/24, a multicast route 224.0.0.0/4 on it,
#                                                  and its veth peer on the bridge of namespace PREFIXsw
#   scripts/netns_hosts.sh down PREFIX              stop every process inside them, delete them (idempotent)
#   scripts/netns_hosts.sh exec PREFIX I CMD...     run CMD on host I (ip netns exec PREFIXI CMD...)
#   scripts/netns_hosts.sh cut  PREFIX I            take host I's link down (its switch port)
#   scripts/netns_hosts.sh join PREFIX I            bring it back
#   scripts/netns_hosts.sh list PREFIX              the namespaces of PREFIX, one a line
#
# The bridge lives in its own namespace, so the root namespace's interfaces, routes and firewall are
# never touched and no traffic leaves the emulated hosts. SUBNET (1-254, default 213) keeps
# concurrent runs apart; PREFIX must be short (interface names are <= 15 characters).
set -euo pipefail

usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
die() { echo "netns_hosts: $*" >&2; exit 1; }

[[ $# -ge 2 ]] || usage
cmd=$1 prefix=$2
shift 2
[[ "$prefix" =~ ^[a-z][a-z0-9]{0,7}$ ]] || die "prefix '$prefix': must be 1-8 lower-case letters/digits, a letter first"
sw="${prefix}sw"

namespaces() { ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^${prefix}([0-9]+|sw)$" || true; }

down() {
  local ns pid
  for ns in $(namespaces); do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -TERM "$pid" 2>/dev/null || true; done
  done
  for ns in $(namespaces); do
    for _ in 1 2 3 4 5 6 7 8 9 10; do
      [[ -z "$(ip netns pids "$ns" 2>/dev/null)" ]] && break
      sleep 0.2
    done
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null || true; done
    ip netns del "$ns" 2>/dev/null || true
  done
}

up() {
  local n=$1 subnet=${2:-213} i h
  [[ "$n" =~ ^[0-9]+$ && "$n" -ge 1 && "$n" -le 20 ]] || die "host count '$n': must be 1..20"
  [[ "$subnet" =~ ^[0-9]+$ && "$subnet" -ge 1 && "$subnet" -le 254 ]] || die "subnet '$subnet': must be 1..254"
  [[ -z "$(namespaces)" ]] || die "namespaces of '$prefix' exist already: run 'down $prefix' first"
  trap 'down' ERR
  ip netns add "$sw"
  ip -n "$sw" link set lo up
  ip -n "$sw" link add br0 type bridge
  ip -n "$sw" link set br0 up
  for i in $(seq 1 "$n"); do
    h="${prefix}${i}"
    ip netns add "$h"
    ip -n "$h" link set lo up
    # the pair is made inside the host namespace, then its peer moves to the switch
    ip -n "$h" link add eth0 type veth peer name "p$i"
    ip -n "$h" link set "p$i" netns "$sw"
    ip -n "$h" addr add "10.$subnet.0.$i/24" dev eth0
    ip -n "$h" link set eth0 multicast on up
    ip -n "$h" route add 224.0.0.0/4 dev eth0
    ip -n "$sw" link set "p$i" master br0
    ip -n "$sw" link set "p$i" up
  done
  trap - ERR
}

host() {
  local i=$1
  [[ "$i" =~ ^[0-9]+$ ]] || die "host '$i': must be a number"
  ip netns list | awk '{print $1}' | grep -qx "${prefix}${i}" || die "no host ${prefix}${i} (run 'up' first)"
}

case "$cmd" in
  up) [[ $# -ge 1 ]] || usage; up "$@" ;;
  down) down ;;
  exec) [[ $# -ge 2 ]] || usage; host "$1"; h="${prefix}$1"; shift; exec ip netns exec "$h" "$@" ;;
  cut) [[ $# -eq 1 ]] || usage; host "$1"; ip -n "$sw" link set "p$1" down ;;
  join) [[ $# -eq 1 ]] || usage; host "$1"; ip -n "$sw" link set "p$1" up ;;
  list) namespaces ;;
  *) usage ;;
esac
