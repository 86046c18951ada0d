"""The Python module against the CLI: the same pipeline figures, the same actions, the same errors."""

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
