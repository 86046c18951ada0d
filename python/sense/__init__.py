"""sense: correct-by-construction controllers for networked control systems.

The pipeline as functions (abstract, expand, synthesize, verify) over the C++
engine, and controllers as objects whose admissible actions can be queried for
one state or a batch of them. Errors are sense.Error, one subclass per kind:
InputError (a bad file or parameter), UsageError (a wrong call), ResourceError
(memory or BDD limits) and InternalError (a bug). docs/python.md has the guide.
"""

from __future__ import annotations

import numpy as _np

from . import _sense
from ._sense import Error, InputError, InternalError, ResourceError, UsageError, set_progress, set_verbosity

__all__ = [
    "Error", "InputError", "UsageError", "ResourceError", "InternalError", "Summary",
    "abstract", "merge", "expand", "synthesize", "verify", "run", "simulate",
    "Controller", "Model", "RemoteController", "load", "set_verbosity", "set_progress",
]

import atexit as _atexit

_atexit.register(set_progress, None)  # no callback into a finalising interpreter


class Summary(dict):
    """A stage's summary (the --json object of its CLI command), also readable as attributes."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


def _paths(plugin_path):
    if plugin_path is None:
        return []
    return [str(plugin_path)] if isinstance(plugin_path, (str, bytes)) or hasattr(plugin_path, "__fspath__") \
        else [str(p) for p in plugin_path]


def abstract(problem, output, *, threads=0, shard=None, plugin_path=None) -> Summary:
    """Abstract the plant of a problem file into a plant model file (`sense-engine abstract`).

    shard: (I, K) abstracts the I-th of K parts of the state grid into a plant-shard file
    (`abstract --shard I/K`); `merge` combines the K files.
    """
    return Summary(_sense.abstract(str(problem), str(output), threads=threads,
                                   shard=None if shard is None else (int(shard[0]), int(shard[1])),
                                   plugin_path=_paths(plugin_path)))


def merge(shards, output) -> Summary:
    """Combine the shard files of `abstract(..., shard=(I, K))` into the plant model (`sense-engine merge`)."""
    return Summary(_sense.merge([str(s) for s in shards], str(output)))


def expand(plant, output, *, rule, sc, ca, options=None, initial_input=None, initial_state=None,
           plugin_path=None) -> Summary:
    """Expand a plant model into the NCS model of a rule (`sense-engine expand`).

    sc, ca: a constant delay N or a range (MIN, MAX) or "MIN:MAX", in sampling periods.
    options: the rule's options, e.g. {"sc_losses": 1}.
    """
    return Summary(_sense.expand(str(plant), str(output), rule=rule, sc=sc, ca=ca, options=dict(options or {}),
                                 initial_input=initial_input, initial_state=initial_state,
                                 plugin_path=_paths(plugin_path)))


def synthesize(ncs, output, *, spec, targets=(), avoid=(), safe=None, options=None, initial_state=None,
               plugin_path=None, engine="auto", formula=None, hoa=None) -> Summary:
    """Synthesize a controller for an NCS model (`sense-engine synthesize`).

    targets, avoid, safe: set names of the model's file or boxes "lo:hi,lo:hi".
    engine: "auto", "bdd" or "explicit", as `--engine` (the controller is the same).
    formula (spec="ltl"), hoa (spec="automaton"): the LTL formula or the HOA file, as
    `--formula` and `--hoa` (docs/specs.md, "LTL and automata").
    """
    return Summary(_sense.synthesize(str(ncs), str(output), spec=spec, targets=list(targets), avoid=list(avoid),
                                     safe=safe, options=dict(options or {}), initial_state=initial_state,
                                     plugin_path=_paths(plugin_path), engine=engine, formula=formula or "",
                                     hoa="" if hoa is None else str(hoa)))


def verify(controller, ncs=None) -> Summary:
    """Check that a controller enforces its specification (`sense-engine verify`).

    The result's `passed` says whether it does; a failure comes with `failure` and a
    `counterexample` path. The model defaults to the one the controller names.
    """
    return Summary(_sense.verify(str(controller), None if ncs is None else str(ncs)))


def simulate(controller, *, runs=1, seed=1, initial=None, steps=None, until_visits=None, delays="uniform",
             trace=None, dropouts=0.0, loss_bound=None, policy="random", substeps=None, disturbance=None,
             disturbance_bound=None, model=None, problem=None, plant=None, force=False, keep=20, progress=None,
             plugin_path=None) -> Summary:
    """The closed loop over a delaying network, as `sense-engine simulate` runs it (docs/simulation.md).

    The remote controller knows only what it received and sent; the plant is the problem's ODE.
    dropouts: a probability, or (sensor, actuator); loss_bound: (sensor, actuator), "none", or
    None for what the model covers; disturbance: "none", "uniform" or "extreme".
    progress(done, runs) is called after each run.
    Returns the summary of `simulate --json` and `runs`: the first `keep` runs (and the first
    violating one) with their steps as numpy arrays (time, state, measurement, action, applied,
    mode, sensor_delay, actuator_delay: NaN where a step has none), the others with counts only.
    """
    d = [float(dropouts)] if _np.ndim(dropouts) == 0 else [float(p) for p in dropouts]
    opt = lambda v: None if v is None else str(v)  # noqa: E731
    out = Summary(_sense.simulate(str(controller), runs=runs, seed=seed, initial=initial, steps=steps,
                                  until_visits=until_visits, delays=delays, trace=opt(trace), dropouts=d,
                                  loss_bound=loss_bound, policy=policy, substeps=substeps, disturbance=disturbance,
                                  disturbance_bound=disturbance_bound, model=opt(model), problem=opt(problem),
                                  plant=opt(plant), force=force, keep=keep, progress=progress,
                                  plugin_path=_paths(plugin_path)))
    out["runs"] = [Summary(r) for r in out["runs"]]
    return out


class Controller:
    """A controller file: its slots, grids and admissible actions.

    A state is a row of numbers, the slots of `slots` one after the other (their axes as
    `columns` names them), in user units; NaN in every column of a slot that waits for its
    first packet (the CLI's q). Values are quantised to their cells; a state off the grid
    has no actions.
    """

    def __init__(self, path):
        self._c = _sense.Controller(str(path))

    path = property(lambda self: self._c.path)
    spec = property(lambda self: self._c.spec)
    rule = property(lambda self: self._c.rule)
    delays = property(lambda self: self._c.delays, doc="((sc_min, sc_max), (ca_min, ca_max))")
    modes = property(lambda self: self._c.modes)
    targets = property(lambda self: self._c.targets)
    slots = property(lambda self: self._c.slots)
    grids = property(lambda self: self._c.grids, doc="per written slot (and the input): its axes")
    sets = property(lambda self: self._c.sets, doc="the named plant sets it carries (obstacles, targets)")
    columns = property(lambda self: self._c.columns)
    domain_size = property(lambda self: self._c.domain_size)
    provenance = property(lambda self: self._c.provenance)
    inputs = property(lambda self: self._c.inputs, doc="the input grid points, one row each (flat order)")

    def __repr__(self):
        return f"<sense.Controller {self.path!r}: {self.spec}, {self.rule}, slots {'/'.join(self.slots)}>"

    def contains(self, states, mode=0):
        """Whether each state (a row, or a (K, n) array) lies in the controller's domain."""
        inside, _ = self._c.query(states, mode, actions=False)
        return bool(inside[0]) if _np.ndim(states) == 1 else inside

    def admissible(self, states, mode=0):
        """A (K, len(inputs)) boolean array: which inputs are admissible at each state."""
        return self._c.query(states, mode)[1]

    def actions(self, state, mode=0):
        """The admissible inputs at one state, as rows of values (none outside the domain)."""
        if _np.ndim(state) != 1:
            raise UsageError("actions: one state (a row of numbers); use admissible() for a batch")
        return self.inputs[self._c.query(state, mode)[1][0]]

    def action(self, states, mode=0):
        """The first admissible input at each state (flat input order), NaN where there is none."""
        adm = _np.atleast_2d(self._c.query(states, mode)[1])
        out = _np.full((adm.shape[0], self.inputs.shape[1]), _np.nan)
        has = adm.any(axis=1)
        out[has] = self.inputs[adm[has].argmax(axis=1)]
        return out[0] if _np.ndim(states) == 1 else out

    def coverage(self, ax=0, ay=1, mode=None):
        """Where the controller wins over two plant-state axes (`sense-engine coverage`).

        A dict of (rows, columns) boolean arrays, row 0 the lowest value of axis ay:
        "winning", "obstacles", "targets" (name -> array), and the cell centres "x", "y".
        "basis": "initial" when a cell wins from the model's initial NCS state for it.
        """
        return self._c.coverage(ax, ay, mode)


def run(problem, folder, *, threads=0, plugin_path=None) -> Summary:
    """The pipeline of a problem file into a folder, as `sense-engine run` makes it: plant.sense,
    then ncs.sense and controller.sense when the problem names delays and a specification
    (its [pipeline] keys), then verify. Returns the stages' summaries by name."""
    import os

    os.makedirs(folder, exist_ok=True)
    path = lambda name: os.path.join(os.fspath(folder), name)  # noqa: E731
    p = _sense.problem_pipeline(str(problem))
    out = Summary(abstract=abstract(problem, path("plant.sense"), threads=threads, plugin_path=plugin_path))
    if p["delays"] is None:
        return out
    (sc, ca) = p["delays"]
    out["expand"] = expand(path("plant.sense"), path("ncs.sense"), rule=p["rule"], sc=sc, ca=ca,
                           options=p["rule_options"], initial_input=p["initial_input"],
                           initial_state=p["initial_state"] if p["initial_input"] is not None else None,
                           plugin_path=plugin_path)
    if not p["spec"]:
        return out
    out["synthesize"] = synthesize(path("ncs.sense"), path("controller.sense"), spec=p["spec"], targets=p["targets"],
                                   avoid=p["avoid"], safe=p["safe"], options=p["spec_options"],
                                   plugin_path=plugin_path)
    out["verify"] = verify(path("controller.sense"), path("ncs.sense"))
    return out


class RemoteController:
    """The remote controller of a controller file, step by step, as a deployment runs it.

    It knows x0 (`initial`, default: the controller's) and u0, and only what it receives and
    sends. Call step() once per sampling instant with the measurement packets that arrived
    since the last call, each (taken_at, state) or, with acknowledgements, (taken_at, state,
    applied_before); it returns the action to send (None when nothing is admissible, with
    `why`: the controller has then lost and refuses further steps).
    """

    def __init__(self, controller, *, initial=None, policy="first", seed=0, model=None, problem=None,
                 plugin_path=None):
        opt = lambda v: None if v is None else str(v)  # noqa: E731
        self._r = _sense.RemoteController(str(controller), initial=initial, policy=policy, seed=seed,
                                          model=opt(model), problem=opt(problem), plugin_path=_paths(plugin_path))

    steps = property(lambda self: self._r.steps, doc="sampling instants so far")
    initial = property(lambda self: self._r.initial)

    def step(self, packets=()):
        d = Summary(self._r.step([tuple(p) for p in packets]))
        if d.action is not None:
            d["action"] = _np.asarray(d.action)
        d["admissible"] = _np.asarray(d.admissible, dtype=float).reshape(len(d.admissible), self._r.input_dimension)
        return d


class Model:
    """An NCS model file: its rule, delays, slots, grids, sets and size, and its successors."""

    def __init__(self, path):
        self._m = _sense.Model(str(path))

    path = property(lambda self: self._m.path)
    rule = property(lambda self: self._m.rule)
    delays = property(lambda self: self._m.delays, doc="((sc_min, sc_max), (ca_min, ca_max))")
    slots = property(lambda self: self._m.slots)
    grids = property(lambda self: self._m.grids, doc="per slot (and the input): its axes (first, last, eta, points)")
    sets = property(lambda self: self._m.sets)
    states = property(lambda self: self._m.states, doc="the number of valid NCS states")

    def __repr__(self):
        return f"<sense.Model {self.path!r}: {self.rule} {self.delays}, slots {'/'.join(self.slots)}>"

    def successors(self, state, action):
        """The NCS states after `action` from `state`, both written as the CLI writes them
        ("10,10/q/1,1/1,1"), as `explore --inputs` lists them."""
        return self._m.successors(state, [float(v) for v in action])


def load(path):
    """Open a controller (Controller) or an NCS model (Model) file."""
    kind = _sense.kind_of(str(path))
    if kind == "controller":
        return Controller(path)
    if kind == "ncs":
        return Model(path)
    raise InputError(f"{path}: sense.load opens controllers and NCS models, not a file of kind {kind}")
