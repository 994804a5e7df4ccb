"""Transfer functions and analysis against python-control, numpy and closed forms.

Every reference here is independent of piezogrip: the poles and zeros a system was drawn from,
numpy's roots, python-control's step response on a fine grid (whose instants are quantized to
its grid step, so a time metric may differ from the exact one by up to one step), and the
MATLAB stepinfo example that python-control's own tests use.
"""

import pickle

import numpy as np
import pytest

import piezogrip as pg
from conftest import match_roots, random_stable

ct = pytest.importorskip("control")

KEYS = [
    "RiseTime",
    "SettlingTime",
    "SettlingMin",
    "SettlingMax",
    "Overshoot",
    "Undershoot",
    "Peak",
    "PeakTime",
    "SteadyStateValue",
]


def test_poles_and_zeros_to_1e8_on_seeded_random_systems(rng):
    for _ in range(200):
        n = int(rng.integers(1, 7))
        m = int(rng.integers(0, n))
        num, den, p_true, z_true = random_stable(rng, n, m)
        g = pg.tf(num, den)
        assert match_roots(pg.poles(g), p_true) < 1e-8
        assert match_roots(pg.poles(g), ct.poles(ct.tf(num, den))) < 1e-8
        if m:
            assert match_roots(pg.zeros(g), z_true) < 1e-8


def test_dc_gain_and_feedback_match_python_control(rng):
    for _ in range(50):
        num, den, _, _ = random_stable(rng, 4, 1)
        hn, hd, _, _ = random_stable(rng, 2, 0)
        g, h = pg.tf(num, den), pg.tf(hn, hd)
        cg, chh = ct.tf(num, den), ct.tf(hn, hd)
        assert pg.dc_gain(g) == pytest.approx(float(ct.dcgain(cg)), rel=1e-12)
        cl = pg.feedback(g, h)
        ccl = ct.feedback(cg, chh)
        assert match_roots(pg.poles(cl), ct.poles(ccl)) < 1e-8
        assert pg.dc_gain(cl) == pytest.approx(float(ct.dcgain(ccl)), rel=1e-9)
        # positive feedback, and the method form
        assert match_roots(
            pg.poles(g.feedback(h, sign=1)), ct.poles(ct.feedback(cg, chh, sign=1))
        ) < 1e-7


def test_step_response_matches_python_control_at_the_samples(rng):
    for _ in range(20):
        num, den, _, _ = random_stable(rng, int(rng.integers(2, 6)), 1)
        t = np.linspace(0.0, 10.0, 2001)
        tp, yp = pg.step_response(pg.tf(num, den), t)
        _, yc = ct.step_response(ct.tf(num, den), T=t)
        assert np.array_equal(tp, t)
        assert np.max(np.abs(yp - yc)) < 1e-8 * max(1.0, np.max(np.abs(yc)))


def test_matlab_stepinfo_example():
    # MATLAB's stepinfo documentation example, as in python-control's timeresp_test.py. MATLAB
    # takes its instants and extremes at the samples of its own (coarse) grid, so the exact
    # values differ from its printed ones by up to a few hundredths here.
    g = pg.tf([1, 5, 5], [1, 1.65, 5, 6.5, 2])
    s = pg.step_info(g)
    assert s["RiseTime"] == pytest.approx(3.8456, abs=5e-3)
    assert s["SettlingTime"] == pytest.approx(27.9762, abs=5e-3)
    assert s["Overshoot"] == pytest.approx(7.4915, abs=0.03)
    assert s["Peak"] == pytest.approx(2.6873, abs=1e-3)
    assert s["PeakTime"] == pytest.approx(8.0530, abs=0.05)
    # python-control on a 0.1 ms grid agrees with the exact values to its step.
    t = np.linspace(0, 40, 400_001)
    c = ct.step_info(ct.tf([1, 5, 5], [1, 1.65, 5, 6.5, 2]), T=t)
    for k in ["RiseTime", "SettlingTime", "PeakTime"]:
        assert abs(s[k] - c[k]) <= 1e-4 + 1e-9, k
    for k in ["Overshoot", "Peak", "SettlingMin", "SettlingMax"]:
        assert s[k] == pytest.approx(c[k], rel=1e-5), k
    assert s["SteadyStateValue"] == pytest.approx(2.5, rel=1e-12)


def test_step_info_matches_python_control_within_its_grid_step(rng):
    checked = 0
    for _ in range(40):
        n = int(rng.integers(1, 7))
        num, den, _, _ = random_stable(rng, n, int(rng.integers(0, n)))
        g = pg.tf(num, den)
        s = pg.step_info(g)
        t_end = 1.5 * s["SettlingTime"] + 1.0
        t = np.linspace(0.0, t_end, 20_001)
        dt = t[1] - t[0]
        c = ct.step_info(ct.tf(num, den), T=t)
        assert set(s) == set(KEYS)
        # Each python-control instant is the first sample at or after the exact one.
        assert abs(s["RiseTime"] - c["RiseTime"]) <= dt + 1e-12
        assert -1e-9 <= c["SettlingTime"] - s["SettlingTime"] <= dt + 1e-9
        assert s["SteadyStateValue"] == pytest.approx(c["SteadyStateValue"], rel=1e-12)
        # Values at a sample differ from the exact extreme by at most |y'|·dt.
        _, y = ct.step_response(ct.tf(num, den), T=t)
        slope = np.max(np.abs(np.diff(y))) + 1e-12
        yinf = abs(s["SteadyStateValue"])
        assert abs(s["Overshoot"] - c["Overshoot"]) <= 100 * slope / yinf
        assert abs(s["Undershoot"] - c["Undershoot"]) <= 100 * slope / yinf
        assert abs(s["SettlingMin"] - c["SettlingMin"]) <= slope
        if s["Overshoot"] > 1.0:
            # A real peak: its time is a root of y', python-control's the nearest sample. (For a
            # monotone response the "peak" is the end of the record, which differs by design.)
            assert abs(s["Peak"] - c["Peak"]) <= slope
            assert abs(s["PeakTime"] - c["PeakTime"]) <= dt + 1e-9
            assert abs(s["SettlingMax"] - c["SettlingMax"]) <= slope
            checked += 1
    assert checked >= 5


def test_step_info_options_and_data():
    g = pg.tf([1.0], [0.2, 1.0])  # 1/(0.2 s + 1): closed forms
    s = pg.step_info(g, RiseTimeLimits=(0.05, 0.95), SettlingTimeThreshold=0.05)
    assert s["RiseTime"] == pytest.approx(0.2 * np.log(0.95 / 0.05), rel=1e-10)
    assert s["SettlingTime"] == pytest.approx(0.2 * np.log(20.0), rel=1e-10)
    # From samples of the exact response: linear interpolation between samples.
    t = np.linspace(0, 3, 30001)
    y = 1 - np.exp(-t / 0.2)
    d = pg.step_info(y, T=t, yfinal=1.0)
    assert d["RiseTime"] == pytest.approx(0.2 * np.log(9.0), abs=1e-4)
    assert d["SettlingTime"] == pytest.approx(0.2 * np.log(50.0), abs=1e-4)
    c = ct.step_info(y, T=t, yfinal=1.0)
    assert abs(d["RiseTime"] - c["RiseTime"]) <= t[1]


def test_margins_match_python_control(rng):
    for _ in range(30):
        num, den, _, _ = random_stable(rng, 3, 0, oscillatory=False)
        k = rng.uniform(2.0, 30.0)
        loop = pg.tf(k * num, den)
        gm, pm, wcg, wcp = ct.margin(ct.tf(k * num, den))
        pgm, ppm, pwcg, pwcp = pg.margin(loop)
        m = pg.margins(loop)
        assert pgm == pytest.approx(gm, rel=1e-6)
        assert m["gain_margin"] == pytest.approx(gm, rel=1e-6)
        assert m["gain_margin_db"] == pytest.approx(20 * np.log10(gm), rel=1e-6)
        if np.isfinite(pm):
            assert ppm == pytest.approx(pm, rel=1e-6, abs=1e-6)
            assert pwcp == pytest.approx(wcp, rel=1e-6)
        if np.isfinite(wcg):
            assert pwcg == pytest.approx(wcg, rel=1e-6)


def test_root_locus_against_numpy_roots(rng):
    num, den, _, _ = random_stable(rng, 4, 1)
    gains = np.concatenate([[0.0], np.geomspace(1e-2, 1e2, 50)])
    roots, k = pg.root_locus(pg.tf(num, den), gains)
    assert roots.shape == (len(gains), 4)
    assert np.array_equal(k, gains)
    for i, g in enumerate(gains):
        ref = np.roots(np.polyadd(den, g * num))
        assert match_roots(roots[i], ref) < 1e-8
    r_default, k_default = pg.root_locus(pg.tf(num, den))
    assert r_default.shape == (len(k_default), 4) and k_default[0] == 0.0


def test_routh_counts_right_half_plane_roots(rng):
    for _ in range(100):
        n = int(rng.integers(1, 8))
        roots = rng.normal(size=n) * 3 + 1j * 0
        # pair half of them into complex conjugates
        r = []
        for x in roots[: n // 2]:
            r += [complex(x, abs(x) + 0.5), complex(x, -abs(x) - 0.5)]
        r += [complex(x, 0) for x in roots[n // 2 * 2 :]]
        p = np.real(np.poly(r))
        rhp = sum(1 for z in r if z.real > 0)
        t = pg.routh(p)
        assert t["sign_changes"] == rhp
        assert t["stable"] == (rhp == 0)
        assert len(t["rows"]) == len(p)


def test_thesis_closed_loop_is_the_one_python_control_builds():
    g, r = pg.thesis_plant(), pg.thesis_rate_sensor()
    cg, cr = ct.tf(g.num, g.den), ct.tf(r.num, r.den)
    # Figure 1: u = K (r - F - l R F)  =>  T = K G / (1 + K G (1 + l R))
    t = pg.closed_loop(300.0, 25.0)
    ref = ct.feedback(300 * cg, 1 + 25 * cr)
    assert match_roots(pg.poles(t), ct.poles(ref)) < 1e-8
    assert pg.dc_gain(t) == pytest.approx(1.0, rel=1e-12)
    # The expression form and the coefficient form agree.
    assert match_roots(pg.poles(pg.tf("830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))")), [0, -100, -50, -15]) < 1e-12


def test_round_trips(rng):
    num, den, _, _ = random_stable(rng, 5, 2)
    g = pg.tf(num, den)
    c = pg.to_control(g)
    assert isinstance(c, ct.TransferFunction)
    back = pg.from_control(c)
    np.testing.assert_allclose(back.num / back.den[0], g.num / g.den[0], rtol=1e-14)
    np.testing.assert_allclose(back.den / back.den[0], g.den / g.den[0], rtol=1e-14)
    assert np.allclose(g.to_control().num[0][0], c.num[0][0])
    # A state-space system too.
    back2 = pg.from_control(ct.tf2ss(c))
    assert match_roots(pg.poles(back2), pg.poles(g)) < 1e-8
    # python-control systems are accepted wherever a system is.
    assert pg.dc_gain(c) == pytest.approx(pg.dc_gain(g), rel=1e-12)
    # The string form parses back.
    again = pg.tf(str(g))
    assert match_roots(pg.poles(again), pg.poles(g)) < 1e-8
    # Pickle.
    p = pickle.loads(pickle.dumps(g))
    assert np.array_equal(p.num, g.num) and np.array_equal(p.den, g.den)
    # Arithmetic against python-control's.
    h = pg.tf([1, 2], [1, 3, 5])
    ch = ct.tf([1, 2], [1, 3, 5])
    for ours, theirs in [
        (g * h, c * ch),
        (g + h, c + ch),
        (g - h, c - ch),
        (g / h, c / ch),
        (2 * g, 2 * c),
        (1 + g, 1 + c),
        (-g, -c),
        (h**2, ch * ch),
    ]:
        assert match_roots(pg.poles(ours), ct.poles(theirs)) < 1e-7
    assert g(1j) == pytest.approx(complex(c(1j)), rel=1e-12)


def test_inputs_are_not_copied_or_modified():
    t = np.linspace(0, 1, 101)
    t.setflags(write=False)  # read-only arrays are accepted
    before = t.copy()
    pg.step_response(pg.tf([1], [1, 1]), t)
    assert np.array_equal(t, before)
    y = 1 - np.exp(-np.linspace(0, 8, 801))
    pg.step_info(y, T=np.linspace(0, 8, 801))
    # Integer and list inputs are converted.
    assert pg.dc_gain(pg.tf([2], [1, 4])) == 0.5
    assert pg.dc_gain(pg.tf(np.array([2]), np.array([1, 4], dtype=np.int32))) == 0.5
