"""The Stable-Baselines3 adapter: the VecEnv contract as DummyVecEnv fulfils it, and SB3's
algorithms training on it."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.sb3
pytest.importorskip("stable_baselines3")  # a dependency of the test environment (./test.sh)

from stable_baselines3 import DQN, PPO
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

import aru
from aru.sb3 import AruVecEnv, make_vec_env
from conftest import SMALL_GRID

CONFIG = {**SMALL_GRID, "grid.max_steps": 10}


@pytest.mark.parametrize("scenario", ["grid", "updown"])
@pytest.mark.parametrize("observation", ["index", "features"])
def test_equal_to_dummy_vec_env_over_single_envs(scenario, observation):
    n, seed = 4, 21
    config = CONFIG if scenario == "grid" else None
    native = AruVecEnv(n, scenario, config=config, observation=observation, infos="all")
    ended = AruVecEnv(n, scenario, config=config, observation=observation)  # infos="ended"
    ended.seed(seed)
    ended.reset()
    dummy = DummyVecEnv(
        [lambda: aru.UavEnv(scenario, config=config, observation=observation) for _ in range(n)]
    )
    native.seed(seed)
    dummy.seed(seed)
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    rng = np.random.default_rng(5)
    dones_seen = 0
    for _ in range(150):
        actions = rng.integers(0, native.action_space.n, size=n)
        o1, r1, d1, i1 = native.step(actions)
        o2, r2, d2, i2 = dummy.step(actions)
        o3, r3, d3, i3 = ended.step(actions)
        np.testing.assert_array_equal(o3, o1)
        np.testing.assert_array_equal(r3, r1)
        # The fast default: the ended copies' dicts only, the same as DummyVecEnv's.
        for a, c, done in zip(i1, i3, d1):
            assert (c.keys() == a.keys()) if done else (c == {})
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        assert r1.dtype == r2.dtype == np.float32
        np.testing.assert_array_equal(d1, d2)
        for a, b in zip(i1, i2):
            assert a.keys() == b.keys()
            for k in a:
                if k == "link_metric" and np.isnan(b[k]):
                    assert np.isnan(a[k])
                else:
                    np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        dones_seen += int(d1.sum())
    assert dones_seen > 10
    assert native.reset_infos[0].keys() == dummy.reset_infos[0].keys()


def test_vec_env_api():
    envs = make_vec_env("aru/UavGrid-v0", n_envs=3, seed=0, config=CONFIG)
    assert envs.num_envs == 3
    assert envs.get_attr("num_states") == [30, 30, 30]
    assert envs.get_attr("render_mode", indices=[1]) == [None]
    assert envs.env_is_wrapped(VecMonitor) == [False] * 3
    with pytest.raises(AttributeError, match="no attribute"):
        envs.get_attr("nope")
    with pytest.raises(ValueError, match="env_id"):
        make_vec_env("CartPole-v1")
    with pytest.raises(ValueError, match=r"actions\[0\] = 7 is out of range"):
        envs.reset()
        envs.step(np.array([7, 0, 0]))
    assert "AruVecEnv(num_envs=3" in repr(envs)


def test_ppo_and_dqn_train_a_few_thousand_steps_and_evaluate():
    envs = VecMonitor(AruVecEnv(8, config=SMALL_GRID, observation="features", seed=1))
    model = PPO("MlpPolicy", envs, n_steps=128, batch_size=256, n_epochs=2, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=3000)
    mean, std = evaluate_policy(model, envs, n_eval_episodes=8, deterministic=True)
    assert np.isfinite(mean)

    single = aru.UavEnv(config=SMALL_GRID, observation="features")
    actions, _ = model.predict(single.state_features(), deterministic=True)
    value = single.policy_expected_return(actions)
    assert value <= single.best_expected_return() + 1e-9

    dqn = DQN("MlpPolicy", AruVecEnv(4, config=CONFIG, observation="features", seed=2),
              learning_starts=200, buffer_size=5000, train_freq=4, seed=0, device="cpu", verbose=0)
    dqn.learn(total_timesteps=2000)
    a, _ = dqn.predict(single.state_features(), deterministic=True)
    assert a.shape == (30,) and set(np.unique(a)) <= {0, 1, 2, 3}


def test_sb3_make_vec_env_over_the_gymnasium_id_also_works():
    envs = sb3_make_vec_env("aru/UavUpDown-v0", n_envs=2, seed=0)
    obs = envs.reset()
    assert obs.shape == (2,)
