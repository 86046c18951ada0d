"""The Python module against the CLI: the same pipeline figures, the same actions, the same errors."""

import csv
import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import sense
import sense.plot
from conftest import ENGINE, SOURCE, cli


@pytest.fixture(scope="module")
def python_run(tmp_path_factory, examples):
    folder = tmp_path_factory.mktemp("py") / "robot"
    return folder, sense.run(examples / "robot.toml", folder)


def test_pipeline_gives_the_cli_figures(robot, python_run):
    _, c = robot
    folder, p = python_run
    assert p.abstract.states == c["abstract"]["states"]
    assert p.abstract.transitions == c["abstract"]["transitions"]
    assert p.expand.states == c["expand"]["states"]
    assert p.expand.transitions == c["expand"]["transitions"]
    assert p.synthesize.winning_states == c["synthesize"]["winning_states"]
    assert p.synthesize.initial_winning is True
    assert p.verify.passed and c["verify"]["passed"]
    controller = sense.load(folder / "controller.sense")
    cov = controller.coverage()
    assert cov["basis"] == "initial"
    assert int(cov["winning"].sum()) == c["coverage"]["winning_cells"]
    assert int((~cov["obstacles"]).sum()) == c["coverage"]["free_cells"]
    assert controller.domain_size == c["synthesize"]["winning_states"]


def random_states(controller, count, seed):
    """States over the robot's (2,2) slots x1/x2/u1/u2, many near the domain: x2 next to x1 or q."""
    rng = np.random.default_rng(seed)
    x1 = rng.integers(0, 64, (count, 2)).astype(float)
    x2 = np.clip(x1 + rng.integers(-1, 2, (count, 2)), 0, 63)
    x2[rng.random(count) < 0.2] = np.nan
    u = rng.integers(-1, 2, (count, 4)).astype(float)
    return np.column_stack([x1, x2, u])


def state_text(row):
    slots = [row[0:2], row[2:4], row[4:6], row[6:8]]
    return "/".join("q" if np.isnan(s).all() else ",".join(f"{v:g}" for v in s) for s in slots)


def test_actions_equal_explore_on_10000_states(robot, tmp_path):
    folder, _ = robot
    controller = sense.load(folder / "controller.sense")
    assert controller.slots == ["x1", "x2", "u1", "u2"]
    for mode in (0, 1):
        states = random_states(controller, 10000, seed=7 + mode)
        listing = tmp_path / f"states{mode}.txt"
        listing.write_text("".join(state_text(r) + "\n" for r in states))
        expected = json.loads(cli("--json", "explore", folder / "controller.sense", "--states", listing,
                                  "--mode", mode).stdout)
        inside, admissible = controller._c.query(states, mode)
        assert len(expected) == len(states)
        assert 1000 < int(inside.sum()) < 10000  # both kinds of states are checked
        for row, e, ins, adm in zip(states, expected, inside, admissible):
            assert bool(ins) == e["in_domain"], state_text(row)
            got = sorted(map(tuple, controller.inputs[adm].tolist())) if e["in_domain"] else []
            assert got == sorted(map(tuple, e["actions"])), state_text(row)


def test_batched_queries_match_single_ones(robot):
    folder, _ = robot
    controller = sense.load(folder / "controller.sense")
    states = random_states(controller, 10**6, seed=3)
    admissible = controller.admissible(states)
    assert admissible.shape == (10**6, 9)
    for i in np.random.default_rng(5).integers(0, 10**6, 200):
        single = controller.actions(states[i])
        assert sorted(map(tuple, single.tolist())) == sorted(map(tuple, controller.inputs[admissible[i]].tolist()))
    first = controller.action(states[:1000])
    has = admissible[:1000].any(axis=1)
    assert np.isnan(first[~has]).all() and not np.isnan(first[has]).any()


def test_off_grid_and_quantised_states(robot):
    folder, _ = robot
    controller = sense.load(folder / "controller.sense")
    start = [10, 10, np.nan, np.nan, 1, 1, 1, 1]
    assert controller.contains(start)
    assert controller.contains([10.3, 9.8, np.nan, np.nan, 1, 1, 1, 1])  # the same cells
    assert not controller.contains([500, 10, np.nan, np.nan, 1, 1, 1, 1])
    assert controller.actions([500, 10, np.nan, np.nan, 1, 1, 1, 1]).shape == (0, 2)


def cli_error(*args):
    r = cli(*args, check=False)
    assert r.returncode != 0
    return r.stderr.strip().removeprefix("sense-engine: ").removeprefix("error: ")


def test_bad_input_raises_the_cli_message(tmp_path):
    missing = tmp_path / "nothing.sense"
    with pytest.raises(sense.InputError) as e:
        sense.load(missing)
    assert str(e.value) in cli_error("dump", missing)
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\ntau = [\n")
    with pytest.raises(sense.InputError) as e:
        sense.abstract(bad, tmp_path / "p.sense")
    assert str(e.value) in cli_error("abstract", bad, "-o", tmp_path / "p.sense")
    assert not (tmp_path / "p.sense").exists()
    assert issubclass(sense.InputError, sense.Error) and issubclass(sense.UsageError, sense.Error)


def test_usage_errors(robot):
    folder, _ = robot
    controller = sense.load(folder / "controller.sense")
    with pytest.raises(sense.UsageError, match="rows of 8 values"):
        controller.admissible(np.zeros((3, 5)))
    with pytest.raises(sense.UsageError, match="mode 7"):
        controller.admissible(np.zeros((1, 8)), mode=7)
    with pytest.raises(sense.UsageError):
        sense.expand(folder / "plant.sense", folder / "x.sense", rule="prolonged", sc="2:", ca=2)
    with pytest.raises(sense.InputError, match="rule"):
        sense.expand(folder / "plant.sense", folder / "x.sense", rule="no_such_rule", sc=2, ca=2)


def test_engines_give_the_same_controller(robot, tmp_path):
    folder, _ = robot
    summaries = {}
    for engine in ("bdd", "explicit", "auto"):
        summaries[engine] = sense.synthesize(folder / "ncs.sense", tmp_path / f"{engine}.sense", spec="reach",
                                             targets=["T1"], engine=engine)
    assert summaries["explicit"].engine == "explicit" and summaries["bdd"].engine == "bdd"
    assert len({s.winning_states for s in summaries.values()}) == 1
    assert len({s.iterations for s in summaries.values()}) == 1
    with pytest.raises(sense.UsageError, match="unknown engine 'fast'"):
        sense.synthesize(folder / "ncs.sense", tmp_path / "x.sense", spec="reach", targets=["T1"], engine="fast")
    assert not (tmp_path / "x.sense").exists()


def test_ltl_and_automaton_specifications(robot, tmp_path):
    folder, _ = robot
    gr = sense.synthesize(folder / "ncs.sense", tmp_path / "gr.sense", spec="generalized_recurrence",
                          targets=["T1", "T2"])
    ltl = sense.synthesize(folder / "ncs.sense", tmp_path / "ltl.sense", spec="ltl", formula="G F T1 & G F T2")
    assert ltl.winning_states == gr.winning_states
    assert ltl.automaton["acceptance"] == "Inf(0) & Inf(1)"
    assert sense.verify(tmp_path / "ltl.sense", folder / "ncs.sense").passed
    hoa = tmp_path / "f.hoa"
    hoa.write_text('HOA: v1\nStates: 2\nStart: 0\nAP: 1 "T1"\nAcceptance: 1 Inf(0)\n--BODY--\n'
                   'State: 0\n[!0] 0\n[0] 1\nState: 1\n[t] 1 {0}\n--END--\n')
    reach = sense.synthesize(folder / "ncs.sense", tmp_path / "hoa.sense", spec="automaton", hoa=hoa)
    assert reach.automaton["reading"].endswith("reach them")
    with pytest.raises(sense.UsageError, match="column 4: the formula ends"):
        sense.synthesize(folder / "ncs.sense", tmp_path / "x.sense", spec="ltl", formula="F (")
    assert not (tmp_path / "x.sense").exists()


def test_plots_are_valid_png_and_svg(robot, tmp_path):
    folder, _ = robot
    controller = sense.load(folder / "controller.sense")
    sense.plot.coverage(controller, tmp_path / "c.png")
    assert (tmp_path / "c.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    run = np.array([[10, 10], [11, 11], [12, 12]], dtype=float)
    sense.plot.trajectory(run, tmp_path / "t.svg", controller=controller)
    assert ET.parse(tmp_path / "t.svg").getroot().tag.endswith("svg")


def test_example_script_runs(tmp_path):
    r = subprocess.run([sys.executable, SOURCE / "examples" / "python" / "robot.py", tmp_path],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "initial cells winning: 2612 of 4096" in r.stdout
    assert (tmp_path / "robot.png").read_bytes()[:4] == b"\x89PNG"


def test_simulate_gives_the_cli_runs(robot, tmp_path):
    folder, _ = robot
    done = []
    got = sense.simulate(folder / "controller.sense", runs=25, seed=4, keep=3, progress=lambda d, n: done.append((d, n)))
    expected = json.loads(cli("--json", "simulate", folder / "controller.sense", "--runs", 25, "--seed", 4,
                              "-o", tmp_path / "sim").stdout)
    for key in ("steps", "violations", "visits", "visits_max", "steps_per_run", "initial", "policy"):
        assert got[key] == expected[key], key
    assert got.violations == 0 and min(got.visits.values()) >= 2
    assert done[-1] == (25, 25) and len(done) == 25
    assert len(got.runs) == 25 and got.runs[3].state.shape[0] == 0  # runs after `keep` have counts only
    first = got.runs[0]
    assert first.state.shape == (first.length + 1, 2) and first.action.shape == (first.length + 1, 2)
    assert np.isnan(first.action[-1]).all() and not np.isnan(first.action[:-1]).any()
    with open(tmp_path / "sim" / "trace.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert np.allclose([[float(r["x0"]), float(r["x1"])] for r in rows], first.state)
    with pytest.raises(sense.UsageError, match="dropouts"):
        sense.simulate(folder / "controller.sense", dropouts=(0.1, 2))


def test_remote_controller_replays_a_simulated_run(robot):
    """Fed the packets the simulated network delivered, the remote controller sends what simulate's did."""
    folder, _ = robot
    path = folder / "controller.sense"
    for seed in (1, 2, 3):
        run = sense.simulate(path, runs=1, seed=seed, policy="first").runs[0]
        rc = sense.RemoteController(path, policy="first")
        assert rc.initial == [10.0, 10.0]
        pending = []
        for k in range(run.length):
            if not np.isnan(run.sensor_delay[k]):
                pending.append(k)
            arrived = [t for t in pending if t + run.sensor_delay[t] <= k + 1e-9]
            pending = [t for t in pending if t not in arrived]
            d = rc.step([(t, run.state[t]) for t in arrived])
            assert d.action is not None, d.why
            assert np.array_equal(d.action, run.action[k]), (seed, k)
            assert d.mode == run.mode[k] and d.consistent_states == run.consistent_states[k]
        assert rc.steps == run.length


def test_remote_controller_refuses_bad_packets(robot):
    folder, _ = robot
    rc = sense.RemoteController(folder / "controller.sense")
    with pytest.raises(sense.UsageError, match="cannot have arrived"):
        rc.step([(3, [10, 10])])
    with pytest.raises(sense.UsageError, match="3 values, the plant state 2"):
        rc.step([(0, [10, 10, 1])])
    d = rc.step([(0, [10, 10])])
    assert d.action is not None
    # A measurement the model cannot explain: counted, and the belief starts again from it.
    surprised = sense.RemoteController(folder / "controller.sense")
    surprised.step([])
    d = surprised.step([(0, [60, 2])])
    assert d.contradicted and d.consistent_states > 1
    # A measurement off the grid: no action; then the controller refuses to go on.
    lost = sense.RemoteController(folder / "controller.sense")
    lost.step([])
    d = lost.step([(0, [500, 2])])
    assert d.action is None and "outside the state grid" in d.why
    with pytest.raises(sense.UsageError, match="cannot go on"):
        lost.step([])


def test_models_as_objects_match_explore(robot):
    folder, summary = robot
    model = sense.load(folder / "ncs.sense")
    assert isinstance(model, sense.Model) and model.rule == "prolonged" and model.delays == ((2, 2), (2, 2))
    assert model.slots == ["x1", "x2", "u1", "u2"]
    assert model.states == summary["expand"]["states"]
    assert model.grids["x1"][0] == {"first": 0.0, "last": 63.0, "eta": 1.0, "points": 64}
    assert {"T1", "T2"} <= set(model.sets)
    for state, action in (("10,10/q/1,1/1,1", (1, 0)), ("11,10/10,10/1,0/1,1", (-1, 1))):
        expected = json.loads(cli("--json", "explore", folder / "ncs.sense", "--state", state, "--inputs",
                                  ",".join(map(str, action)), "--limit", 100).stdout)["steps"][1]["states"]
        got = model.successors(state, action)
        as_text = ["/".join("q" if s[n] == "q" else ",".join(f"{x:g}" for x in s[n]) for n in model.slots)
                   for s in expected]
        assert sorted(got) == sorted(as_text)
    controller = sense.load(folder / "controller.sense")
    assert {"T1", "T2"} <= set(controller.sets)
    assert list(controller.grids)[:4] == ["x1", "x2", "u1", "u2"] and len(controller.grids) == 5
    with pytest.raises(sense.InputError, match="not a state of the model"):
        model.successors("5,21/q/1,1/1,1", (0, 0))  # inside an obstacle
    with pytest.raises(sense.InputError, match="kind plant"):
        sense.load(folder / "plant.sense")


def test_progress_callback_sees_abstraction_and_synthesis(tmp_path, examples):
    events = []
    sense.set_progress(lambda stage, done, total: events.append((stage, done, total)))
    try:
        sense.run(examples / "robot.toml", tmp_path / "r")
    finally:
        sense.set_progress(None)
    stages = {e[0] for e in events}
    assert any(s.startswith("synthesis (") for s in stages), stages
    assert any(s.startswith("abstraction") for s in stages) and "expand" in stages and "verify" in stages, stages
    boxes = [e for e in events if e[0].startswith("abstraction")]
    assert boxes[-1][1] == boxes[-1][2] == 64 * 64  # finished: every grid point's successor box
    seen = len(events)
    sense.run(examples / "robot.toml", tmp_path / "again")
    assert len(events) == seen  # nothing reported once the callback is gone


def test_a_failing_progress_callback_is_reported_and_the_work_goes_on(tmp_path, examples):
    calls = []

    def failing(stage, done, total):
        calls.append(stage)
        raise RuntimeError("a bug in the callback")

    reported = []
    hook = sys.unraisablehook
    sys.unraisablehook = lambda u: reported.append(u)
    sense.set_progress(failing)
    try:
        summary = sense.abstract(examples / "robot.toml", tmp_path / "p.sense")
    finally:
        sense.set_progress(None)
        sys.unraisablehook = hook
    assert len(calls) == 1 and summary.states == 3440 and (tmp_path / "p.sense").exists()
    assert len(reported) == 1 and isinstance(reported[0].exc_value, RuntimeError)


def test_shards_merged_give_the_single_run(tmp_path, examples):
    """abstract(shard=(I, K)) and merge() are `abstract --shard I/K` and `merge`: the same file."""
    import struct

    def payload(path):  # the bytes after the metadata, without the trailing checksum
        data = path.read_bytes()
        return data[32 + struct.unpack_from("<Q", data, 24)[0]:-8]

    problem = examples / "dcdc.toml"
    cli("abstract", problem, "-o", tmp_path / "single.sense", "-q")
    parts = [tmp_path / f"part-{i}.sense" for i in range(3)]
    for i, part in enumerate(parts):
        s = sense.abstract(problem, part, shard=(i, 3), threads=1)
        assert s.states > 0
    merged = sense.merge(reversed(parts), tmp_path / "merged.sense")
    single = json.loads(cli("dump", tmp_path / "single.sense", "--json").stdout)["extra"]["abstraction"]
    assert merged.transitions == single["transitions"] and merged.pairs == single["pairs"]
    assert payload(tmp_path / "merged.sense") == payload(tmp_path / "single.sense")
    with pytest.raises(sense.Error) as e:
        sense.merge(parts[:2], tmp_path / "short.sense")
    assert str(e.value) in cli_error("merge", *parts[:2], "-o", tmp_path / "short.sense")
    assert not (tmp_path / "short.sense").exists()
    with pytest.raises(sense.UsageError, match="shard 3/3 does not exist"):
        sense.abstract(problem, tmp_path / "p.sense", shard=(3, 3))
    assert not (tmp_path / "p.sense").exists()
