"""piezogrip quickstart: the thesis's force loop analysed, tuned, simulated and plotted.

Run it as a script (`python examples/python/quickstart.py`) or cell by cell in a notebook
(each `# %%` is a cell). Needs `pip install ./crates/python`; matplotlib is optional (the
figure is saved to piezogrip-quickstart.png in the temp directory when it is installed), python-control too.
"""

# %% The models of the thesis: the plant G(s), eq. (3), and the PVDF rate sensor R(s), eq. (4)
import numpy as np

import piezogrip as pg

G = pg.tf("830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))")  # drive volts -> force signal volts
R = pg.thesis_rate_sensor()                           # 1e6 s / (s^2 + 1.4e4 s + 1.8e9)
print("G(s) =", G)
print("poles of G:", np.round(pg.poles(G), 3))

# %% Figure 1's loop, u = K (r - F - l dF): proportional only, then with rate feedback (Test 1)
P = pg.feedback(300 * G)                 # K = 300, l = 0
T = pg.feedback(300 * G, 1 + 25 * R)     # K = 300, l = 25: the same as pg.closed_loop(300, 25)
for name, sys in [("K = 300, l = 0 ", P), ("K = 300, l = 25", T)]:
    s = pg.step_info(sys)  # python-control's keys, exact whatever the time grid
    print(f"{name}: rise {s['RiseTime'] * 1e3:6.1f} ms, overshoot {s['Overshoot']:5.2f} %, "
          f"settling {s['SettlingTime'] * 1e3:6.1f} ms")

# %% Stability: margins of the loop transfer, Routh-Hurwitz, the critical gain of the P loop
m = pg.margins(pg.loop_transfer(300.0, 25.0))
print(f"gain margin {m['gain_margin_db']:.1f} dB, phase margin {m['phase_margin']:.1f} deg")
gains = np.linspace(0, 2000, 401)
roots, _ = pg.root_locus(G, gains)
unstable = gains[np.any(roots.real > 0, axis=1)]
print(f"proportional loop unstable from K = {unstable[0]:.0f} (root locus, 5-V/V steps)")
print("Routh at K = 1500:", pg.routh(pg.closed_loop(1500.0))["sign_changes"], "roots in the RHP")
try:
    pg.step_info(pg.closed_loop(1500.0))
except pg.UnstableError as e:
    print("step_info refuses an unstable loop:", e)

# %% Tune: the fastest step without overshoot (the thesis's design problem, Chapter I)
best = pg.tune()
print(f"tuned: K = {best['gain']:.1f}, l = {best['rate_gain']:.2f}, "
      f"rise {best['metrics']['rise_time'] * 1e3:.1f} ms, {best['evaluations']} evaluations")
p_only = pg.tune(rate_gain=(0.0, 0.0))
print(f"best with l = 0: K = {p_only['gain']:.1f}, rise {p_only['metrics']['rise_time'] * 1e3:.1f} ms")

# %% A map of the (K, l) plane
sw = pg.sweep(np.linspace(50, 1200, 60), np.linspace(0, 80, 60))
print(f"sweep: {np.count_nonzero(sw['stable'])} of {sw['stable'].size} points stable, "
      f"{np.count_nonzero(sw['overshoot'] <= 1e-9)} without overshoot")

# %% The simulated apparatus (PWM, backlash, friction, contact, sensors): Test 1's force step
run = pg.simulate("force-step", gain=300.0, rate_gain=25.0, t_end=1.0)
tr, summary = run["trace"], run["summary"]
print(f"apparatus: final force {summary['final_force']:.3f} N of {summary['setpoint']:.3f} N, "
      f"overshoot {summary['overshoot']:.2f} %")

# %% The firmware's controller in your own loop (here eq. (3) integrated by forward Euler)
ctl = pg.ForceController(gain=300.0, rate_gain=25.0, rate_source="derivative", setpoint=2.7)
num, den = G.num / G.den[0], G.den / G.den[0]
n = len(den) - 1
A = np.zeros((n, n)); A[0, :] = -den[1:]; A[1:, :-1] = np.eye(n - 1)   # controllable form
C = np.zeros(n); C[n - len(num):] = num
x, u, h = np.zeros(n), 0.0, 2e-5
for k in range(int(1.0 / h)):
    if k % 50 == 0:  # 1 kHz
        gauge = 2.5 + 0.044 * (C @ x) / 0.022  # force signal (22 mV/N) -> gauge volts (44 mV/N)
        out = ctl.update(gauge, None, k * 20)
        u = out.direction * out.duty * 15.0
    dx = A @ x
    dx[0] += u
    x = x + h * dx
print(f"co-simulation: force {(C @ x) / 0.022:.3f} N after 1 s (setpoint 2.7 N)")

# %% Plots, when matplotlib is installed
try:
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib not installed: no figure")
else:
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for name, sys in [("l = 0", P), ("l = 25", T)]:
        t, y = pg.step_response(sys, np.linspace(0, 1, 1001))
        ax[0].plot(t, y, label=f"K = 300, {name}")
    ax[0].set(xlabel="t (s)", ylabel="F / r", title="Linear model (Fig. 1)")
    ax[0].legend()
    ax[1].plot(tr["time"], tr["force"], label="force")
    ax[1].plot(tr["time"], tr["reference"] / 0.022, "--", label="setpoint")
    ax[1].set(xlabel="t (s)", ylabel="N", title="Simulated apparatus")
    ax[1].legend()
    im = ax[2].pcolormesh(sw["gain"], sw["rate_gain"], sw["rise_time"] * 1e3, shading="auto")
    ax[2].plot(best["gain"], best["rate_gain"], "r*", ms=12, label="tuned")
    ax[2].set(xlabel="K", ylabel="l", title="Rise time (ms)")
    fig.colorbar(im, ax=ax[2])
    fig.tight_layout()
    import os
    import tempfile

    path = os.path.join(tempfile.gettempdir(), "piezogrip-quickstart.png")
    fig.savefig(path, dpi=100)
    print("figure:", path)
