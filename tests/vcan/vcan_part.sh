# Sourced by the host half of a vcan test: guest_part NAME WORK says what its guest half in the
# VM of vcan_vm.sh did, and fails the test if it failed or did not run.
guest_part() {
  local name=$1 work=$2
  [ -f "$work/guest.status" ] || {
    printf '%s: FAIL: its guest half did not run (no %s): see the test vcan_vm\n' "$name" "$work/guest.status" >&2
    exit 1
  }
  local rc
  rc=$(cat "$work/guest.status")
  [ "$rc" = 0 ] || {
    cat "$work/guest.log" >&2
    printf '%s: FAIL: its guest half in the VM exited %s: see above\n' "$name" "$rc" >&2
    exit 1
  }
}
