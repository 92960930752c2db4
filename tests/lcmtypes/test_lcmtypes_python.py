"""The Python types generated from lcmtypes/ decode what the C types encode, field for field, and
re-encode it to the same bytes: the analysis tools read exactly what the processes wrote."""
import subprocess
import sys

from ufm import loop_timing_t


def main() -> int:
    hexbytes = subprocess.run([sys.argv[1]], check=True, capture_output=True, text=True).stdout
    data = bytes.fromhex(hexbytes.strip())
    m = loop_timing_t.decode(data)
    checks = [
        ("header.seq", m.header.seq, 2**53 + 1),
        ("header.t_mono_ns", m.header.t_mono_ns, -1234567890123),
        ("header.t_sim", m.header.t_sim, 6.283185307179586),
        ("cycle", m.cycle, 6283),
        ("period_ns", m.period_ns, 1000000),
        ("wakeup_latency_ns", m.wakeup_latency_ns, 2**31 - 1),
        ("exec_ns", m.exec_ns, 2345),
        ("skipped", m.skipped, -7),
        ("miss_cause", m.miss_cause, loop_timing_t.MISS_EXEC),
        ("misses_wakeup", m.misses_wakeup, -2**63),
        ("misses_exec", m.misses_exec, 2**63 - 1),
        ("re-encoding", m.encode(), data),
    ]
    failed = [(k, got, want) for k, got, want in checks if got != want]
    for k, got, want in failed:
        print(f"FAIL {k}: {got!r} != {want!r}")
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
