#!/usr/bin/env bash
# In-VM half of the vcan stack test (see vcan_stack.sh). Usage: vcan_stack_guest.sh WORK BUILD PYTHON ROOT
set -euo pipefail
work=$1 build=$2 python=$3 root=$4
say() { printf 'vcan_stack_guest: %s\n' "$*"; }
die() { printf 'vcan_stack_guest: FAIL: %s\n' "$*" >&2; exit 1; }
ip -br link show dev vcan0 | grep -q UP || die "vcan0 is not up"

say "transport test on socketcan:vcan0"
UFM_TEST_CAN_SPEC=socketcan:vcan0 CK_VERBOSITY=normal "$build/tests/protocol/test_can_bus" || die "test_can_bus on vcan0"

candump -L vcan0 > "$work/bus.log" &
dump=$!
sleep 1
say "the scenario in lockstep over vcan0"
"$python" "$root/tools/run_stack.py" --lockstep --no-rt --quiet --no-record --can socketcan:vcan0 \
  --build-dir "$build" --out "$work/run" --timeout 360 || say "run_stack exited $? (the host checks why)"
sleep 0.5
kill -INT "$dump" 2>/dev/null || true
wait "$dump" 2>/dev/null || true
say "candump recorded $(wc -l < "$work/bus.log") frames"
