#!/usr/bin/env python3
"""Abstractions beyond one process (docs/cluster.md): each case abstracted by one process, by
sense-engine-mpi on np = 1 and 2 ranks, and as K shard files merged; wall time and peak memory of
every process, the merged files checked byte for byte against the single run's payloads
-> bench/results/cluster.md, .csv. For the cases of `synthesized` below, the later stages on one
machine too (expand, synthesize, verify, as the problem file's delays, rule and spec say).

    python3 bench/cluster_abstraction.py [BUILD_BIN] [RESULTS] [CASE...]
    (default: build/release/bin, bench/results, aircraft vehi dcdc)
"""

import csv
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

root = Path(__file__).resolve().parents[1]
bin_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "build" / "release" / "bin"
results = Path(sys.argv[2]) if len(sys.argv) > 2 else root / "bench" / "results"
cases = sys.argv[3:] or ["aircraft", "vehi", "dcdc"]
engine, mpi = str(bin_dir / "sense-engine"), str(bin_dir / "sense-engine-mpi")
mpirun = shutil.which("mpirun")
work = Path(tempfile.mkdtemp(prefix="sense-cluster-bench-"))
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
# The aircraft's own later stages (examples/aircraft.toml): SCOTS's delay-free loop, its reach.
synthesized = {"aircraft": (["--rule", "information", "--sc", "1", "--ca", "0"],
                            ["--spec", "reach", "--target", "target"])}


def timed(args):
    """Runs args under /usr/bin/time (each process of an mpirun is timed alone): wall s, peak MiB list."""
    log = work / "time.log"
    log.unlink(missing_ok=True)
    t = time.perf_counter()
    subprocess.run(args, check=True, cwd=work, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    peaks = [int(line.split()[1]) / 1024 for line in log.read_text().splitlines() if line.startswith("rss")]
    return wall, peaks


def tool(*args):
    return ["/usr/bin/time", "-a", "-o", str(work / "time.log"), "-f", "rss %M", *args]


def body(path):
    data = (work / path).read_bytes()
    n = struct.unpack_from("<Q", data, 24)[0]
    return data[32 + n:-8]


rows, stages = [], []
for case in cases:
    problem = str(root / "examples" / f"{case}.toml")
    wall, peaks = timed(tool(engine, "abstract", problem, "-o", "single.sense", "-q"))
    single = body("single.sense")
    meta = json.loads(subprocess.run([engine, "dump", "single.sense", "--json"], cwd=work, check=True,
                                     capture_output=True, text=True).stdout)["extra"]["abstraction"]
    rows.append([case, "one process", 1, f"{wall:.1f}", f"{max(peaks):.0f}", "", "yes"])
    if mpirun:
        for ranks in [1, 2]:
            # One rank takes both cores (mpirun would bind it to one); two ranks one core each.
            binding = ["--bind-to", "none"] if ranks == 1 else ["--bind-to", "core"]
            wall, peaks = timed([mpirun, "--oversubscribe", *binding, "-np", str(ranks),
                                 *tool(mpi, "abstract", problem, "-o", "mpi.sense", "-q")])
            merged = json.loads(subprocess.run([engine, "dump", "mpi.sense", "--json"], cwd=work, check=True,
                                               capture_output=True, text=True).stdout)["extra"]["abstraction"]
            rows.append([case, f"sense-engine-mpi -np {ranks}", ranks, f"{wall:.1f}", f"{max(peaks):.0f}",
                         f"{merged['seconds_merge']:.1f}", "yes" if body("mpi.sense") == single else "NO"])
    shards, wall_shards, peak_shards = 2, [], []
    for i in range(shards):
        wall, peaks = timed(tool(engine, "abstract", problem, "--shard", f"{i}/{shards}", "-j", "1",
                                 "-o", f"part-{i}.sense", "-q"))
        wall_shards.append(wall)
        peak_shards.append(max(peaks))
    wall, peaks = timed(tool(engine, "merge", *[f"part-{i}.sense" for i in range(shards)], "-o", "merged.sense", "-q"))
    rows.append([case, f"{shards} shards (one thread each, one after the other) + merge", shards,
                 f"{max(wall_shards):.1f} + {wall:.1f}", f"{max(peak_shards):.0f} / {max(peaks):.0f}", f"{wall:.1f}",
                 "yes" if body("merged.sense") == single else "NO"])
    rows.append([case, f"(states {meta['states']}, pairs {meta['pairs']}, transitions {meta['transitions']})",
                 "", "", "", "", ""])
    if case in synthesized:
        rule, spec = synthesized[case]
        for stage, args in [("expand " + " ".join(rule), ["expand", "single.sense", *rule, "-o", "ncs.sense"]),
                            ("synthesize " + " ".join(spec), ["synthesize", "ncs.sense", *spec, "-o", "c.sense"]),
                            ("verify", ["verify", "c.sense"])]:
            wall, peaks = timed(tool(engine, *args, "-q"))
            stages.append([case, stage, f"{wall:.1f}", f"{max(peaks):.0f}"])
        summary = json.loads(subprocess.run([engine, "dump", "c.sense", "--json"], cwd=work, check=True,
                                            capture_output=True, text=True).stdout)
        stages.append([case, f"(winning states {summary['extra']['synthesis']['winning_states']})", "", ""])

header = ["case", "run", "processes", "wall s", "peak RSS MiB (max over processes)", "merge s",
          "payloads = single run's"]
results.mkdir(parents=True, exist_ok=True)
with open(results / "cluster.csv", "w", newline="") as f:
    csv.writer(f).writerows([header, *rows])
with open(results / "cluster.md", "w") as f:
    f.write("# Abstraction beyond one process\n\n`bench/cluster_abstraction.py` on this machine (2 cores): "
            "`sense-engine abstract` in one process; `sense-engine-mpi abstract` under `mpirun --bind-to none -np 1` (two threads) and "
            "`-np 2` (a core each; each rank one shard, merged on rank 0); two `abstract --shard i/2` processes run one after the other "
            "and `merge`. Wall time of the whole run; peak RSS of the largest process (`/usr/bin/time` on each). "
            "Every merged file's payloads and boxes are compared byte for byte with the single run's.\n\n")
    f.write("| " + " | ".join(header) + " |\n|" + "---|" * len(header) + "\n")
    for r in rows:
        f.write("| " + " | ".join(str(c) for c in r) + " |\n")
    if stages:
        f.write("\nThe later stages on one machine (one process each, BDD fixed points on one core):\n\n"
                "| case | stage | wall s | peak RSS MiB |\n|---|---|---|---|\n")
        for r in stages:
            f.write("| " + " | ".join(str(c) for c in r) + " |\n")
shutil.rmtree(work)
print((results / "cluster.md").read_text())
