#!/usr/bin/env python3
"""LTL and automaton specifications against the built-in ones (docs/specs.md, "LTL and automata").

    python3 bench/ltl_bench.py [build/release/bin/sense-engine]

Each case synthesizes on the same NCS model with the CLI (`--json`: its own timing of the whole
synthesize command and of the fixed point) and writes bench/results/ltl.md and ltl.csv.
"""

import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

root = Path(__file__).resolve().parents[1]
engine = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "build" / "release" / "bin" / "sense-engine"
examples = root / "examples"

# (model, label, synthesize arguments)
CASES = [
    ("robot", "generalized_recurrence T1 T2", ["--spec", "generalized_recurrence", "--target", "T1", "--target", "T2"]),
    ("robot", "ltl G F T1 & G F T2", ["--spec", "ltl", "--formula", "G F T1 & G F T2"]),
    ("robot", "reach T1", ["--spec", "reach", "--target", "T1"]),
    ("robot", "ltl F T1", ["--spec", "ltl", "--formula", "F T1"]),
    ("robot", "ltl F (T1 & F (T2 & F T1))", ["--spec", "ltl", "--formula", "F (T1 & F (T2 & F T1))"]),
    ("robot", "hoa robot-sequence.hoa", ["--spec", "automaton", "--hoa", str(examples / "robot-sequence.hoa")]),
    ("robot", "ltl G F T1 & F G !T2 (parity)", ["--spec", "ltl", "--formula", "G F T1 & F G !T2"]),
    ("robot", "ltl G (T1 -> F T2) & G F T1", ["--spec", "ltl", "--formula", "G (T1 -> F T2) & G F T1"]),
    ("dcdc-stay", "persistence T", ["--spec", "persistence", "--target", "T"]),
    ("dcdc-stay", "ltl F G T", ["--spec", "ltl", "--formula", "F G T"]),
]


def sh(args, cwd):
    r = subprocess.run([str(engine), *args], cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(args)}: {r.stderr}")
    return r.stdout


def main():
    with tempfile.TemporaryDirectory() as scratch:
        run_cases(Path(scratch))


def run_cases(work):
    models = {}
    # robot: the example's model, (2,2) delays; dcdc-stay: SCOTS's DC-DC with a box to reach and stay in.
    sh(["run", str(examples / "robot.toml"), "-o", "robot", "--quiet", "--no-verify"], work)
    models["robot"] = work / "robot" / "ncs.sense"
    problem = (examples / "scots-dcdc.toml").read_text() + (
        '\n[sets.T]\nbox = [[1.2, 1.5], [5.6, 5.8]]\nmode = "inner"\n')
    (work / "dcdc-stay.toml").write_text(problem)
    sh(["abstract", "dcdc-stay.toml", "-o", "dcdc-plant.sense", "--quiet"], work)
    sh(["expand", "dcdc-plant.sense", "--rule", "prolonged", "--delays", "2,2", "-o", "dcdc-ncs.sense", "--quiet"],
       work)
    models["dcdc-stay"] = work / "dcdc-ncs.sense"

    rows = []
    for model, label, args in CASES:
        print(f"ltl: {model} {label}...", file=sys.stderr)
        j = json.loads(sh(["synthesize", str(models[model]), *args, "-o", "c.sense", "--json"], work))
        automaton = j.get("automaton", {})
        rows.append({"model": model, "specification": label, "automaton_states": automaton.get("states", ""),
                     "reading": automaton.get("reading", ""), "winning_states": j["winning_states"],
                     "initial_winning": j["initial_winning"], "fixed_point_s": f"{j['fixed_point_seconds']:.3f}",
                     "synthesize_s": f"{j['seconds']:.3f}"})
    out = root / "bench" / "results"
    with open(out / "ltl.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    md = ["# LTL and automaton specifications",
          "",
          "`python3 bench/ltl_bench.py` (the CLI's `synthesize --json`). *robot*: the robot example's model "
          "(prolonged, (2,2)); *dcdc-stay*: SCOTS's DC-DC (tau 0.05) with the box T = [1.2, 1.5] x [5.6, 5.8] "
          "(inner), (2,2). *winning*: states of the model, or of its product with the automaton (`aut` a slot) "
          "for ltl and hoa rows; *initial*: whether the model's initial state wins. *synthesize s*: the whole "
          "command (reading the model, the product, the fixed point, writing the controller).",
          "",
          "| model | specification | automaton states | played as | winning | initial | fixed point s | synthesize s |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['model']} | `{r['specification']}` | {r['automaton_states']} | {r['reading']} | "
                  f"{r['winning_states']} | {r['initial_winning']} | {r['fixed_point_s']} | {r['synthesize_s']} |")
    (out / "ltl.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
