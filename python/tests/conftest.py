import os
import shutil
import subprocess
from pathlib import Path

import pytest

import arslrm_rs as ar

SCENARIOS = Path(__file__).parents[2] / "scenarios"
BRIDGE = SCENARIOS / "bridge.toml"

MINIMAL = """name = "unit"
safety_margin = 0.2

[limits]
x = [-5.0, 5.0]
z = [0.0, 6.0]

[[obstacles]]
name = "deck"
rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }

[start]
q1 = -3.0
q3 = 2.0
q7 = 1.5707963267948966

[goal]
point = [2.0, 4.5]
tolerance = 0.05
"""


@pytest.fixture(scope="session")
def cli_exe() -> Path:
    """The CLI the tests compare with: `ARSLRM_CLI` (scripts/test-all points it
    at the binary `cargo test` has just built), else the release build, brought
    up to date by cargo (a no-op when it is)."""
    given = os.environ.get("ARSLRM_CLI")
    if given:
        return Path(given)
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("ARSLRM_CLI is not set and there is no cargo to build the CLI")
    repo = Path(__file__).parents[2]
    subprocess.run([cargo, "build", "--release", "-p", "arslrm-cli"], cwd=repo, check=True)
    return repo / "target" / "release" / ("arslrm.exe" if os.name == "nt" else "arslrm")


@pytest.fixture(scope="session")
def bridge() -> ar.Scenario:
    return ar.Scenario.load(BRIDGE)


@pytest.fixture
def minimal_text() -> str:
    return MINIMAL
