"""aru.multi: several UAVs as a PettingZoo ParallelEnv (docs/model.md §12): PettingZoo's own
API test, agents leaving when they land, per-agent masks, render, and the exact joint optimum
on the unwrapped env, which flies to its value and which no random masked joint policy beats."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import aru  # noqa: E402
from aru.multi import parallel_env  # noqa: E402
from pettingzoo.test import parallel_api_test  # noqa: E402

SMALL = {
    "mission.cells_x": 4,
    "mission.cells_y": 4,
    "mission.budget_moves": 8,
    "mission.hover": True,
    "multi.starts": [[0, 0], [3, 0]],
    "multi.landings": [[0, 0], [3, 0]],
}


def test_parallel_api_test_passes():
    parallel_api_test(parallel_env(), num_cycles=100)
    parallel_api_test(parallel_env(config=SMALL), num_cycles=100)


def test_spaces_masks_and_agents_leaving_when_they_land():
    env = parallel_env()
    obs, infos = env.reset(seed=1)
    assert env.agents == ["uav_0", "uav_1"] == env.possible_agents
    nx, ny = env.core.shape
    for a in env.agents:
        assert env.observation_space(a).contains(obs[a])
        assert infos[a]["action_mask"].dtype == np.int8
    # At the south-west corner neither south nor west is legal.
    assert list(infos["uav_0"]["action_mask"]) == [1, 0, 1, 0, 1]
    assert obs["uav_0"][:3].tolist() == [0, 0, env.core.budget]
    # uav_0 hovers on its landing cell: it lands and leaves; uav_1 flies on.
    hover, north = 4, 0
    obs, rew, term, trunc, infos = env.step({"uav_0": hover, "uav_1": north})
    assert term == {"uav_0": True, "uav_1": False}
    assert env.agents == ["uav_1"]
    assert rew["uav_0"] == rew["uav_1"]
    # The other agent's observation says uav_0 has landed.
    assert obs["uav_1"][3:].tolist() == [0, 0, 1]
    with pytest.raises(ValueError, match="no entry for 'uav_1'"):
        env.step({})


def test_joint_optimum_on_the_unwrapped_env_is_exact_and_unbeaten():
    env = parallel_env(config=SMALL)
    opt = env.unwrapped.joint_optimum()
    assert len(opt["cells"]) == 2 and opt["cells"][0][0] == (0, 0)
    assert env.fly(opt["actions"]) == pytest.approx(opt["value"], rel=1e-12)
    rng = np.random.default_rng(0)
    best = -np.inf
    for _ in range(300):
        _, infos = env.reset()
        g = 0.0
        while env.agents:
            acts = {
                a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents
            }
            _, rew, _, _, infos = env.step(acts)
            g += next(iter(rew.values()))
        best = max(best, g)
    assert best <= opt["value"] + 1e-9 * abs(opt["value"])
    # Refused before work beyond the memory limit.
    with pytest.raises(ValueError, match="would need about"):
        env.unwrapped.joint_optimum(max_memory_mb=0)


def test_render_and_bad_keys():
    env = parallel_env(render_mode="rgb_array")
    env.reset()
    env.step({"uav_0": 0, "uav_1": 2})
    img = env.render()
    assert img.shape == (560, 640, 3) and img.dtype == np.uint8
    text = parallel_env(render_mode="ansi")
    text.reset()
    s = text.render()
    assert s.splitlines()[-1].startswith("move 0 of 20") and "0" in s and "1" in s
    with pytest.raises(aru.ConfigError, match="multi.starts"):
        parallel_env(config={"multi.uavs": 3})
