#!/usr/bin/env python3
"""Writes heuristics_reference.json: numpy/scipy answers for the heuristics'
building blocks on seeded noisy wrist paths -- the least-squares 3-D line
(numpy SVD), the per-axis parabola in time (numpy.polyfit), and the distance
from targets to the parabola over [0, H] (scipy.optimize.minimize_scalar,
bounded, started from the best of a fine grid). kernels-tests/heuristics.rs
compares bodygen with them.

Needs: pip install numpy scipy. From the repository root:
  python3 kernels-tests/oracle/make_heuristics_reference.py
"""

import json
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

rng = np.random.default_rng(7)
cases = []
for k in range(25):
    n = int(rng.integers(3, 30))
    t = -np.arange(n)[::-1] / 30.0  # seconds, newest sample at 0
    start = rng.normal(scale=0.2, size=3)
    vel = rng.normal(scale=0.6, size=3)
    acc = rng.normal(scale=1.5, size=3)
    pts = start + np.outer(t, vel) + np.outer(t * t, acc) + rng.normal(scale=0.005, size=(n, 3))
    centroid = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - centroid)
    direction = vt[0] * np.sign(np.dot(pts[-1] - pts[0], vt[0]))
    coef = np.stack([np.polyfit(t, pts[:, a], 2) for a in range(3)], axis=1)  # rows a, b, c
    horizon = float(rng.uniform(0.3, 2.0))
    targets = rng.normal(scale=0.5, size=(4, 3))
    distances = []
    for g in targets:
        f = lambda s: float(np.sum((coef[0] * s * s + coef[1] * s + coef[2] - g) ** 2))
        grid = np.linspace(0, horizon, 2001)
        s0 = grid[np.argmin([f(s) for s in grid])]
        lo, hi = max(0.0, s0 - horizon / 2000), min(horizon, s0 + horizon / 2000)
        r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        distances.append(float(np.sqrt(min(r.fun, f(s0), f(0.0), f(horizon)))))
    cases.append({
        "times": t.tolist(), "points": pts.tolist(), "centroid": centroid.tolist(),
        "direction": direction.tolist(), "parabola": coef.tolist(), "horizon": horizon,
        "targets": targets.tolist(), "distances": distances,
    })
out = Path(__file__).resolve().parent / "heuristics_reference.json"
out.write_text(json.dumps({"cases": cases}))
print(f"wrote {len(cases)} cases to {out}")
