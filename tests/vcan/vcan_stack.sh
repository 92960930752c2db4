#!/usr/bin/env bash
# vcan stack test: the two processes on a real vcan0. In the VM of vcan_vm.sh
# (vcan_stack_guest.sh): the transport test (test_can_bus) on socketcan:vcan0; the paper's
# scenario in lockstep over vcan0 by `./tools/run` as the README gives it, while candump -L
# records the bus and cangen/cansend put foreign frames on it; and tools/run as a user (uid 65534)
# over vcan0 and on loopback. Here, on the host: the same scenario on the loopback bus, then
# check_stack.py: the runs ended well, every frame is accounted for by candump and by each node's
# counters, cantools decodes every frame of ours, and the vcan0 run is the loopback run's bit for
# bit.
# usage: vcan_stack.sh BUILD_DIR PYTHON DBC WORKDIR      (WORKDIR: the fixture's vcan_stack folder)
set -euo pipefail
build=$1 python=$2 dbc=$3 work=$4
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
say() { printf 'vcan_stack: %s\n' "$*"; }
die() { printf 'vcan_stack: FAIL: %s\n' "$*" >&2; exit 1; }
. "$here/vcan_part.sh"
guest_part vcan_stack "$work"
cat "$work/guest.log"
[ -s "$work/bus.log" ] || die "no candump log came back from the VM"
# The guest's run over vcan0 (vcan_stack_guest.sh): the same arguments but the bus.
duration=$(sed -n 's/^duration=\([0-9.]*\).*/\1/p' "$here/vcan_stack_guest.sh")
say "the same scenario on the loopback bus, on the host ($duration s)"
rm -rf "$work/loopback"
"$root/tools/run" --lockstep --no-rt --quiet --no-record --model amm --duration "$duration" --build-dir "$build" \
  --out "$work/loopback" --timeout 120 > "$work/loopback.out" 2>&1 || say "tools/run on loopback exited $? (checked below)"
PYTHONPATH="$build/lcmtypes/python" "$python" "$here/check_stack.py" "$dbc" "$work" ||
  die "the run over vcan0 or its candump log did not check out"
say "OK"
