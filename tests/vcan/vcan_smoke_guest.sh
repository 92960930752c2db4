#!/usr/bin/env bash
# The in-VM half of the vcan smoke test (run by vcan_guests.sh in the VM of vcan_vm.sh, as root,
# with a real vcan0). Usage: vcan_smoke_guest.sh PROBE FRAMES WORKDIR
#   1. can_raw_probe opens a PF_CAN raw socket with SO_TIMESTAMP on vcan0 and must receive a frame
#      that cansend sends;
#   2. candump -L vcan0 records the frames of FRAMES sent with cansend; the log must hold exactly
#      those frames, in order, in candump's log format "(1609779922.655421) vcan0 100#40420F00".
# Writes WORKDIR/candump.log for the host to decode. Any failure fails the script.
set -euo pipefail
probe=$1 frames_file=$2 work=$3
say() { printf 'vcan_smoke_guest: %s\n' "$*"; }
die() { printf 'vcan_smoke_guest: FAIL: %s\n' "$*" >&2; exit 1; }

ip -br link show dev vcan0 | grep -q UP || die "vcan0 is not up"

# wait_for CMD...: retries CMD for up to 30 s (everything is slow under TCG)
wait_for() {
  local i
  for ((i = 0; i < 300; i++)); do "$@" && return 0; sleep 0.1; done
  return 1
}

# --- 1. a program of ours on a raw socket ---
probe_frame=7A1#C0FFEE0012345678
rm -f "$work/probe.ready"
"$probe" vcan0 "$probe_frame" "$work/probe.ready" > "$work/probe.out" 2>&1 &
probe_pid=$!
wait_for test -e "$work/probe.ready" || { cat "$work/probe.out" >&2; die "can_raw_probe did not bind to vcan0"; }
cansend vcan0 "$probe_frame" || die "cansend vcan0 $probe_frame failed"
if ! wait "$probe_pid"; then cat "$work/probe.out" >&2; die "can_raw_probe did not get $probe_frame"; fi
cat "$work/probe.out"

# --- 2. candump records what cansend sends ---
mapfile -t frames < <(awk '!/^#/ && NF { print $1 }' "$frames_file")
[ ${#frames[@]} -ge 5 ] || die "only ${#frames[@]} frames in $frames_file"
log=$work/candump.log
rm -f "$log"
# -n: candump stops by itself after that many frames (and flushes its log); timeout is the guard.
timeout 60 candump -L -n ${#frames[@]} vcan0 > "$log" &
dump_pid=$!
# candump is listening once its raw socket shows up in vcan0's receive list
rcv_ready() { grep -Eq '^ +vcan0 +000 +00000000 .* raw$' /proc/net/can/rcvlist_all; }
wait_for rcv_ready || die "candump did not start listening on vcan0"
for f in "${frames[@]}"; do
  cansend vcan0 "$f" || die "cansend vcan0 $f failed"
done
wait "$dump_pid" || die "candump failed or did not see all ${#frames[@]} frames (status $?)"
say "candump -L logged $(wc -l < "$log") lines:"
cat "$log"

mapfile -t lines < "$log"
[ ${#lines[@]} -eq ${#frames[@]} ] || die "${#lines[@]} log lines for ${#frames[@]} frames sent"
now=$(date +%s)
prev=0
for k in "${!frames[@]}"; do
  line=${lines[k]}
  [[ "$line" =~ ^\(([0-9]{10})\.([0-9]{6})\)\ vcan0\ ([0-9A-F]{3}#([0-9A-F]{2}){0,8})$ ]] ||
    die "line $((k + 1)) is not in candump's log format: '$line'"
  sec=${BASH_REMATCH[1]} usec=${BASH_REMATCH[2]} frame=${BASH_REMATCH[3]}
  [ "$frame" = "${frames[k]}" ] || die "line $((k + 1)): frame $frame, sent ${frames[k]}"
  t=$((10#$sec * 1000000 + 10#$usec))
  [ "$t" -ge "$prev" ] || die "line $((k + 1)): timestamp goes backwards"
  [ $((now - 10#$sec)) -ge 0 ] && [ $((now - 10#$sec)) -le 120 ] || die "line $((k + 1)): timestamp $sec is not from now ($now)"
  prev=$t
done
say "OK: ${#frames[@]} frames (DLC$(for f in "${frames[@]}"; do d=${f#*#}; printf ' %d' $((${#d} / 2)); done)) logged exactly as sent"
