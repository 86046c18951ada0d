#!/usr/bin/env python3
"""The robot example from Python: the pipeline, the controller's actions, a picture.

    python3 examples/python/robot.py OUTPUT_FOLDER

Runs abstract, expand, synthesize and verify on examples/robot.toml into the folder,
asks the controller for its actions at the initial state, checks every cell of the
arena as an initial state in one batched query, and draws the coverage into robot.png.
"""

import sys
from pathlib import Path

import numpy as np

import sense
import sense.plot

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "robot-python")
problem = Path(__file__).resolve().parents[1] / "robot.toml"
stages = sense.run(problem, folder)
for name, s in stages.items():
    print(f"{name:10} {s.seconds:7.3f} s")
print(f"winning states: {stages.synthesize.winning_states}, verified: {stages.verify.passed}")

controller = sense.load(folder / "controller.sense")
print(controller, "columns:", ", ".join(controller.columns))
# The initial NCS state of x0 = (10, 10): no measurement yet (x2 = q), u0 = (1, 1) in flight.
start = [10, 10, np.nan, np.nan, 1, 1, 1, 1]
print("actions at the initial state:", controller.actions(start).tolist())

# Every cell of the arena as x0, in one query: where the controller wins from the start.
cells = np.array([[x, y] for y in range(64) for x in range(64)], dtype=float)
rows = np.column_stack([cells, np.full((len(cells), 2), np.nan), np.ones((len(cells), 4))])
wins = controller.contains(rows)
print(f"initial cells winning: {int(wins.sum())} of {len(cells)}")
assert int(wins.sum()) == int(controller.coverage()["winning"].sum())

sense.plot.coverage(controller, folder / "robot.png")
print(f"picture: {folder / 'robot.png'}")
