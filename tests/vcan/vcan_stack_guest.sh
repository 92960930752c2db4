#!/usr/bin/env bash
# In-VM half of the vcan stack test (see vcan_stack.sh; run by vcan_guests.sh in the VM of
# vcan_vm.sh). Usage: vcan_stack_guest.sh BUILD PYTHON ROOT WORK
set -euo pipefail
build=$1 python=$2 root=$3 work=$4
duration=1.5 # [s] of mission time (check_stack.py's DURATION); can-utils' frames end by t_sim 0.4-0.5 s
say() { printf 'vcan_stack_guest: [%3d s] %s\n' "$SECONDS" "$*"; }
die() { printf 'vcan_stack_guest: FAIL: %s\n' "$*" >&2; exit 1; }
ip -br link show dev vcan0 | grep -q UP || die "vcan0 is not up"

say "transport test on socketcan:vcan0"
UFM_TEST_CAN_SPEC=socketcan:vcan0 CK_VERBOSITY=normal "$build/tests/protocol/test_can_bus" || die "test_can_bus on vcan0"

# A deep receive buffer (root: SO_RCVBUFFORCE), so that a starved candump keeps every frame, and
# -d: what it drops all the same it says in DROPCOUNT lines, which the host counts.
candump -L -d -r 16777216 vcan0 > "$work/bus.log" &
dump=$!
sleep 1
say "the scenario in lockstep over vcan0, as the README gives it, with foreign traffic from can-utils"
# The AMM plant: the transport is what is under test here, and under TCG the Bullet plant takes
# the run from 60 s to 160 s (over 420 s beside stress-ng); Bullet in lockstep over the loopback
# bus is integration_lockstep_loopback's.
"$root/tools/run" --lockstep --no-rt --quiet --no-record --no-metrics --can socketcan:vcan0 --duration "$duration" \
  --model amm --build-dir "$build" --out "$work/run" --timeout 360 > "$work/run.out" 2>&1 &
run=$!
# Once both nodes run: 50 frames of an id nobody uses, a flood of 200 of id 0x000, 4 JointAngles
# of a wrong length and 4 with a bad CRC (CRC-8 of seven zero bytes is 0x0A). Lockstep: none of
# them may change the run. The host check expects exactly these counts (injected.txt).
for _ in $(seq 600); do
  grep -q "first sensor frames" "$work/run/controller.log" 2>/dev/null && break
  sleep 0.1
done
cangen vcan0 -I 7FF -L 8 -D i -n 50 -g 1
cangen vcan0 -I 0 -L 8 -D r -n 200 -g 0
for _ in 1 2 3 4; do cansend vcan0 110#0102; cansend vcan0 110#00000000000000FF; done
printf 'unknown_7ff 50\nunknown_000 200\njoints_bad_dlc 4\njoints_bad_crc 4\n' > "$work/injected.txt"
wait "$run" || say "tools/run exited $? (the host checks why)"
sleep 0.5
kill -INT "$dump" 2>/dev/null || true
wait "$dump" 2>/dev/null || true
say "candump recorded $(wc -l < "$work/bus.log") frames"

# As a user: over vcan0 in the host's namespace, and on loopback in a user namespace. Into the
# guest's own /tmp (the shared folder does not keep a user's ownership), copied out afterwards.
user_out=$(mktemp -d /tmp/vcan_user.XXXXXX)
chmod 777 "$user_out"
user_s=0.2 # [s]: that a user can run the stack at all (check_stack.py's USER_DURATION)
as_user() { setpriv --reuid=65534 --regid=65534 --clear-groups env HOME=/tmp "$@"; }
say "as a user (uid 65534): $user_s s over vcan0, $user_s s on loopback"
as_user "$root/tools/run" --lockstep --quiet --no-record --no-metrics --can socketcan:vcan0 --model amm --duration "$user_s" \
  --build-dir "$build" --out "$user_out/vcan" --timeout 300 > "$user_out/vcan.out" 2>&1 || say "as a user over vcan0: exit $?"
as_user "$root/tools/run" --lockstep --quiet --no-record --no-metrics --model amm --duration "$user_s" \
  --build-dir "$build" --out "$user_out/loopback" --timeout 300 > "$user_out/loopback.out" 2>&1 || say "as a user on loopback: exit $?"
cp -r "$user_out" "$work/user"
