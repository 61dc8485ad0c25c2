"""The native vector env: what make_vec returns, its autoreset mode, and step-for-step equality
with Gymnasium's SyncVectorEnv over single environments with the same seeds."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import aru
from aru.vector import INFO_KEYS
from conftest import SMALL_GRID


def test_make_vec_returns_the_native_vector_env():
    envs = gym.make_vec("aru/UavGrid-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs, aru.UavVectorEnv)
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert envs.num_envs == 3
    assert envs.single_action_space == gym.spaces.Discrete(4)
    assert envs.action_space == gym.spaces.MultiDiscrete([4, 4, 4])
    assert envs.observation_space == gym.spaces.MultiDiscrete([25, 25, 25])
    assert envs.spec.id == "aru/UavGrid-v0"
    assert "UavVectorEnv(aru/UavGrid-v0, num_envs=3" in repr(envs)
    # With a vector entry point registered it is also make_vec's default.
    assert isinstance(gym.make_vec("aru/UavUpDown-v0", num_envs=2), aru.UavVectorEnv)
    f = gym.make_vec("aru/UavGrid-v0", num_envs=2, vectorization_mode="vector_entry_point", observation="features")
    assert f.observation_space.shape == (2, 7) and f.observation_space.dtype == np.float32
    envs.close()


def _assert_same(native, sync, equal_nan_keys=("link_metric",)):
    (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) = native, sync
    np.testing.assert_array_equal(o1, o2)
    assert o1.dtype == o2.dtype
    np.testing.assert_array_equal(r1, r2)
    np.testing.assert_array_equal(te1, te2)
    np.testing.assert_array_equal(tr1, tr2)
    for k in INFO_KEYS:
        a, b = np.asarray(i1[k]), np.asarray(i2[k], dtype=np.asarray(i1[k]).dtype)
        np.testing.assert_array_equal(a, b, err_msg=k)
        np.testing.assert_array_equal(i1["_" + k], i2["_" + k], err_msg="_" + k)


@pytest.mark.parametrize("env_id", ["aru/UavGrid-v0", "aru/UavUpDown-v0"])
@pytest.mark.parametrize("observation", ["index", "features"])
def test_equal_step_for_step_to_sync_vector_env_with_the_same_seeds(env_id, observation):
    n = 5
    config = {**SMALL_GRID, "grid.max_steps": 12} if env_id.endswith("Grid-v0") else None
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", config=config, observation=observation)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", config=config, observation=observation)
    assert isinstance(sync, SyncVectorEnv)
    o1, i1 = native.reset(seed=100)
    o2, i2 = sync.reset(seed=100)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    ends = 0
    for t in range(200):
        actions = rng.integers(0, native.single_action_space.n, size=n)
        a = native.step(actions)
        b = sync.step(actions)
        _assert_same(a, b)
        ends += int(np.sum(a[2] | a[3]))
    assert ends > 10  # many autoresets were exercised


def test_equal_to_single_envs_seeded_alike_with_next_step_autoreset():
    n, seeds = 4, [7, 1000, 3, 2**40]
    envs = aru.UavVectorEnv(n, config={**SMALL_GRID, "grid.max_steps": 9})
    singles = [aru.UavEnv(config={**SMALL_GRID, "grid.max_steps": 9}) for _ in range(n)]
    obs, _ = envs.reset(seed=seeds)
    for e, s in zip(singles, seeds):
        e.reset(seed=s)
    pending = [False] * n
    rng = np.random.default_rng(1)
    for _ in range(100):
        actions = rng.integers(0, 4, size=n)
        obs, rew, term, trunc, info = envs.step(actions)
        for i, e in enumerate(singles):
            if pending[i]:
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = e.step(int(actions[i]))
            assert (obs[i], rew[i], term[i], trunc[i]) == (o, r, te, tr)
            pending[i] = te or tr


def test_reset_mask_and_streams():
    envs = aru.UavVectorEnv(3, config=SMALL_GRID)
    envs.reset(seed=1)
    for _ in range(3):
        obs, *_ = envs.step(np.array([2, 2, 2]))
    assert list(obs) == [3, 3, 3]
    obs, info = envs.reset(options={"reset_mask": np.array([False, True, False])})
    assert list(obs) == [3, 0, 3]
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.array([1, 0, 0])})
    with pytest.raises(ValueError, match="seed has 2 entries"):
        envs.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset options"):
        envs.reset(options={"mask": 1})
    # The evaluation stream of seed s is the single env's evaluation stream of s.
    envs.reset(seed=[4, 5, 6], options={"stream": "evaluation"})
    single = aru.UavEnv(config=SMALL_GRID)
    single.reset(seed=5, options={"stream": "evaluation"})
    _, r, *_ = envs.step(np.array([0, 0, 0]))
    assert r[1] == single.step(0)[1]


def test_bad_actions_are_refused_before_any_copy_moves():
    envs = aru.UavVectorEnv(2, config=SMALL_GRID)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[1\] = 9 is out of range; allowed 0 to 3"):
        envs.step(np.array([2, 9]))
    with pytest.raises(ValueError, match=r"actions has shape \(3,\); expected \(num_envs,\) = \(2,\)"):
        envs.step(np.array([0, 0, 0]))
    obs, *_ = envs.step(np.array([2, 2]))
    assert list(obs) == [1, 1]  # the refused call moved nothing
    with pytest.raises(RuntimeError, match="reset"):
        aru.UavVectorEnv(1).step(np.array([0]))
    with pytest.raises(ValueError, match="render"):
        aru.UavVectorEnv(1, render_mode="rgb_array")


def test_returned_arrays_are_fresh():
    envs = aru.UavVectorEnv(2, config=SMALL_GRID)
    envs.reset(seed=0)
    o1, r1, *_ = envs.step(np.array([2, 0]))
    keep = (o1.copy(), r1.copy())
    envs.step(np.array([2, 0]))
    np.testing.assert_array_equal(o1, keep[0])
    np.testing.assert_array_equal(r1, keep[1])


def test_copies_beyond_the_memory_limit_are_refused_before_they_are_built(monkeypatch):
    """Issue 23 row 15: VecEnv(1000) on 1000 x 1000 used to abort the interpreter at 6 GB."""
    monkeypatch.setenv("ARU_MAX_MEMORY_MB", "50")
    cfg = {"grid.cells_x": 1000, "grid.cells_y": 1000}
    with pytest.raises(ValueError, match=r"num_envs = 1000: would need about .* the limit is 50 MB"):
        aru.UavVectorEnv(1000, config=cfg)
    # Within the limit the same configuration builds.
    monkeypatch.setenv("ARU_MAX_MEMORY_MB", "4000")
    env = aru.UavVectorEnv(2, config={"grid.cells_x": 20, "grid.cells_y": 20})
    assert env.num_envs == 2


def test_many_copies_are_stepped_in_chunks_on_threads_with_the_same_results():
    # From aru._aru PARALLEL_MIN_ENVS = 512 copies the step runs in one chunk per thread; copy
    # i is still exactly a single env seeded with 7 + i (checked at the chunks' edges).
    n = 600
    envs = aru.UavVectorEnv(n, config=SMALL_GRID)
    obs, _ = envs.reset(seed=7)
    picks = [0, 299, 300, 301, 599]
    singles = {i: aru.UavEnv(config=SMALL_GRID) for i in picks}
    for i, e in singles.items():
        o, _ = e.reset(seed=7 + i)
        assert obs[i] == o
    _step_as_singles(envs, singles, n, seed=3, steps=60)


@pytest.mark.parametrize("rule", ["markov", "paper"])
def test_shared_and_own_worlds_step_as_single_envs_through_resets(rule):
    # Under "markov" the copies share scratch worlds (resumed at each copy's state and step
    # count), under "paper" each has its own (the cells visited); either way copy i is a single
    # env seeded with 11 + i, through many truncations (9 steps) and on both sides of a chunk.
    config = {**SMALL_GRID, "grid.max_steps": 9, "grid.reward_rule": rule}
    n = 600
    envs = aru.UavVectorEnv(n, config=config)
    obs, _ = envs.reset(seed=11)
    picks = [0, 1, 299, 300, 599]
    singles = {i: aru.UavEnv(config=config) for i in picks}
    for i, e in singles.items():
        assert e.reset(seed=11 + i)[0] == obs[i]
    resets = _step_as_singles(envs, singles, n, seed=5, steps=40)
    assert resets >= 10


def _step_as_singles(envs, singles, n, *, seed, steps):
    """Steps the vector env and the single envs of `singles` (copy index -> env) with the same
    random actions, asserting equal outputs; a single env that ended is reset, as the vector
    env's next step resets its copy. Returns the number of those resets."""
    rng = np.random.default_rng(seed)
    resets = 0
    for _ in range(steps):
        a = rng.integers(0, 4, size=n)
        obs, r, te, tr, info = envs.step(a)
        for i, e in singles.items():
            if e._core.ended:
                o, _ = e.reset()
                assert obs[i] == o and r[i] == 0.0
                resets += 1
                continue
            o, ri, tei, tri, inf = e.step(int(a[i]))
            assert (obs[i], r[i], te[i], tr[i]) == (o, ri, tei, tri)
            assert info["link_metric"][i] == inf["link_metric"]
            np.testing.assert_array_equal(info["position_m"][i], inf["position_m"])
    return resets
