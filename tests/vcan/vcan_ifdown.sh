#!/usr/bin/env bash
# vcan interface-down test: the stack over a real vcan0 while vcan0 is set down and up again. In
# the VM of vcan_vm.sh (vcan_ifdown_guest.sh): what a raw socket sees (can_ifdown_probe), the
# stack in lockstep with a 0.5 s outage, then in real time with a 1 s outage. Here, on the host:
# the clean lockstep run on the loopback bus (a lockstep run is the same bits on either bus), then
# check_ifdown.py: the lockstep run rode through the outage unchanged, the real-time run went
# safe on both watchdogs and recovered, nothing crashed, nothing non-finite, no telemetry gaps.
# usage: vcan_ifdown.sh BUILD_DIR PYTHON DBC WORKDIR      (WORKDIR: the fixture's vcan_ifdown folder)
set -euo pipefail
build=$1 python=$2 dbc=$3 work=$4
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
say() { printf 'vcan_ifdown: %s\n' "$*"; }
die() { printf 'vcan_ifdown: FAIL: %s\n' "$*" >&2; exit 1; }
. "$here/vcan_part.sh"
guest_part vcan_ifdown "$work"
cat "$work/guest.log"
[ -f "$work/lockstep.ini" ] || die "no lockstep.ini came back from the VM"
say "the clean lockstep run on the loopback bus, on the host"
rm -rf "$work/ls_clean"
"$root/tools/run" --lockstep --no-rt --quiet --no-record --model amm --config "$work/lockstep.ini" --duration 1.5 \
  --build-dir "$build" --out "$work/ls_clean" --timeout 120 > "$work/ls_clean.out" 2>&1 ||
  say "tools/run ls_clean exited $? (checked below)"
PYTHONPATH="$build/lcmtypes/python" "$python" "$here/check_ifdown.py" "$dbc" "$work" ||
  die "the runs over vcan0 did not check out"
say "OK"
