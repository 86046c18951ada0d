#!/usr/bin/env python3
"""Batched controller queries from Python: seconds for 10^6 states of the robot controller.

    PYTHONPATH=build/release/python python3 bench/python_queries.py [FOLDER]
"""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import sense

root = Path(__file__).resolve().parents[1]
folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "robot"
sense.run(root / "examples" / "robot.toml", folder)
c = sense.load(folder / "controller.sense")
rng = np.random.default_rng(1)
n = 10**6
x1 = rng.integers(0, 64, (n, 2)).astype(float)
x2 = np.clip(x1 + rng.integers(-1, 2, (n, 2)), 0, 63)
states = np.column_stack([x1, x2, rng.integers(-1, 2, (n, 4))]).astype(float)
for _ in range(3):
    t = time.perf_counter()
    admissible = c.admissible(states)
    seconds = time.perf_counter() - t
    print(f"{n} states: {seconds:.3f} s ({int(c.contains(states).sum())} in the domain)")
