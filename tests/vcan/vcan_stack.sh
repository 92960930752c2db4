#!/usr/bin/env bash
# vcan stack test: the two processes on a real vcan0 inside a virtual machine (tools/vm-run).
# In one boot: the transport test (test_can_bus) on socketcan:vcan0; the paper's scenario in
# lockstep over vcan0 by `./tools/run` as the README gives it, while candump -L records the bus and
# cangen/cansend put foreign frames on it; the same scenario on the loopback bus; and tools/run as
# a user (uid 65534) over vcan0 and on loopback. Then, on the host (check_stack.py): the runs
# ended well, every frame is accounted for by candump and by each node's counters, cantools
# decodes every frame of ours, and the vcan0 run is the loopback run's bit for bit.
# usage: vcan_stack.sh VM_RUN BUILD_DIR PYTHON DBC WORKDIR
set -euo pipefail
vm_run=$1 build=$2 python=$3 dbc=$4 work=$5
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
say() { printf 'vcan_stack: %s\n' "$*"; }
die() { printf 'vcan_stack: FAIL: %s\n' "$*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
t0=$SECONDS
status=0
"$vm_run" --ro --rwdir "$work" --timeout 900 --env PYTHONPATH="$build/lcmtypes/python" -- \
  bash "$here/vcan_stack_guest.sh" "$work" "$build" "$python" "$root" || status=$?
case $status in
  0) ;;
  124) die "the VM timed out (tools/vm-run status 124)" ;;
  125|126|127) die "the VM with vcan0 could not be started or set up here (tools/vm-run status $status)" ;;
  *) die "a check inside the VM failed (status $status): see above" ;;
esac
say "VM part passed in $((SECONDS - t0)) s"
[ -s "$work/bus.log" ] || die "no candump log came back from the VM"
PYTHONPATH="$build/lcmtypes/python" "$python" "$here/check_stack.py" "$dbc" "$work" ||
  die "the run over vcan0 or its candump log did not check out"
say "OK in $((SECONDS - t0)) s"
