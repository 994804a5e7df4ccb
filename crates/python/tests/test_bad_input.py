"""Bad input: a Python exception with a clear message naming the parameter, never a crash.

pyo3 turns a Rust panic into `PanicException`, which derives from BaseException, not Exception:
so `pytest.raises(ValueError)` and the `except Exception` of the garbage test both fail if any
input reaches a panic.
"""

import numpy as np
import pytest

import piezogrip as pg

G = "830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))"


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_coefficients_and_times(bad):
    with pytest.raises(ValueError, match="num"):
        pg.tf([1.0, bad], [1.0, 2.0])
    with pytest.raises(ValueError, match="den"):
        pg.tf([1.0], [1.0, bad])
    with pytest.raises(ValueError, match="T"):
        pg.step_response(pg.tf([1], [1, 1]), [0.0, bad, 2.0])
    with pytest.raises(ValueError, match="sysdata"):
        pg.step_info([0.0, 0.5, bad, 1.0], T=[0, 1, 2, 3])
    with pytest.raises(ValueError, match="gain"):
        pg.closed_loop(bad, 1.0)
    with pytest.raises(ValueError, match="gains"):
        pg.sweep([100.0, bad], [0.0])
    with pytest.raises(ValueError, match="y"):
        pg.identify_plant([0, 1, 2], [0, 1, 1], [0, bad, 1])


def test_mismatched_lengths():
    with pytest.raises(ValueError, match="T"):
        pg.step_info([0.0, 0.5, 1.0], T=[0, 1])
    with pytest.raises(ValueError, match="y"):
        pg.identify_plant(np.arange(10.0), np.ones(10), np.ones(9))
    with pytest.raises(ValueError, match="u"):
        pg.identify_plant(np.arange(10.0), np.ones(8), np.ones(10))


def test_non_monotonic_time():
    with pytest.raises(ValueError, match="T: not strictly increasing: element 2"):
        pg.step_response(pg.tf([1], [1, 1]), [0.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="T: not strictly increasing"):
        pg.step_info([0.0, 0.5, 1.0, 1.0], T=[0, 1, 1, 2])
    with pytest.raises(ValueError, match="t: not strictly increasing"):
        pg.identify_plant([0, 2, 1, 3], [0, 1, 1, 1], [0, 1, 2, 3])


def test_wrong_dtypes_and_shapes():
    with pytest.raises(ValueError, match="num: expected real numbers"):
        pg.tf(["a", "b"], [1, 2])
    with pytest.raises(ValueError, match="den: expected real numbers"):
        pg.tf([1], np.array([1 + 1j, 2]))
    with pytest.raises(ValueError, match="den: expected real numbers"):
        pg.tf([1], np.array([True, False]))
    with pytest.raises(ValueError, match="T: expected a 1-D array"):
        pg.step_response(pg.tf([1], [1, 1]), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="num"):
        pg.tf([[1, 2], [3]], [1, 2])  # ragged
    with pytest.raises(TypeError, match="sys"):
        pg.poles(object())
    with pytest.raises(ValueError, match="expr"):
        pg.tf("830*(s+5.2")
    with pytest.raises(ValueError, match="sign"):
        pg.feedback(pg.tf([1], [1, 1]), 1, sign=3)


def test_unstable_loop_raises():
    # Above the proportional loop's critical gain (1192.4 for eq. (3)).
    with pytest.raises(pg.UnstableError, match="unstable"):
        pg.step_info(pg.closed_loop(1500.0, 0.0))
    with pytest.raises(ValueError, match="unstable"):
        pg.step_info(pg.tf([1], [1, -1]))
    # An integrator has no steady state.
    with pytest.raises(ValueError, match="steady-state"):
        pg.step_info(pg.tf(G))
    # Marginal: poles on the imaginary axis.
    with pytest.raises(ValueError):
        pg.step_info(pg.tf([1], [1, 0, 1]))
    # In a sweep it is reported per point, as NaN and stable=False.
    s = pg.sweep([1500.0], [0.0])
    assert not s["stable"][0, 0] and np.isnan(s["rise_time"][0, 0])
    assert "unstable" in s["failure"][0][0]


def test_tune_and_simulate_bad_options():
    with pytest.raises(ValueError, match="gain"):
        pg.tune(gain=(100.0, 50.0))
    with pytest.raises(ValueError, match="objective"):
        pg.tune(objective="fastest")
    with pytest.raises(ValueError, match="loop"):
        pg.tune(loop="fig2")
    with pytest.raises(ValueError, match="no gains in the box"):
        pg.tune(gain=(1100.0, 1190.0), rate_gain=(0.0, 0.0))
    with pytest.raises(ValueError, match="scenario"):
        pg.simulate("bungee")
    with pytest.raises(ValueError, match="t_end"):
        pg.simulate("force-step", t_end=-1.0)
    with pytest.raises(ValueError, match="power_stage"):
        pg.simulate("force-step", power_stage="steam")
    with pytest.raises(ValueError, match="sample_rate"):
        pg.simulate("force-step", controller="digital", sample_rate=0.0)
    with pytest.raises(ValueError, match="text"):
        pg.Apparatus.from_toml("not = [valid")
    with pytest.raises(OSError, match="path"):
        pg.Apparatus.load("/nonexistent/apparatus.toml")
    with pytest.raises(ValueError, match="method"):
        pg.identify_plant(np.arange(20.0), np.ones(20), np.ones(20), method="guess")
    with pytest.raises(ValueError, match="law"):
        pg.ForceController(law="fig9")
    with pytest.raises(ValueError, match="now_us"):
        pg.ForceController().update(2.5, 0.0, -1)
