#!/usr/bin/env python3
"""Writes dtw_reference.json: seeded random 3-D paths and their distances by
dtaidistance's dtw_ndim.distance (C and Python agree), with and without a
Sakoe-Chiba window. kernels-tests/dtw.rs compares bodygen's DTW with them.

Needs: pip install dtaidistance numpy. From the repository root:
  python3 kernels-tests/oracle/make_dtw_reference.py
"""

import json
from pathlib import Path

import dtaidistance
import numpy as np
from dtaidistance import dtw_ndim

rng = np.random.default_rng(20261213)
cases = []
for k in range(30):
    n, m = int(rng.integers(1, 30)), int(rng.integers(1, 30))
    a = rng.normal(size=(n, 3)).cumsum(axis=0) * 0.05
    b = rng.normal(size=(m, 3)).cumsum(axis=0) * 0.05 + rng.normal(scale=0.05, size=3)
    for window in (None, 1, 2, 5, 17):
        d = dtw_ndim.distance(a, b, window=window, use_c=False)
        dc = dtw_ndim.distance_fast(a, b, window=window)
        assert abs(d - dc) <= 1e-12 * max(1.0, d), (d, dc)
        cases.append({"a": a.tolist(), "b": b.tolist(), "window": window, "distance": d})
out = Path(__file__).resolve().parent / "dtw_reference.json"
out.write_text(json.dumps({"dtaidistance": dtaidistance.__version__, "cases": cases}))
print(f"wrote {len(cases)} cases to {out}")
