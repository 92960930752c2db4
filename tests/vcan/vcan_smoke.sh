#!/usr/bin/env bash
# vcan smoke test: one VM boot (tools/vm-run) with a real vcan0, in which vcan_guest.sh checks a
# PF_CAN raw socket with kernel timestamps and candump -L against cansend; then, on the host,
# check_decode.py decodes the candump log with cantools against ufm_vcan_test.dbc.
# usage: vcan_smoke.sh VM_RUN PROBE PYTHON WORKDIR
# No skipping: if the VM cannot boot here, this fails, saying so.
set -euo pipefail
vm_run=$1 probe=$2 python=$3 work=$4
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
say() { printf 'vcan_smoke: %s\n' "$*"; }
die() { printf 'vcan_smoke: FAIL: %s\n' "$*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
t0=$SECONDS
status=0
# ctest stops the test at 300 s; the VM's own limit comes first, so that a hang says what it was.
"$vm_run" --ro --rwdir "$work" --timeout 540 -- \
  bash "$here/vcan_guest.sh" "$work" "$probe" "$here/frames.txt" || status=$?
if [ "$status" -ne 0 ]; then
  case $status in
    124) die "the VM timed out (tools/vm-run status 124): see its messages above" ;;
    125|126|127) die "the VM with vcan0 could not be started or set up on this machine (tools/vm-run status $status): see above" ;;
    *) die "a CAN check inside the VM failed (status $status): see above" ;;
  esac
fi
say "VM part passed in $((SECONDS - t0)) s"
[ -s "$work/candump.log" ] || die "no candump log $work/candump.log came back from the VM"
"$python" "$here/check_decode.py" "$here/ufm_vcan_test.dbc" "$here/frames.txt" "$work/candump.log" ||
  die "decoding the candump log with cantools on the host failed"
say "OK in $((SECONDS - t0)) s"
