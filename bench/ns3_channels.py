#!/usr/bin/env python3
"""sense-ns3 over the example channels: the robot example (prolonged, delays (2,2)) and robot16
under rule information (--sc 1:2 --ca 1:2), 20 runs per channel -> bench/results/ns3.md, .csv.

    python3 bench/ns3_channels.py [BUILD_BIN] [RESULTS]   (default: build/release/bin, bench/results)
"""

import csv
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

root = Path(__file__).resolve().parents[1]
bin_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "build" / "release" / "bin"
results = Path(sys.argv[2]) if len(sys.argv) > 2 else root / "bench" / "results"
engine, ns3 = str(bin_dir / "sense-engine"), str(bin_dir / "sense-ns3")
work = Path(tempfile.mkdtemp(prefix="sense-ns3-bench-"))
examples = root / "examples"


def sh(*args):
    subprocess.run(args, check=True, cwd=work)


sh(engine, "-q", "run", str(examples / "robot.toml"), "-o", "robot")
sh(engine, "-q", "abstract", str(examples / "robot16.toml"), "-o", "plant16.sense")
sh(engine, "-q", "expand", "plant16.sense", "--rule", "information", "--sc", "1:2", "--ca", "1:2",
   "--initial-input", "1,1", "--rule-option", "order=interleaved", "-o", "info.sense")
sh(engine, "-q", "synthesize", "info.sense", "--spec", "generalized_recurrence", "--target", "T1",
   "--target", "T2", "--initial-state", "0,10", "-o", "info-controller.sense")
controllers = [("prolonged (2,2)", ["robot/controller.sense"]),
               ("information 1:2,1:2", ["info-controller.sense", "--initial", "0,10"])]

rows = []
for channel in ["office-lan", "uplink", "uplink-overloaded", "uplink-bufferbloat", "wlan", "wlan-edge"]:
    for name, controller in controllers:
        t = time.perf_counter()
        out = subprocess.run([ns3, "run", *controller, "--channel", str(examples / "ns3" / f"{channel}.toml"),
                              "--runs", "20", "-o", "out", "--json"], cwd=work, capture_output=True, text=True)
        wall = time.perf_counter() - t
        if out.returncode not in (0, 1):
            sys.exit(f"{channel} {name}: exit {out.returncode}: {out.stderr}")
        j = json.loads(out.stdout)
        n = j["network"]
        hist = lambda c: " ".join(f"{k}:{v}" for k, v in c["periods"].items())
        rows.append({
            "channel": channel, "controller": name, "runs": j["runs"], "steps": j["steps"],
            "violations": j["violations"], "mismatches": j["reconstruction_mismatches"],
            "sensor_periods": hist(n["sensor"]), "actuator_periods": hist(n["actuator"]),
            "sensor_p99_s": n["sensor"]["delay_seconds"]["p99"], "actuator_p99_s": n["actuator"]["delay_seconds"]["p99"],
            "lost": f'{n["sensor"]["lost"]}+{n["actuator"]["lost"]}',
            "late": f'{n["sensor"]["late"]}+{n["actuator"]["late"]}',
            "within_bounds": n["within_bounds"], "simulated_s": n["simulated_seconds"], "seconds": round(wall, 2),
        })
        print(rows[-1], flush=True)

results.mkdir(parents=True, exist_ok=True)
with open(results / "ns3.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
    w.writeheader()
    w.writerows(rows)
with open(results / "ns3.md", "w") as f:
    f.write("# sense-ns3 over the example channels\n\n"
            "`python3 bench/ns3_channels.py` (20 runs per row, seeds 1..20; delays in periods as the model "
            "counts them, packets per value; lost and late: sensor + actuator packets; seconds: wall clock "
            "of the 20 runs).\n\n"
            "| channel | controller | steps | violations | mismatches | measurement delays | action delays "
            "| p99 s (sensor, actuator) | lost | late | within bounds | simulated s | seconds |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        f.write(f'| {r["channel"]} | {r["controller"]} | {r["steps"]} | {r["violations"]} | {r["mismatches"]} '
                f'| {r["sensor_periods"]} | {r["actuator_periods"]} | {r["sensor_p99_s"]:.4f}, {r["actuator_p99_s"]:.4f} '
                f'| {r["lost"]} | {r["late"]} | {"yes" if r["within_bounds"] else "no"} | {r["simulated_s"]:.0f} '
                f'| {r["seconds"]} |\n')
print(f"wrote {results / 'ns3.md'}")
