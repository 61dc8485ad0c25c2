"""The wheel installs into a clean virtual environment with no Rust toolchain on the PATH and
imports (issue 25). Opt-in, since it needs a built wheel and installs numpy and Gymnasium:

    ARU_WHEEL=dist/aru-0.1.0-cp310-abi3-manylinux_2_17_x86_64.manylinux2014_x86_64.whl \\
        pytest python/tests/test_wheel_install.py

(docs/python.md, "Building a manylinux wheel")."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

WHEEL = os.environ.get("ARU_WHEEL")


@pytest.mark.skipif(not WHEEL, reason="set ARU_WHEEL to a built wheel to run it")
def test_the_wheel_installs_without_rust(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    # A PATH with the venv and the system's tools but no cargo, rustc or rustup.
    dirs = [str(venv / "bin")] + [
        d for d in os.environ.get("PATH", "").split(os.pathsep)
        if d and not any((Path(d) / t).exists() for t in ("cargo", "rustc", "rustup"))
    ]
    env = {**os.environ, "PATH": os.pathsep.join(dirs)}
    env.pop("CARGO_HOME", None)
    env.pop("RUSTUP_HOME", None)
    assert shutil.which("cargo", path=env["PATH"]) is None
    py = str(venv / "bin" / "python")
    # --only-binary: pip may not fall back to building anything from source.
    subprocess.run([py, "-m", "pip", "install", "-q", "--only-binary", ":all:", str(WHEEL)],
                   check=True, env=env)
    out = subprocess.run(
        [py, "-c", "import gymnasium as gym, aru; e = gym.make('aru/UavGrid-v0'); "
         "e.reset(seed=0); print(e.unwrapped.optimum()['kind'], aru.__version__)"],
        check=True, env=env, capture_output=True, text=True, cwd=tmp_path,
    )
    assert out.stdout.startswith("exact ")
