"""Random garbage through every entry point: an exception (a subclass of Exception) or a
result, never a crash, a hang or a pyo3 PanicException (which derives from BaseException)."""

import numpy as np
import pytest

import piezogrip as pg


def garbage_pool():
    return [
        None, True, 0, -1, 3, 10**30, -(10**30), 0.0, -0.0, 1e-300, 1e308, float("nan"),
        float("inf"), -float("inf"), 1j, "", "s", "1/(s+1)", "((((", "s^", "1/0", "s*" * 50,
        "830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))", b"bytes", [], [1], [0], [0, 0], [1, 2, 3],
        [[1, 2], [3]], [[1.0, 2.0], [3.0, 4.0]], ["a", "b"], [None, 1], [float("nan"), 1.0],
        (1, 2), (0.1, 0.9), (0.9, 0.1), (-1, 2), {}, {"a": 1}, object(), np.float32(2.0),
        np.array([]), np.array([np.inf, 1.0]), np.array([1 + 2j, 3]), np.array(["x", "y"]),
        np.zeros((2, 2)), np.arange(5.0)[::2], np.arange(6, dtype=np.int8), np.array(3.0),
        np.ones(4, dtype=bool), np.linspace(0, 1, 7), np.linspace(1, 0, 7), pg.tf([1], [1, 1]),
        pg.tf([1], [1, -1]), pg.tf([1, 0], [1]), pg.Apparatus(), "fig23", "pwm", "digital",
    ]


def call(f, args, kwargs):
    try:
        f(*args, **kwargs)
    except Exception:
        pass  # any ordinary exception is fine; PanicException and crashes are not


ENTRY_POINTS = {
    pg.tf: ["num", "den"],
    pg.TransferFunction: ["num", "den"],
    pg.feedback: ["sys1", "sys2", "sign"],
    pg.poles: ["sys"],
    pg.zeros: ["sys"],
    pg.dc_gain: ["sys"],
    pg.step_response: ["sys", "T", "T_num"],
    pg.step_info: ["sysdata", "T", "T_num", "yfinal", "SettlingTimeThreshold", "RiseTimeLimits"],
    pg.margins: ["sys"],
    pg.margin: ["sys"],
    pg.root_locus: ["sys", "gains"],
    pg.routh: ["p"],
    pg.from_control: ["sys"],
    pg.to_control: ["sys"],
    pg.closed_loop: ["gain", "rate_gain", "plant", "rate_sensor", "loop"],
    pg.loop_transfer: ["gain", "rate_gain", "plant", "rate_sensor", "loop"],
    pg.sweep: ["gains", "rate_gains", "plant", "rate_sensor", "loop", "as_frame"],
    pg.tune: ["plant", "rate_sensor", "loop", "objective", "max_overshoot", "monotonic",
              "gain", "rate_gain", "max_effort", "min_gain_margin", "min_phase_margin"],
    pg.identify_plant: ["t", "u", "y", "zeros", "poles", "method", "critical_gain",
                        "amplitude", "trigger_time"],
    pg.ForceController: ["sample_period", "law", "gain", "rate_gain", "rate_source",
                         "derivative_lowpass", "setpoint_ramp", "force_limit", "setpoint"],
    pg.Apparatus.from_toml: ["text"],
    pg.load_apparatus: ["path"],
}


@pytest.mark.parametrize("f", list(ENTRY_POINTS), ids=lambda f: f.__name__)
def test_random_garbage(f):
    rng = np.random.default_rng(abs(hash(f.__name__)) % 2**32)
    pool = garbage_pool()
    names = ENTRY_POINTS[f]
    # A tune that gets valid arguments runs a whole search: fewer draws for it.
    for _ in range(30 if f is pg.tune else 300):
        n = int(rng.integers(0, len(names) + 1))
        args = [pool[int(rng.integers(len(pool)))] for _ in range(n)]
        call(f, args, {})
        kw = {k: pool[int(rng.integers(len(pool)))] for k in names if rng.random() < 0.4}
        call(f, [], kw)


def test_garbage_methods():
    rng = np.random.default_rng(7)
    pool = garbage_pool()
    g = pg.tf([1, 2], [1, 3, 5])
    c = pg.ForceController()
    for _ in range(500):
        x, y, z = (pool[int(rng.integers(len(pool)))] for _ in range(3))
        for op in (
            lambda: g + x, lambda: x - g, lambda: g * x, lambda: g / x, lambda: x / g,
            lambda: g ** x, lambda: g(x), lambda: g.feedback(x, y), lambda: c.update(x, y, z),
            lambda: c.set_setpoint(x), lambda: c.set_gains(x, y, z), lambda: c.tare(x),
        ):
            call(op, [], {})


def test_garbage_simulate():
    # simulate runs the apparatus (slow), so fewer draws, and short runs.
    rng = np.random.default_rng(11)
    pool = garbage_pool()
    names = ["gain", "rate_gain", "power_stage", "seed", "voltage", "gap", "setpoint",
             "controller", "law", "sample_rate"]
    for _ in range(40):
        kw = {k: pool[int(rng.integers(len(pool)))] for k in names if rng.random() < 0.3}
        sc = ["dc-response", "open-loop-step", "force-step", "impact", "x"][int(rng.integers(5))]
        call(pg.simulate, [sc], {**kw, "t_end": 0.05})
