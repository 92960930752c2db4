#!/usr/bin/env bash
# The VM of the vcan tests (ctest fixture vcan_vm): one boot of tools/vm-run with a real vcan0,
# in which vcan_guests.sh runs the guest half of vcan_smoke, vcan_stack and vcan_ifdown one after
# another, each into WORK/NAME with its output and exit status. The host half of each is its own
# test, which reads them. This fails only when the VM could not run the parts; a part that failed
# is its test's to report.
# One vCPU: under TCG on a busy host a second vCPU is stalled while the first runs on, which
# splits the real-time loops' time bases (vcan_ifdown); on one, a stall stops everything
# together; and the host keeps a core for the rest of the suite.
# usage: vcan_vm.sh VM_RUN BUILD_DIR PYTHON RAW_PROBE IFDOWN_PROBE WORK
set -euo pipefail
vm_run=$1 build=$2 python=$3 raw_probe=$4 ifdown_probe=$5 work=$6
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
die() { printf 'vcan_vm: FAIL: %s\n' "$*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
t0=$SECONDS
status=0
# ctest stops the test at 1500 s; the VM's own limit comes first, so that a hang says what it was.
# nice -10 (root; otherwise nice says so and runs it as is): the VM is the suite's longest path,
# and at equal weight the two tests beside it take part of its core (docs/virtual-time.md). The
# real-time loops beside it are SCHED_FIFO, which no nice value reaches.
nice -n -10 "$vm_run" --ro --cpus 1 --rwdir "$work" --timeout 1400 --env PYTHONPATH="$build/lcmtypes/python" -- \
  bash "$here/vcan_guests.sh" "$work" "$build" "$python" "$root" "$raw_probe" "$ifdown_probe" || status=$?
case $status in
  0) ;;
  124) die "the VM timed out (tools/vm-run status 124)" ;;
  125|126|127) die "the VM with vcan0 could not be started or set up here (tools/vm-run status $status)" ;;
  *) die "the guest parts' runner failed (status $status): see above" ;;
esac
printf 'vcan_vm: VM done in %d s\n' "$((SECONDS - t0))"
