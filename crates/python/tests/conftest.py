"""Shared fixtures: seeded random stable systems, drawn from their poles and zeros."""

import numpy as np
import pytest


def random_stable(rng, n_poles, n_zeros, oscillatory=True):
    """A stable SISO system drawn by its poles and zeros (so the true roots are known).

    Poles: real ones in [-20, -0.5] and, when `oscillatory`, complex pairs with damping ratio in
    [0.2, 0.8] and natural frequency in [0.5, 10] rad/s; zeros in the left half-plane, away from
    the poles. Returns (num, den, poles, zeros).
    """
    poles = []
    while len(poles) < n_poles:
        if oscillatory and n_poles - len(poles) >= 2 and rng.random() < 0.5:
            zeta, wn = rng.uniform(0.2, 0.8), rng.uniform(0.5, 10.0)
            re, im = -zeta * wn, wn * np.sqrt(1 - zeta**2)
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(complex(-rng.uniform(0.5, 20.0), 0.0))
    zeros = [complex(-rng.uniform(0.5, 30.0), 0.0) for _ in range(n_zeros)]
    k = rng.uniform(0.5, 5.0)
    den = np.real(np.poly(poles))
    num = k * np.real(np.poly(zeros)) if zeros else np.array([k])
    # Unit DC gain up to k: scale so that the step metrics are of order one.
    num = num * den[-1] / num[-1]
    return num, den, np.array(poles), np.array(zeros)


def match_roots(a, b):
    """Greedy nearest matching; returns the largest distance relative to max(1, |root|)."""
    a, b = list(a), list(b)
    assert len(a) == len(b)
    worst = 0.0
    for z in a:
        j = int(np.argmin([abs(z - w) for w in b]))
        worst = max(worst, abs(z - b[j]) / max(1.0, abs(z)))
        b.pop(j)
    return worst


@pytest.fixture
def rng():
    return np.random.default_rng(20261216)
