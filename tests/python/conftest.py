"""Fixtures of the Python module's tests: the CLI and the examples, hermetic temp folders."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ENGINE = os.environ.get("SENSE_TEST_ENGINE", shutil.which("sense-engine") or "sense-engine")
SOURCE = Path(__file__).resolve().parents[2]
# Hermetic: no SENSE_* setting of the caller reaches the engine or the CLI.
for key in [k for k in os.environ if k.startswith("SENSE_")]:
    del os.environ[key]


def cli(*args, check=True):
    """The CLI's result (returncode, stdout, stderr)."""
    r = subprocess.run([ENGINE, *map(str, args)], capture_output=True, text=True, timeout=600)
    if check and r.returncode != 0:
        raise AssertionError(f"sense-engine {' '.join(map(str, args))}: {r.returncode}\n{r.stderr}")
    return r


@pytest.fixture(scope="session")
def examples():
    return SOURCE / "examples"


@pytest.fixture(scope="session")
def robot(tmp_path_factory, examples):
    """The robot example run by the CLI (`run --json`) and its summary."""
    import json

    folder = tmp_path_factory.mktemp("cli") / "robot"
    r = cli("--json", "run", examples / "robot.toml", "-o", folder)
    return folder, json.loads(r.stdout)
