"""Shared fixtures: the repository root, the `aru` binary, and a warnings-as-errors helper."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "bench"))
sys.path.insert(0, str(ROOT / "python" / "examples"))


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "sb3: needs Stable-Baselines3 (deselected by ./test.sh's run at the oldest declared "
        "numpy and Gymnasium, target/py-oldest)",
    )


# Small scenarios keep the suite fast; the keys are aru's own.
SMALL_GRID = {"grid.cells_x": 6, "grid.cells_y": 5}


@pytest.fixture(scope="session")
def aru_bin() -> Path:
    """The `aru` binary: $ARU_BIN, else target/release/aru (built by `cargo test --workspace
    --release`, which ./test.sh runs first), else built here."""
    env = os.environ.get("ARU_BIN")
    if env:
        return Path(env)
    path = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "aru"
    if not path.exists():
        cargo = shutil.which("cargo")
        if cargo is None:
            pytest.fail("no aru binary at target/release/aru and no cargo to build it")
        subprocess.run(
            [cargo, "build", "--release", "-p", "aru-cli"], cwd=ROOT, check=True
        )
    return path


def run_aru(aru_bin: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(
        [str(aru_bin), *args], cwd=cwd, capture_output=True, text=True, check=False
    )
    if proc.returncode != 0:
        raise AssertionError(
            f"aru {' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
        )
    return proc
