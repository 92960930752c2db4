#!/usr/bin/env bash
# vcan interface-down test: the stack over a real vcan0 inside a virtual machine (tools/vm-run)
# while vcan0 is set down and up again. In one boot (vcan_ifdown_guest.sh): what a raw socket
# sees (can_ifdown_probe), then the stack in lockstep clean and with a 0.5 s outage, then in real
# time with a 1 s outage. Then, on the host, check_ifdown.py: the lockstep run rode through the
# outage unchanged, the real-time run went safe on both watchdogs and recovered, nothing crashed,
# nothing non-finite, no telemetry gaps.
# usage: vcan_ifdown.sh VM_RUN BUILD_DIR PYTHON DBC PROBE WORKDIR
set -euo pipefail
vm_run=$1 build=$2 python=$3 dbc=$4 probe=$5 work=$6
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
say() { printf 'vcan_ifdown: %s\n' "$*"; }
die() { printf 'vcan_ifdown: FAIL: %s\n' "$*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
t0=$SECONDS
status=0
# ctest stops the test at 600 s; the VM's own limit comes first, so that a hang says what it was
# (beside stress-ng the VM part takes about 300 s).
# One CPU: under TCG on a busy host a second vCPU is stalled while the first runs on, which
# splits the two loops' time bases; on one, a stall stops everything together.
"$vm_run" --ro --cpus 1 --rwdir "$work" --timeout 900 --env PYTHONPATH="$build/lcmtypes/python" -- \
  bash "$here/vcan_ifdown_guest.sh" "$work" "$build" "$python" "$root" "$probe" || status=$?
case $status in
  0) ;;
  124) die "the VM timed out (tools/vm-run status 124)" ;;
  125|126|127) die "the VM with vcan0 could not be started or set up here (tools/vm-run status $status)" ;;
  *) die "a step inside the VM failed (status $status): see above" ;;
esac
say "VM part done in $((SECONDS - t0)) s"
PYTHONPATH="$build/lcmtypes/python" "$python" "$here/check_ifdown.py" "$dbc" "$work" ||
  die "the runs over vcan0 did not check out"
say "OK in $((SECONDS - t0)) s"
