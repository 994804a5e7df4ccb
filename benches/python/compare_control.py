"""piezogrip against python-control, side by side in one process.

1. Step metrics of the thesis's closed loop (Figure 1, K = 300, l = 25: order 6):
   `piezogrip.step_info(T)` (exact, grid-independent) against python-control's
   `step_info(T, T=t)` — its `step_response` on a 20,001-point grid, then its metrics.
2. A 100 x 100 (K, l) sweep of rise time and overshoot: `piezogrip.sweep` against the same
   loop in python-control (`feedback` + `step_info` on python-control's default grid at every
   point). python-control is timed on a random subset of the grid (--subset, default 200
   points) and scaled to 10,000 points; the script says so in its output.

Run from an environment with piezogrip (a release wheel: `pip install ./crates/python`) and
python-control installed:

    python benches/python/compare_control.py [--subset N] [--repeat N]

Timings are medians of repeated runs (time.perf_counter). The machine's load matters: quote
the printed figures with the machine they came from.
"""

import argparse
import os
import statistics
import sys
import time

import numpy as np

import piezogrip as pg

try:
    import control as ct
except ImportError:  # pragma: no cover
    sys.exit("python-control is needed for the comparison: pip install control")


def median_time(f, repeat, number=1):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            f()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--subset", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args()

    print(f"piezogrip {pg.__version__}, python-control {ct.__version__}, numpy {np.__version__}, "
          f"{os.cpu_count()} CPUs")

    # 1. step_info of the order-6 closed loop.
    T = pg.closed_loop(300.0, 25.0)
    cT = ct.tf(T.num, T.den)
    assert T.order == 6
    ours = pg.step_info(T)
    t_end = 2.0 * ours["SettlingTime"]
    grid = np.linspace(0.0, t_end, 20_001)
    theirs = ct.step_info(cT, T=grid)
    t_pg = median_time(lambda: pg.step_info(T), a.repeat, number=200)
    t_ct = median_time(lambda: ct.step_info(cT, T=grid), a.repeat)
    print("\n1. step_info, thesis closed loop (Fig. 1, K = 300, l = 25, order 6)")
    print(f"   piezogrip.step_info (exact)                 {t_pg * 1e6:10.1f} us")
    print(f"   python-control step_response+step_info, 20,001 points {t_ct * 1e3:8.2f} ms")
    print(f"   speed-up                                    {t_ct / t_pg:10.0f} x")
    for k in ["RiseTime", "SettlingTime", "Overshoot", "PeakTime"]:
        print(f"   {k:13s} piezogrip {ours[k]:.9g}   python-control {theirs[k]:.9g}")
    print(f"   (python-control's grid step: {grid[1] - grid[0]:.3g} s)")

    # 2. 100 x 100 sweep.
    ks = np.linspace(50.0, 1200.0, 100)
    ls = np.linspace(0.0, 80.0, 100)
    t_sweep = median_time(lambda: pg.sweep(ks, ls), max(3, a.repeat // 2))
    G, R = pg.thesis_plant(), pg.thesis_rate_sensor()
    cG, cR = ct.tf(G.num, G.den), ct.tf(R.num, R.den)
    rng = np.random.default_rng(0)
    pts = [(ks[i], ls[j]) for i, j in zip(rng.integers(0, 100, a.subset), rng.integers(0, 100, a.subset))]

    def control_subset():
        out = []
        for k, l in pts:
            loop = ct.feedback(k * cG, 1 + l * cR)
            try:
                s = ct.step_info(loop)
                out.append((s["RiseTime"], s["Overshoot"]))
            except Exception:  # an unstable point: python-control returns or raises
                out.append((np.nan, np.nan))
        return out

    t0 = time.perf_counter()
    control_subset()
    t_sub = time.perf_counter() - t0
    t_ct_full = t_sub / len(pts) * ks.size * ls.size
    print("\n2. 100 x 100 (K, l) sweep, Fig. 1 loop, rise time + overshoot at every point")
    print(f"   piezogrip.sweep (all 10,000 points, parallel) {t_sweep * 1e3:10.1f} ms")
    print(f"   python-control, {len(pts)} random points        {t_sub:10.2f} s "
          f"({t_sub / len(pts) * 1e3:.2f} ms per point)")
    print(f"   python-control scaled to 10,000 points        {t_ct_full:10.1f} s  (timed on a subset, scaled)")
    print(f"   speed-up                                      {t_ct_full / t_sweep:10.0f} x")


if __name__ == "__main__":
    main()
