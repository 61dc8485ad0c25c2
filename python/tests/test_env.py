"""The single environment against Gymnasium's and Stable-Baselines3's own checkers, with every
warning an error, and the conventions a Gymnasium user relies on."""

from __future__ import annotations

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import aru
from conftest import SMALL_GRID

IDS = ["aru/UavGrid-v0", "aru/UavUpDown-v0", "aru/UavMission-v0"]
OBSERVATIONS = ["index", "features"]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("observation", OBSERVATIONS)
def test_gymnasium_check_env_passes_without_warning(env_id, observation):
    env = gym.make(env_id, observation=observation)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("observation", OBSERVATIONS)
def test_gymnasium_check_env_passes_with_a_render_mode(env_id, observation):
    env = gym.make(env_id, observation=observation, render_mode="ansi", config=SMALL_GRID)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)


@pytest.mark.sb3
@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("observation", OBSERVATIONS)
def test_sb3_check_env_passes_without_warning(env_id, observation):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, observation=observation)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env.unwrapped, warn=True)
        sb3_check_env(env, warn=True)


def test_spaces_and_types():
    # The access path loss as the metric, so that the pure-Python formula can check it.
    env = gym.make(
        "aru/UavGrid-v0", config={**SMALL_GRID, "grid.metric": "access-pl", "grid.reward": "sigmoid"}
    )
    u = env.unwrapped
    assert env.observation_space == gym.spaces.Discrete(30)
    assert env.action_space == gym.spaces.Discrete(4)
    obs, info = env.reset(seed=3)
    assert type(obs) is int and obs == u.start_state == 0
    assert set(info) == {"state", "link_metric", "position_m", "flight_length_m", "flight_time_s", "energy_j", "action_mask"}
    assert np.isnan(info["link_metric"]) and info["flight_length_m"] == 0.0
    obs, r, term, trunc, info = env.step(2)
    assert type(obs) is int and obs == 1
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    # The metric is the access path loss at the drawn position (aru's exact formula, written
    # out in python/bench/pure_env.py; the default path-loss table is within 1e-7 dB of it).
    from pure_env import PureGridEnv

    pure = PureGridEnv(u.grid_parameters())
    x, y, _ = info["position_m"]
    assert info["link_metric"] == pytest.approx(pure.path_loss_db(x, y), abs=1e-6)
    assert info["flight_length_m"] == pytest.approx(400 / 6)
    assert info["flight_time_s"] == pytest.approx(info["flight_length_m"] / u.config["uav"]["speed_mps"])
    assert info["energy_j"] == pytest.approx(info["flight_time_s"] * u._core.info.power_w)

    f = gym.make("aru/UavGrid-v0", observation="features", config=SMALL_GRID)
    obs, _ = f.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (7,)
    assert f.observation_space.contains(obs)
    table = f.unwrapped.state_features()
    assert table.shape == (30, 7)
    np.testing.assert_array_equal(obs, table[0])
    assert f.unwrapped.feature_names == ["x", "y", "altitude", "distance_to_goal", "link_metric", "tower_dx", "tower_dy"]
    # A at (0, 0) is the far corner from B; B's own distance is 0.
    goal = [s for s in range(30) if f.unwrapped.is_goal(s)]
    c = f.unwrapped.centres_m()
    far = np.hypot(*(c[goal[0], :2] - c[0, :2])) / np.hypot(400.0, 400.0)
    assert table[goal[0], 3] == 0.0 and table[0, 3] == pytest.approx(far, rel=1e-6)
    assert table[:, 0].min() > 0 and table[:, 0].max() < 1


def test_episode_ends_at_b_or_at_the_step_limit():
    env = gym.make("aru/UavGrid-v0", config={**SMALL_GRID, "grid.max_steps": 7})
    env.reset(seed=0)
    ended = [env.step(1)[3] for _ in range(7)]  # south into the wall: never reaches B
    assert ended == [False] * 6 + [True]
    # B = (5, 4) is 9 moves from A: with a limit of 9 the ninth move lands (terminated, not
    # truncated, although it is also the last step allowed).
    env = gym.make("aru/UavGrid-v0", config={**SMALL_GRID, "grid.max_steps": 9})
    env.reset(seed=0)
    out = [env.step(a) for a in [2] * 5 + [0] * 3]
    assert [(o[2], o[3]) for o in out] == [(False, False)] * 8
    out = env.step(0)
    assert out[2] is True and out[3] is False and env.unwrapped.is_goal(out[0])
    # Stepping on after the end warns once (Gymnasium's convention).
    with pytest.warns(UserWarning, match="after the episode ended"):
        env.unwrapped.step(0)


def test_step_before_reset_and_bad_actions_raise():
    env = aru.UavEnv(config=SMALL_GRID)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r"action 4 is out of range; allowed 0 to 3"):
        env.step(4)
    with pytest.raises(ValueError, match="out of range"):
        env.step(-1)
    with pytest.raises(TypeError):
        env.step(1.5)
    with pytest.raises(gym.error.Error, match="Seed must be greater or equal to zero"):
        env.reset(seed=-3)  # Gymnasium's own check, in super().reset(seed=seed)
    with pytest.raises(ValueError, match="reset options"):
        env.reset(options={"start": 3})
    with pytest.raises(ValueError, match="pass seed"):
        env.reset(options={"stream": "evaluation"})


def test_seeding_is_deterministic_and_reset_continues_the_stream():
    def episode(env, seed=None):
        env.reset(seed=seed)
        return [env.step(a)[1] for a in [0, 2, 0, 2, 3, 1]]

    a, b = aru.UavEnv(config=SMALL_GRID), aru.UavEnv(config=SMALL_GRID)
    first = episode(a, seed=11)
    assert episode(b, seed=11) == first
    second = episode(a)  # continues the stream: new positions
    assert second != first
    assert episode(b) == second
    assert episode(a, seed=12) != first
    # The evaluation stream is another stream of the same seed.
    a.reset(seed=11, options={"stream": "evaluation"})
    assert [a.step(x)[1] for x in [0, 2, 0, 2, 3, 1]] != first


def test_unseeded_first_reset_seeds_from_np_random():
    env = aru.UavEnv(config=SMALL_GRID)
    env.reset()
    assert env._core.seeded
    twin = aru.UavEnv(config=SMALL_GRID)
    twin.reset()
    # Entropy: two fresh environments differ (with probability 1 - 2^-64 per draw).
    ra = [env.step(0)[1] for _ in range(3)]
    rb = [twin.step(0)[1] for _ in range(3)]
    assert ra != rb


def test_deepcopy_keeps_the_episode_and_pickle_rebuilds():
    env = gym.make("aru/UavGrid-v0", config=SMALL_GRID).unwrapped
    env.reset(seed=5)
    env.step(2)
    twin = copy.deepcopy(env)
    assert [env.step(0)[1] for _ in range(4)] == [twin.step(0)[1] for _ in range(4)]
    again = pickle.loads(pickle.dumps(env))
    assert again.num_states == env.num_states and again.spec.id == "aru/UavGrid-v0"
    assert again.config == env.config
    with pytest.raises(RuntimeError, match="reset"):
        again.step(0)
    again.reset(seed=5)


def test_repr_metadata_spec_close():
    env = gym.make("aru/UavUpDown-v0")
    u = env.unwrapped
    assert repr(u) == "UavEnv(scenario='updown', states=45, actions=2, observation='index', render_mode=None)"
    assert u.metadata["render_fps"] > 0 and set(u.metadata["render_modes"]) == {"ansi", "rgb_array"}
    assert env.spec.id == "aru/UavUpDown-v0" and env.spec.kwargs["scenario"] == "updown"
    assert u.action_names == ["up", "down"]
    env.close()
    env.close()


def test_render_rgb_and_ansi():
    env = gym.make("aru/UavGrid-v0", render_mode="rgb_array", config=SMALL_GRID)
    env.reset(seed=2)
    for a in [2, 2, 0]:
        env.step(a)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[:2] == (560, 640)
    assert frame.std() > 10  # a picture, not a blank
    env2 = gym.make("aru/UavGrid-v0", render_mode="rgb_array", config=SMALL_GRID)
    env2.reset(seed=2)
    assert not np.array_equal(env2.render(), frame)  # the path is drawn

    text = gym.make("aru/UavGrid-v0", render_mode="ansi", config=SMALL_GRID)
    text.reset(seed=2)
    for a in [2, 2, 0]:
        text.step(a)
    lines = text.render().splitlines()
    assert len(lines) == 6
    assert lines[0] == ".....B"
    assert lines[3] == "..U..."
    assert lines[4] == "A**..."
    assert lines[5].startswith("step 3  return")
    ud = gym.make("aru/UavUpDown-v0", render_mode="ansi")
    ud.reset(seed=0)
    assert ud.render().splitlines()[0] == "........B"


def test_known_model_and_optimum_helpers():
    env = aru.UavEnv(scenario="updown")
    k = env.known_model()
    assert k["num_states"] == 45 and k["num_actions"] == 2
    # Probabilities of each (s, a) sum to 1.
    sums = {}
    for s, a, p in zip(k["state"], k["action"], k["prob"]):
        sums[(s, a)] = sums.get((s, a), 0.0) + p
    assert all(abs(v - 1.0) < 1e-12 for v in sums.values())
    best = env.best_expected_return()
    assert env.policy_expected_return(np.zeros(45, dtype=np.int64)) <= best + 1e-12
    with pytest.raises(ValueError, match=r"actions\[3\] = 7 is out of range"):
        env.policy_expected_return(np.array([0, 0, 0, 7] + [0] * 41))
    with pytest.raises(ValueError, match="one per state"):
        env.policy_expected_return(np.zeros(3, dtype=np.int64))
