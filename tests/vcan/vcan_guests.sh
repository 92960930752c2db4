#!/usr/bin/env bash
# In the VM of vcan_vm.sh, as root with vcan0 up: the guest half of each vcan test, one after
# another, each into WORK/NAME with its output (guest.log) and exit status (guest.status) for the
# host half (vcan_part.sh reads them). A part that fails does not stop the next.
# usage: vcan_guests.sh WORK BUILD PYTHON ROOT RAW_PROBE IFDOWN_PROBE
set -uo pipefail
work=$1 build=$2 python=$3 root=$4 raw_probe=$5 ifdown_probe=$6
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

part() {
  local name=$1 rc=0 t0=$SECONDS
  shift
  mkdir -p "$work/$name"
  ip link set vcan0 up 2>/dev/null # a part before may have left it down
  "$@" "$work/$name" > "$work/$name/guest.log" 2>&1 || rc=$?
  echo "$rc" > "$work/$name/guest.status"
  sed "s/^/$name: /" "$work/$name/guest.log"
  printf 'vcan_guests: %s exited %d after %d s\n' "$name" "$rc" "$((SECONDS - t0))"
}

part vcan_smoke bash "$here/vcan_smoke_guest.sh" "$raw_probe" "$here/frames.txt"
part vcan_stack bash "$here/vcan_stack_guest.sh" "$build" "$python" "$root"
part vcan_ifdown bash "$here/vcan_ifdown_guest.sh" "$build" "$python" "$root" "$ifdown_probe"
exit 0
