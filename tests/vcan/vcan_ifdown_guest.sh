#!/usr/bin/env bash
# In-VM half of the vcan interface-down test (see vcan_ifdown.sh), as root with a real vcan0.
#   1. can_ifdown_probe: what a raw socket sees while vcan0 goes down and up (probe.txt);
#   2. the stack in lockstep over vcan0 with vcan0 down for 0.5 s from simulated t = 1 s
#      (ls_down): the re-sends must ride through it (vcan_ifdown.sh runs the clean run on the
#      host's loopback bus: a lockstep run is the same bits on either);
#   3. the stack in real time over vcan0 with vcan0 down for 1 s, 1.5 s after the controller
#      started (rt_down): both watchdogs must trip and both sides recover.
# Each run's folder (tools/run_stack.py) and when vcan0 was down (NAME.flap.json, ifflap.py) end
# up in WORK for the host's check_ifdown.py. A run that goes wrong is the host's to judge; this
# script fails only when it cannot do its part.
# Usage: vcan_ifdown_guest.sh BUILD PYTHON ROOT PROBE WORK (run by vcan_guests.sh)
set -euo pipefail
build=$1 python=$2 root=$3 probe=$4 work=$5
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
say() { printf 'vcan_ifdown_guest: %s\n' "$*"; }
die() { printf 'vcan_ifdown_guest: FAIL: %s\n' "$*" >&2; exit 1; }
is_up() { ip -br link show dev vcan0 | grep -q UP; }
is_up || die "vcan0 is not up"

# wait_for CMD...: retries CMD for up to 60 s (everything is slow under TCG)
wait_for() {
  local i
  for ((i = 0; i < 600; i++)); do "$@" && return 0; sleep 0.1; done
  return 1
}

say "1. a raw socket while vcan0 goes down and up"
"$probe" vcan0 > "$work/probe.txt" 2>&1 || { cat "$work/probe.txt" >&2; die "can_ifdown_probe: see above"; }
cat "$work/probe.txt"
is_up || die "can_ifdown_probe left vcan0 down"

# The runs write to the guest's own /tmp (a RAM overlay) and are copied to WORK afterwards:
# lcm-logger writing through the --rwdir share is one more stall for it under TCG.
scratch=$(mktemp -d /tmp/vcan_ifdown.XXXXXX)
# Configuration copies; the loader rejects unknown keys, so only values change, and each change
# is checked to have happened.
# Lockstep: the configuration as it is (a re-sent sensor set is the same frames, so a ridden-
# through outage must not change a bit).
cp "$root/config/ufm.ini" "$work/lockstep.ini"
# Real time: TCG runs about 20x slower than the host, too slow for 1 kHz and for the Bullet model
# (59 ms per 10 ms period), and the VM has one CPU for both SCHED_FIFO loops, their telemetry
# threads, lcm-logger, can_record and ifflap.py. At 200 Hz with a 1 ms AMM step the plant's loop
# took 3.9 of every 5 ms beside stress-ng; the loops starved the rest (the telemetry rings
# overflowed, ifflap.py came 20-46 s late). So 100 Hz, with a 5 ms AMM step: two steps a period.
# The law there, measured in virtual time on the host (tools/vstack, 6 s, a 1 s outage from 2 s):
# ANFSMC E_XY 0.071 m, NFTSMC 0.29 m, IFTSMC and NFSMC diverge (EV_ESTIMATE); tracking is printed,
# not asserted, here. The watchdogs at 0.1 s (10 periods): shorter ones trip on TCG's own stalls
# (35 ms seen), and 0.1 s is a tenth of the outage. The innovation watch at 0.5 rad: at a 10 ms
# step the tuned observer's start-up transient is far above the 0.1 rad bound for 1 kHz.
sed -e 's/^rate_hz = [^ ;]*/rate_hz = 100/' -e 's/^model = [^ ;]*/model = amm/' -e 's/^dt_amm = [^ ;]*/dt_amm = 5e-3/' \
  -e 's/^sensor_timeout = [^ ;]*/sensor_timeout = 0.1/' -e 's/^torque_timeout = [^ ;]*/torque_timeout = 0.1/' \
  -e 's/^innovation_max = [^ ;]*/innovation_max = 0.5/' \
  "$root/config/ufm.ini" > "$work/realtime.ini"
[ "$(grep -cE '^(rate_hz = 100|model = amm|dt_amm = 5e-3|sensor_timeout = 0.1|torque_timeout = 0.1|innovation_max = 0.5) ' "$work/realtime.ini")" = 6 ] ||
  die "realtime.ini: not all of rate_hz, model, dt_amm, sensor_timeout, torque_timeout, innovation_max changed"

# stack NAME ARGS...: one run of the stack over vcan0, its folder copied to WORK/NAME
stack() {
  local name=$1 rc=0
  shift
  "$python" "$root/tools/run_stack.py" --can socketcan:vcan0 --build-dir "$build" \
    --quiet --no-metrics --out "$scratch/$name" "$@" || rc=$?
  [ "$rc" = 0 ] || say "run_stack $name exited $rc (the host checks why)"
  cp -r "$scratch/$name" "$work/$name"
  is_up || die "vcan0 is down after run $name"
}

# flap NAME ARGS...: ifflap.py in the background, subscribed before the run starts
flap_pid=
flap() {
  local name=$1
  shift
  "$python" "$here/ifflap.py" vcan0 --out "$work/$name.flap.json" --ready "$scratch/$name.ready" "$@" \
    > "$work/$name.flap.log" 2>&1 &
  flap_pid=$!
  wait_for test -e "$scratch/$name.ready" || { cat "$work/$name.flap.log" >&2; die "ifflap.py did not start"; }
}

flap_wait() {
  local rc=0
  wait "$flap_pid" || rc=$?
  cat "$work/$1.flap.log"
  [ "$rc" = 0 ] || say "ifflap.py for $1 exited $rc (the host checks why)"
}

# Lockstep with the AMM plant: what rides through is the transport's re-sending, whatever the
# model, and the Bullet model makes each run three times as long under TCG.
say "2. lockstep over vcan0, down for 0.5 s from t_sim = 1 s"
flap ls_down --at-sim 1.0 --down 0.5 --timeout 240
stack ls_down --lockstep --no-rt --no-record --model amm --config "$work/lockstep.ini" --duration 1.5 --timeout 240
flap_wait ls_down

say "3. real time at 100 Hz over vcan0, down for 1 s, 1.5 s after the controller started"
# The run lasts until this script stops it: 3 s after vcan0 is up again, however late the flap
# came (under TCG on a loaded host the SCHED_FIFO loops can starve ifflap.py for seconds), so the
# outage always lies inside the run. Deadline misses are TCG's, not the bus's: the controller's
# trip on 10 in a row is out of the way, so that the watchdogs are what the outage trips.
# SCHED_FIFO as configured (root may), and can_record.
flap rt_down --after-start 1.5 --down 1.0 --timeout 200
rc=0
"$python" "$root/tools/run_stack.py" --can socketcan:vcan0 --build-dir "$build" --quiet \
  --out "$scratch/rt_down" --config "$work/realtime.ini" --law ANFSMC --duration 600 --timeout 240 \
  --controller-arg=--max-misses --controller-arg=1000000 &
stack_pid=$!
flap_wait rt_down
sleep 3
kill -TERM "$stack_pid" 2>/dev/null || true  # run_stack.py: as Ctrl-C, the controller first
wait "$stack_pid" || rc=$?
[ "$rc" = 0 ] || say "run_stack rt_down exited $rc (the host checks why)"
cp -r "$scratch/rt_down" "$work/rt_down"
is_up || die "vcan0 is down after run rt_down"
rm -rf "$scratch"
say "done"
