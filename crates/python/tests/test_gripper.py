"""The gripper from Python: simulation, tuning, sweeps, identification, the firmware.

References: python-control on the same closed loop (sweep), a brute-force grid search (tune),
the system the data were generated from by scipy (identification), the firmware's documented
control law written out by hand (controller), and physics (an integrating loop has no
steady-state error).
"""

import os
import signal
import threading
import time

import numpy as np
import pytest

import piezogrip as pg

ct = pytest.importorskip("control")


def test_simulate_force_step_returns_arrays_and_summary():
    r = pg.simulate("force-step", seed=1, t_end=1.0)
    tr = r["trace"]
    n = len(tr["time"])
    assert n > 1000
    for k, v in tr.items():
        assert isinstance(v, np.ndarray) and v.shape == (n,), k
    assert np.all(np.diff(tr["time"]) > 0)
    s = r["summary"]
    # G(s) has an integrator (eq. (3)): the loop settles at the setpoint, 2.7 N (§4.1, Test 1).
    # The reference steps to 60 mV at the adder's 22 mV/N (§2.4).
    assert s["setpoint"] == pytest.approx(0.060 / 0.022, rel=1e-9)
    # Friction and the dead zone leave a small error on the apparatus; linearized, none.
    assert s["final_force"] == pytest.approx(s["setpoint"], rel=0.05)
    lin = pg.simulate("force-step", pg.Apparatus().linearized(), seed=1, t_end=3.0)
    assert lin["summary"]["final_force"] == pytest.approx(s["setpoint"], rel=1e-4)
    assert np.all((tr["duty"] >= 0) & (tr["duty"] <= 1))
    # Deterministic: the same seed gives the same trace.
    again = pg.simulate("force-step", seed=1, t_end=1.0)
    assert np.array_equal(again["trace"]["force"], tr["force"])


def test_simulate_digital_and_apparatus_file(tmp_path):
    a = pg.Apparatus()
    path = tmp_path / "a.toml"
    path.write_text(a.to_toml())
    b = pg.load_apparatus(path)
    assert b.to_toml() == a.to_toml()
    r1 = pg.simulate("force-step", b, t_end=0.5, controller="digital", sample_rate=2000)
    r2 = pg.simulate("force-step", str(path), t_end=0.5, controller="digital", sample_rate=2000)
    assert np.array_equal(r1["trace"]["force"], r2["trace"]["force"])
    assert "firmware" in r1["controller"].lower() or "digital" in r1["controller"].lower()


def test_sweep_matches_python_control_on_the_same_loop():
    gains = np.array([100.0, 600.0])
    rates = np.array([0.0, 25.0])
    s = pg.sweep(gains, rates)
    assert s["rise_time"].shape == (2, 2)
    g, r = pg.thesis_plant(), pg.thesis_rate_sensor()
    cg, cr = ct.tf(g.num, g.den), ct.tf(r.num, r.den)
    for i, k in enumerate(gains):
        for j, l in enumerate(rates):
            assert s["gain"][i, j] == k and s["rate_gain"][i, j] == l
            loop = ct.feedback(k * cg, 1 + l * cr)
            t = np.linspace(0, 3.0, 300_001)
            c = ct.step_info(loop, T=t)
            dt = t[1] - t[0]
            assert s["stable"][i, j]
            assert abs(s["rise_time"][i, j] - c["RiseTime"]) <= dt + 1e-12
            assert abs(s["overshoot"][i, j] - c["Overshoot"]) <= 1e-3


def test_sweep_reports_unstable_points_as_python_control_sees_them():
    # The fast sweep path hands unstable points to the full evaluation: at K = 1200 without rate
    # feedback the Fig. 1 loop has a right-half-plane pair (python-control's poles say so), with
    # ℓ = 10 it is stable again. Every point: stable exactly when python-control's poles are all
    # in the open left half-plane; NaN metrics and a reason where unstable.
    gains = np.array([300.0, 1000.0, 1200.0, 1500.0])
    rates = np.array([0.0, 0.5, 2.0, 10.0, 40.0])
    s = pg.sweep(gains, rates)
    g, r = pg.thesis_plant(), pg.thesis_rate_sensor()
    cg, cr = ct.tf(g.num, g.den), ct.tf(r.num, r.den)
    seen_unstable = False
    for i, k in enumerate(gains):
        for j, l in enumerate(rates):
            loop = ct.feedback(k * cg, 1 + l * cr)
            stable = bool(np.all(np.real(ct.poles(loop)) < 0))
            assert s["stable"][i, j] == stable, (k, l)
            if not stable:
                seen_unstable = True
                assert np.isnan(s["rise_time"][i, j]) and np.isnan(s["iae"][i, j])
                assert "unstable" in s["failure"][i][j]
            else:
                assert s["failure"][i][j] is None and np.isfinite(s["rise_time"][i, j])
    assert seen_unstable


def test_tune_beats_a_brute_force_grid():
    best = pg.tune()
    assert best["metrics"]["overshoot"] <= 1e-6
    # No feasible grid point is faster than the tuned optimum (to the search's tolerance).
    ks = np.linspace(50, 1200, 60)
    ls = np.linspace(0, 80, 60)
    s = pg.sweep(ks, ls)
    feasible = s["stable"] & (s["overshoot"] <= 1e-9)
    assert feasible.any()
    assert best["metrics"]["rise_time"] <= np.nanmin(np.where(feasible, s["rise_time"], np.nan)) * (1 + 1e-3)
    # And proportional-only is slower (the thesis's point: rate feedback buys speed).
    p = pg.tune(rate_gain=(0.0, 0.0))
    assert p["metrics"]["rise_time"] > best["metrics"]["rise_time"]


def test_sweep_frame_when_pandas_is_installed():
    pd = pytest.importorskip("pandas")
    f = pg.sweep([100.0, 200.0], [0.0, 5.0, 10.0], as_frame=True)
    assert isinstance(f, pd.DataFrame) and len(f) == 6
    assert list(f["gain"]) == [100.0] * 3 + [200.0] * 3


def test_identify_plant_recovers_the_system_scipy_simulated():
    signal_ = pytest.importorskip("scipy.signal")
    # Eq. (3) simulated by scipy (zero-order hold on a 1 ms grid, step at 0.1 s).
    num = 830.0 * np.poly([-5.2])
    den = np.poly([0.0, -100.0, -50.0, -15.0])
    t = np.round(np.arange(0.0, 2.1, 1e-3), 12)
    u = np.where(t >= 0.1 - 1e-9, 1.0, 0.0)
    _, y, _ = signal_.lsim((num, den), u, t, interp=False)
    fit = pg.identify_plant(t, u, y)
    poles = sorted(p[0] for p in fit["poles"])
    assert np.allclose(poles, [-100.0, -50.0, -15.0, 0.0], rtol=1e-6, atol=1e-9)
    assert fit["zeros"][0][0] == pytest.approx(-5.2, rel=1e-6)
    assert fit["fit"]["r2"] > 1 - 1e-9
    assert isinstance(fit["tf"], pg.TransferFunction)
    assert fit["records"][0]["trigger_time"] == pytest.approx(0.1, abs=1e-9)
    # With noise: standard errors from the Cramer-Rao bound, and the true poles within 3 of them.
    rng = np.random.default_rng(3)
    yn = y + rng.normal(scale=1e-3 * np.max(np.abs(y)), size=y.size)
    fn = pg.identify_plant(t, u, yn)
    got = sorted(fn["poles"], key=lambda p: p[0])
    se = fn["std_errors"]["poles"]
    order = np.argsort([p[0] for p in fn["poles"]])
    for true, p, i in zip([-100.0, -50.0, -15.0], got[:3], order[:3]):
        assert se[i] is not None and se[i] > 0
        assert abs(p[0] - true) <= 3 * se[i], (p, true, se[i])


def test_force_controller_follows_its_documented_law():
    c = pg.ForceController(gain=300.0, rate_gain=25.0, setpoint=2.7)
    # 2.62 V at the gauge is (2.62 - 2.5)/0.044 N; at the adder's 22 mV/N,
    # u = K (r - F - l*rate) with the film's high-pass starting at 0 (firmware docs).
    out = c.update(2.62, 0.001, 1000)
    force = (2.62 - 2.5) / 0.044
    u = 300.0 * (2.7 * 0.022 - force * 0.022)
    assert out.control == pytest.approx(u, abs=2e-3)
    assert out.direction == -1 and out.fault is None
    assert out.duty == pytest.approx(abs(u) / 15.0, abs=1e-4)
    # A NaN reading latches a fault and stops the motor, until reset().
    bad = c.update(float("nan"), 0.0, 2000)
    assert bad.fault is not None and bad.duty == 0.0
    assert c.fault is not None
    c.reset()
    assert c.fault is None


def test_co_simulation_with_a_python_plant():
    # The firmware closing the loop around eq. (3) integrated in Python (forward Euler at
    # 20 us, controller at 1 kHz): the force settles at the setpoint.
    g = pg.thesis_plant()
    a = ct.tf2ss(ct.tf(g.num, g.den))
    A, B, C = np.asarray(a.A), np.asarray(a.B), np.asarray(a.C)
    x = np.zeros((A.shape[0], 1))
    c = pg.ForceController(gain=300.0, rate_gain=25.0, rate_source="derivative", setpoint=2.7)
    h, u = 2e-5, 0.0
    for step in range(int(1.5 / h)):
        if step % 50 == 0:
            f_sig = (C @ x).item()  # force signal, V at 22 mV/N
            gauge = 2.5 + 0.044 * f_sig / 0.022
            out = c.update(gauge, None, step * 20)
            u = out.direction * out.duty * 15.0
        x = x + h * (A @ x + B * u)
    assert (C @ x).item() / 0.022 == pytest.approx(2.7, rel=0.02)


def test_gil_is_released_during_a_long_sweep():
    stamps = []
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=spin)
    th.start()
    time.sleep(0.02)
    t0 = time.perf_counter()
    pg.sweep(np.linspace(50, 1200, 250), np.linspace(0, 80, 250))
    t1 = time.perf_counter()
    stop.set()
    th.join()
    inside = [s for s in stamps if t0 + 0.2 * (t1 - t0) < s < t1 - 0.2 * (t1 - t0)]
    assert t1 - t0 > 0.05
    # With the GIL held no Python thread could run in the middle of the call.
    assert len(inside) >= 5, (len(inside), t1 - t0)


def test_ctrl_c_interrupts_a_sweep():
    timer = threading.Timer(0.1, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        pg.sweep(np.linspace(50, 1200, 2000), np.linspace(0, 80, 200))  # ~400k points
    assert time.perf_counter() - t0 < 5.0
    timer.join()


def test_ctrl_c_interrupts_a_long_simulation():
    # simulate: 10 minutes of simulated impact test takes far longer than the 0.2 s to the signal.
    calls = [
        lambda: pg.simulate("impact", t_end=600.0),
        lambda: pg.simulate("force-step", t_end=600.0, controller="digital"),
    ]
    for call in calls:
        timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
        t0 = time.perf_counter()
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            call()
        # Answered within a few polls of 50 ms, not at the end of the computation.
        assert time.perf_counter() - t0 < 2.0
        timer.join()
