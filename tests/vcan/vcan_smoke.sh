#!/usr/bin/env bash
# vcan smoke test, host half: in the VM of vcan_vm.sh, vcan_smoke_guest.sh checked a PF_CAN raw
# socket with kernel timestamps and candump -L against cansend; here check_decode.py decodes the
# candump log with cantools against ufm_vcan_test.dbc.
# usage: vcan_smoke.sh PYTHON WORKDIR      (WORKDIR: the fixture's vcan_smoke folder)
set -euo pipefail
python=$1 work=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
say() { printf 'vcan_smoke: %s\n' "$*"; }
die() { printf 'vcan_smoke: FAIL: %s\n' "$*" >&2; exit 1; }
. "$here/vcan_part.sh"
guest_part vcan_smoke "$work"
cat "$work/guest.log"
[ -s "$work/candump.log" ] || die "no candump log $work/candump.log came back from the VM"
"$python" "$here/check_decode.py" "$here/ufm_vcan_test.dbc" "$here/frames.txt" "$work/candump.log" ||
  die "decoding the candump log with cantools on the host failed"
say "OK"
