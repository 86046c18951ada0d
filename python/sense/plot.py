"""Pictures of controllers and runs with matplotlib (Debian's python3-matplotlib).

Each function draws into a new figure and writes it to `path` when given (the format
from the extension: .png, .svg, .pdf); it returns the figure.
"""

from __future__ import annotations

import os

import matplotlib

if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")  # a script without a display writes files

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

_TARGET_COLOURS = ["#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"]


def _extent(values):
    step = values[1] - values[0] if len(values) > 1 else 1.0
    return values[0] - step / 2, values[-1] + step / 2


def _save(fig, path):
    if path is not None:
        fig.savefig(os.fspath(path), dpi=120, bbox_inches="tight")
    return fig


def coverage(controller, path=None, *, ax=0, ay=1, mode=None, title=None):
    """The cells where the controller wins (green), does not (red), obstacles (dark) and targets."""
    cov = controller.coverage(ax, ay, mode)
    win, obstacles = cov["winning"], cov["obstacles"]
    classes = np.where(obstacles, 2, np.where(win, 1, 0))
    fig, axes = plt.subplots(figsize=(6, 6))
    x0, x1 = _extent(cov["x"])
    y0, y1 = _extent(cov["y"]) if len(cov["y"]) else (-0.5, 0.5)
    axes.imshow(classes, origin="lower", extent=(x0, x1, y0, y1), aspect="auto", interpolation="nearest",
                cmap=ListedColormap(["#f4c7c3", "#b7e4c7", "#444444"]), vmin=0, vmax=2)
    for i, (name, cells) in enumerate(cov["targets"].items()):
        colour = _TARGET_COLOURS[i % len(_TARGET_COLOURS)]
        axes.contourf(cells.astype(float), levels=[0.5, 1.5], colors=[colour], alpha=0.55, origin="lower",
                      extent=(x0, x1, y0, y1))
        axes.plot([], [], color=colour, linewidth=8, alpha=0.55, label=name)
    axes.set_xlabel(f"axis {ax}")
    axes.set_ylabel(f"axis {ay}")
    share = int(win.sum()), int((~obstacles).sum())
    axes.set_title(title or f"{controller.spec}: {share[0]} of {share[1]} free cells winning ({cov['basis']})")
    if cov["targets"]:
        axes.legend(loc="upper right")
    return _save(fig, path)


def trajectory(states, path=None, *, controller=None, ax=0, ay=1, title=None):
    """Runs over two plant-state axes: one (T, n) array of states, or a list of them.

    With a controller, its coverage is drawn below the runs.
    """
    single = isinstance(states, np.ndarray) and states.ndim == 2
    runs = [states] if single else [np.asarray(s) for s in states]
    if controller is not None:
        fig = coverage(controller, ax=ax, ay=ay, title=title)
        axes = fig.axes[0]
    else:
        fig, axes = plt.subplots(figsize=(6, 6))
        axes.set_xlabel(f"axis {ax}")
        axes.set_ylabel(f"axis {ay}")
        if title:
            axes.set_title(title)
    for run in runs:
        axes.plot(run[:, ax], run[:, ay], "-", color="black", linewidth=1)
        axes.plot(run[0, ax], run[0, ay], "o", color="red")
    return _save(fig, path)
