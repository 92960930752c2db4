#!/usr/bin/env bash
# In-VM half of the vcan stack test (see vcan_stack.sh). Usage: vcan_stack_guest.sh WORK BUILD PYTHON ROOT
set -euo pipefail
work=$1 build=$2 python=$3 root=$4
say() { printf 'vcan_stack_guest: %s\n' "$*"; }
die() { printf 'vcan_stack_guest: FAIL: %s\n' "$*" >&2; exit 1; }
ip -br link show dev vcan0 | grep -q UP || die "vcan0 is not up"

say "transport test on socketcan:vcan0"
UFM_TEST_CAN_SPEC=socketcan:vcan0 CK_VERBOSITY=normal "$build/tests/protocol/test_can_bus" || die "test_can_bus on vcan0"

# A deep receive buffer (root: SO_RCVBUFFORCE), so that a starved candump keeps every frame, and
# -d: what it drops all the same it says in DROPCOUNT lines, which the host counts.
candump -L -d -r 16777216 vcan0 > "$work/bus.log" &
dump=$!
sleep 1
say "the scenario in lockstep over vcan0"
# The AMM plant: the transport is what is under test here, and under TCG the Bullet plant takes
# the run from 60 s to 160 s (over 420 s beside stress-ng); Bullet in lockstep over the loopback
# bus is integration_lockstep_loopback's.
"$python" "$root/tools/run_stack.py" --lockstep --no-rt --quiet --no-record --can socketcan:vcan0 \
  --model amm --build-dir "$build" --out "$work/run" --timeout 360 || say "run_stack exited $? (the host checks why)"
sleep 0.5
kill -INT "$dump" 2>/dev/null || true
wait "$dump" 2>/dev/null || true
say "candump recorded $(wc -l < "$work/bus.log") frames"
