import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = sorted((ROOT / "examples" / "programs").glob("*.json"))


def _run(*args, expect=0):
    proc = subprocess.run([sys.executable, "-m", "lib.solvers.precast", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == expect, proc.stderr
    if expect == 0:
        return json.loads(proc.stdout)
    return proc


@pytest.fixture
def run_cli():
    return _run


@pytest.fixture(scope="session")
def programs():
    from lib.model import Program
    return {p.stem: Program.from_json(p.read_text()) for p in PROGRAMS}


@pytest.fixture(scope="session")
def generated(programs):
    from lib.solvers.precast import generate_layout
    # a generous budget: the search then runs its counted steps on a loaded machine too
    return {k: generate_layout(p, time_limit_s=60.0) for k, p in programs.items()}
