"""tools/lcmtable.py and the readers built on it (tools/analyze.py's read_log and series) on
messages whose contents are known: every fixed-size type decodes in one numpy call to the values
the generated per-message decode gives, field for field, at the edges of each integer's range and
for the C encoder's sample; a message of another type or length is refused; the types with
strings have no table. read_log counts the sequence gaps of each log and publisher, merges two
logs in header-time order, and series joins each controller cycle to the plant truth of its
period (the last one, where a restarted plant sent two), leaving out a cycle without one.
    check_lcmtable.py LCM_SAMPLE_ENCODE"""
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
import lcm  # noqa: E402
from analyze import SERIES, read_log, series  # noqa: E402
from checks import report  # noqa: E402
from lcmtable import Table, dtype_of  # noqa: E402
from ufm import bus_stats_t, ctrl_state_t, event_t, header_t, loop_timing_t, plant_truth_t  # noqa: E402

RANGES = {"int8_t": 8, "int16_t": 16, "int32_t": 32, "int64_t": 64}


def fill(m, rng):
    """Every field of m a random value: doubles of all magnitudes and signs, integers over their
    full range (the extremes among them), nested types recursively."""
    for name, typename, dim in zip(m.__slots__, m.__typenames__, m.__dimensions__):
        if typename in RANGES:
            bits = RANGES[typename]
            draw = lambda: int(rng.choice([-(2 ** (bits - 1)), 2 ** (bits - 1) - 1, 0,  # noqa: E731
                                           int(rng.integers(-(2 ** (bits - 1)), 2 ** (bits - 1) - 1))]))
        elif typename == "double":
            draw = lambda: float(rng.standard_normal() * 10.0 ** rng.integers(-300, 300))  # noqa: E731
        else:
            fill(getattr(m, name), rng)
            continue
        if not dim:
            setattr(m, name, draw())
        elif len(dim) == 1:
            setattr(m, name, [draw() for _ in range(dim[0])])
        else:
            setattr(m, name, [[draw() for _ in range(dim[1])] for _ in range(dim[0])])
    return m


def same(m, row) -> list:
    """The fields where a decoded message and a table row differ (none: they agree)."""
    bad = []
    for name in m.__slots__:
        v, r = getattr(m, name), row[name]
        if hasattr(v, "__slots__"):
            bad += [f"{name}.{b}" for b in same(v, r)]
        elif not np.array_equal(np.asarray(v), r):
            bad.append(name)
    return bad


def table_checks(sample_encode: str) -> list:
    checks = []
    rng = np.random.default_rng(19)
    for cls in (header_t, loop_timing_t, ctrl_state_t, plant_truth_t):
        msgs = [fill(cls(), rng) for _ in range(200)]
        t = Table(cls)
        for m in msgs:
            t.append(m.encode())
        bad = [(i, f) for i, m in enumerate(msgs) for f in same(m, t.array[i])]
        objects = all(a.encode() == m.encode() for a, m in zip(t, msgs))
        checks.append((f"{cls.__name__}: 200 random messages, the table equals the generated decode in every field "
                       f"({t.dtype.itemsize + 8} bytes; differing: {bad[:3]}), and iterating gives the messages",
                       not bad and objects and len(t) == 200))
    data = bytes.fromhex(subprocess.run([sample_encode], check=True, capture_output=True, text=True).stdout.strip())
    t = Table(loop_timing_t)
    t.append(data)
    a = t.array[0]
    checks.append(("the C encoder's loop_timing_t sample (2^53 + 1, INT64_MIN/MAX, INT32_MAX, -7): the table "
                   "reads the C bytes as the generated decode does",
                   not same(loop_timing_t.decode(data), a) and int(a["header"]["seq"]) == 2**53 + 1
                   and int(a["misses_wakeup"]) == -2**63 and int(a["skipped"]) == -7))
    for what, data in (("a ctrl_state_t's bytes", ctrl_state_t().encode()), ("a byte short", data[:-1]),
                       ("a byte more", data + b"\0"), ("another fingerprint", b"\0" * 8 + data[8:])):
        try:
            t.append(data)
            checks.append((f"a loop_timing_t table refuses {what}", False))
        except ValueError:
            checks.append((f"a loop_timing_t table refuses {what}", len(t) == 1))
    var = [dtype_of(c) for c in (event_t, bus_stats_t)]
    try:
        Table(event_t)
        refused = False
    except ValueError:
        refused = True
    checks.append(("event_t and bus_stats_t (strings) have no fixed layout; a table of event_t is refused",
                   var == [None, None] and refused))
    return checks


def ctrl(seq, t, mode=1, tau=0.0):
    m = ctrl_state_t()
    m.header.seq, m.header.t_sim, m.header.t_mono_ns = seq, t, int(t * 1e9)
    m.mode, m.tau_cmd, m.zeta_hat = mode, [tau, -tau], [[tau, 2 * tau, 0.0], [3 * tau, 4 * tau, 0.0]]
    return m


def truth(seq, t, theta):
    m = plant_truth_t()
    m.header.seq, m.header.t_sim, m.header.t_mono_ns = seq, t, int(t * 1e9) + 1
    m.theta = [theta, -theta]
    return m


def write(path, msgs):
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for ch, m in msgs:
        log.write_event(int(m.header.t_mono_ns // 1000), ch, m.encode())
    log.close()


def log_checks() -> list:
    checks = []
    with tempfile.TemporaryDirectory() as td:
        a, b = pathlib.Path(td) / "controller.lcmlog", pathlib.Path(td) / "plant.lcmlog"
        dt = 1e-3
        # controller: cycles 0..9 (seq 0..9, cycle 3 lost: a gap of 1), cycle 0 in INIT
        c = [("UFM_CTRL_STATE", ctrl(k, k * dt, mode=0 if k == 0 else 1, tau=float(k))) for k in range(10) if k != 3]
        # plant: periods 0..9 but 5 missing (a gap of 1); period 7 twice (a restart: the second
        # instance from seq 0 in a second log), the later one's theta wins
        p1 = [("UFM_PLANT_TRUTH", truth(k, k * dt, 0.1 * k)) for k in range(8) if k != 5]
        write(a, c)
        write(b, p1)
        p2 = pathlib.Path(td) / "plant.1.lcmlog"
        write(p2, [("UFM_PLANT_TRUTH", truth(0, 7 * dt + 1e-7, 7.5)), ("UFM_PLANT_TRUTH", truth(1, 8 * dt, 0.8)),
                   ("UFM_PLANT_TRUTH", truth(2, 9 * dt, 0.9))])
        lg = read_log([a, b, p2])
        ts = [m.header.t_mono_ns for m in lg["UFM_PLANT_TRUTH"]]
        checks.append((f"read_log: gaps per log and publisher, a restart from seq 0 is none ({lg['gaps']})",
                       lg["gaps"] == {"UFM_CTRL_STATE": 1, "UFM_PLANT_TRUTH": 1}))
        checks.append(("read_log: three logs merged in header-time order, the tables' arrays in the same order",
                       ts == sorted(ts) and len(ts) == 10 and list(lg["UFM_PLANT_TRUTH"].array["header"]["t_mono_ns"]) == ts))
        checks.append(("read_log: the channels without messages are absent, those with them are not",
                       set(lg["absent"]) == {"UFM_TIMING_CTRL", "UFM_TIMING_PLANT", "UFM_EVENTS", "UFM_BUS_STATS"}))
        s = series(lg)
        # RUN cycles 1, 2, 4, 6..9 have a truth (5 has none, 0 is INIT, 3 lost)
        want_t = [k * dt for k in (1, 2, 4, 6, 7, 8, 9)]
        checks.append((f"series: the RUN cycles that have a truth, in order (t {np.round(s['t'] / dt).tolist()})",
                       np.array_equal(s["t"], want_t)))
        checks.append(("series: each cycle joined to its period's truth, the last where there are two (7: 7.5)",
                       np.allclose(s["th1"], [0.1, 0.2, 0.4, 0.6, 7.5, 0.8, 0.9]) and np.allclose(s["th2"], -s["th1"])))
        k = np.round(s["t"] / dt)
        checks.append(("series: the controller's columns by joint and mode (tau, zeta_hat)",
                       np.array_equal(s["tau1"], k) and np.array_equal(s["tau2"], -k) and np.array_equal(s["z1h1"], k)
                       and np.array_equal(s["z2h1"], 2 * k) and np.array_equal(s["z1h2"], 3 * k)
                       and np.array_equal(s["z2h2"], 4 * k)))
        checks.append(("series: every column of closedloop's CSV, in its order", list(s)[:-1] == SERIES))
    return checks


def main() -> int:
    return report(table_checks(sys.argv[1]) + log_checks())


if __name__ == "__main__":
    sys.exit(main())
