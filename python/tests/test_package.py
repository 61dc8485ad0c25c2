"""The package as installed: one abi3 extension, type stubs, and Python only in aru-py."""

from __future__ import annotations

import re
from pathlib import Path

import aru
from conftest import ROOT


def test_the_extension_is_abi3_with_stubs_and_py_typed():
    pkg = Path(aru.__file__).parent
    ext = [p.name for p in pkg.iterdir() if p.name.startswith("_aru") and p.suffix in (".so", ".pyd")]
    assert ext and all(".abi3." in n or n.endswith(".pyd") for n in ext), ext
    assert (pkg / "_aru.pyi").exists() and (pkg / "py.typed").exists()
    assert aru.__version__ == aru._aru.__version__


def test_only_the_binding_crate_depends_on_python():
    for manifest in (ROOT / "crates").glob("*/Cargo.toml"):
        text = manifest.read_text()
        uses = re.search(r"^\s*(pyo3|numpy)\b", text, re.M)
        if manifest.parent.name == "aru-py":
            assert uses
        else:
            assert uses is None, f"{manifest.parent.name} depends on {uses.group(1)}"


def test_registered_ids():
    import gymnasium as gym

    for env_id, scenario in aru.ENV_IDS.items():
        spec = gym.spec(env_id)
        assert spec.entry_point == "aru.envs:UavEnv"
        assert spec.vector_entry_point == "aru.vector:UavVectorEnv"
        assert spec.kwargs == {"scenario": scenario}
        assert spec.max_episode_steps is None
    aru.register_envs()  # again: harmless
