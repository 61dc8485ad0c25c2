"""Time and masks as Gymnasium expects (issue 25, deliverable 3) and the conventions of
deliverable 5: the step limit in the spec, `max_episode_steps=` as aru's own limit, the
time-aware observations, whether a stationary policy attains the optimum (against brute force),
masks on every env, seeds of any size, EnvSpec round trips, and the vector envs' parity."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec

import aru
from conftest import SMALL_GRID

# A grid where the optimum needs the time: hovering at a good cell pays, landing pays a bonus,
# and the best flight hovers until just enough steps are left to land (the example).
TIMED = {**SMALL_GRID, "grid.energy_weight": 0.2, "grid.landing_bonus": 5.0, "grid.max_steps": 30}


def test_the_spec_carries_arus_step_limit():
    env = gym.make("aru/UavGrid-v0", config=SMALL_GRID)
    limit = env.unwrapped.max_steps
    assert env.spec.max_episode_steps == limit
    assert env.unwrapped.spec.max_episode_steps == limit
    m = gym.make("aru/UavMission-v0")
    assert m.spec.max_episode_steps == m.unwrapped.max_steps
    u = gym.make("aru/UavUpDown-v0")
    assert u.spec.max_episode_steps == u.unwrapped.max_steps
    envs = gym.make_vec("aru/UavGrid-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert envs.spec.max_episode_steps == envs.max_steps


def test_max_episode_steps_sets_arus_limit_and_the_optimum_follows():
    k = 7
    env = gym.make("aru/UavGrid-v0", config=SMALL_GRID, max_episode_steps=k)
    u = env.unwrapped
    assert u.max_steps == k and env.spec.max_episode_steps == k
    direct = aru.UavEnv(config={**SMALL_GRID, "grid.max_steps": k})
    assert u.optimum() == direct.optimum()
    assert u.optimum() != aru.UavEnv(config=SMALL_GRID).optimum()
    # aru itself truncates at k (the core ends the episode), so the TimeLimit Gymnasium
    # stacks at the same limit never cuts an episode aru has not cut.
    env.reset(seed=0)
    for t in range(1, k + 1):
        _, _, term, trunc, _ = env.step(3)  # west of A: a bump, the UAV stays
        assert u._core.ended == (t == k)
        assert trunc == (t == k) and not term
    # The kwarg itself, and the vector envs (make_vec passes it on).
    assert aru.UavEnv(config=SMALL_GRID, max_episode_steps=k).optimum() == direct.optimum()
    envs = gym.make_vec(
        "aru/UavGrid-v0", num_envs=2, vectorization_mode="vector_entry_point",
        config=SMALL_GRID, max_episode_steps=k,
    )
    assert envs.max_steps == k and envs.optimum() == direct.optimum()
    # The mission's budget follows; the up/down MDP's length is its columns.
    m = gym.make("aru/UavMission-v0", max_episode_steps=12)
    assert m.unwrapped.max_steps == 12 and m.unwrapped.config["mission"]["budget_moves"] == 12
    with pytest.raises(ValueError, match="updown.columns"):
        gym.make("aru/UavUpDown-v0", max_episode_steps=3)
    with pytest.raises(ValueError, match="max_episode_steps"):
        aru.UavEnv(max_episode_steps=0)


def test_the_spec_round_trips_through_json_with_a_path_and_a_dict(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text("[grid]\ncells_x = 6\ncells_y = 4\n")
    env = gym.make("aru/UavGrid-v0", config=(str(path), {"grid.max_steps": 9}))
    spec = EnvSpec.from_json(env.spec.to_json())
    again = gym.make(spec)
    assert again.unwrapped.config == env.unwrapped.config
    assert again.unwrapped.optimum() == env.unwrapped.optimum()
    assert again.spec.max_episode_steps == 9
    # gym.make of the spec itself, with max_episode_steps= in its kwargs.
    k = gym.make("aru/UavGrid-v0", config=SMALL_GRID, max_episode_steps=5)
    assert gym.make(EnvSpec.from_json(k.spec.to_json())).unwrapped.max_steps == 5


def test_time_aware_observations_carry_the_steps():
    env = aru.UavEnv(config=SMALL_GRID, observation="index-time")
    n, t_max = env.num_states, env.max_steps
    assert env.observation_space == gym.spaces.Discrete(n * (t_max + 1))
    obs, info = env.reset(seed=0)
    assert obs == info["state"]
    for t in range(1, 4):
        obs, _, _, _, info = env.step(2)
        assert obs == t * n + info["state"]
    f = aru.UavEnv(config=SMALL_GRID, observation="features-time")
    assert f.feature_names[-1] == "steps_left" and f.observation_space.shape == (8,)
    obs, info = f.reset(seed=0)
    plain = f.state_features()
    np.testing.assert_array_equal(obs[:7], plain[info["state"]])
    assert obs[7] == 1.0
    obs, *_ = f.step(2)
    assert obs[7] == np.float32((t_max - 1) / t_max)
    # The vector env writes the same, copy by copy.
    envs = aru.UavVectorEnv(3, config=SMALL_GRID, observation="index-time")
    obs, _ = envs.reset(seed=0)
    obs, _, _, _, info = envs.step(np.array([2, 0, 1]))
    np.testing.assert_array_equal(obs, n + info["state"])
    with pytest.raises(ValueError, match="moves made already"):
        aru.UavEnv("mission", observation="index-time")
    # Gymnasium's own TimeAwareObservation accepts the env now that the spec has the limit.
    w = gym.wrappers.TimeAwareObservation(gym.make("aru/UavGrid-v0", config=SMALL_GRID, observation="features"))
    o, _ = w.reset(seed=0)
    assert o.shape == (8,)


def _all_stationary_returns(env):
    n, na = env.num_states, env.num_actions
    return [env.policy_expected_return(np.array(p)) for p in itertools.product(range(na), repeat=n)]


@pytest.mark.parametrize(
    "config",
    [
        {"grid.cells_x": 3, "grid.cells_y": 2},
        {"grid.cells_x": 3, "grid.cells_y": 2, "grid.energy_weight": 0.2, "grid.landing_bonus": 5.0, "grid.max_steps": 9},
        {"grid.cells_x": 3, "grid.cells_y": 2, "grid.energy_weight": 0.0, "grid.landing_bonus": 2.0, "grid.max_steps": 6},
    ],
)
def test_stationary_flag_against_brute_force(config):
    env = aru.UavEnv(config=config)
    o = env.optimum()
    best = max(_all_stationary_returns(env))  # 4^6 = 4096 stationary policies
    assert o["stationary"] == (best >= o["value"] - 1e-9 * max(1.0, abs(o["value"])))
    assert o["stationary_value"] <= best + 1e-12
    # The time-dependent optimal policy attains the optimum exactly.
    pi = env.optimal_policy(time_dependent=True)
    assert pi.shape == (env.max_steps, env.num_states)
    assert env.time_policy_expected_return(pi) == pytest.approx(o["value"], abs=1e-9)
    np.testing.assert_allclose(env.optimal_values()[env.start_state], o["value"], atol=1e-9)
    if o["stationary"]:
        assert env.policy_expected_return(env.optimal_policy()) == pytest.approx(o["value"], abs=1e-9)
    else:
        with pytest.raises(ValueError, match="time_dependent=True"):
            env.optimal_policy()


def test_a_time_dependent_optimum_is_flagged_and_reachable():
    env = aru.UavEnv(config=TIMED)
    o = env.optimum()
    assert o["stationary"] is False
    assert o["stationary_value"] < o["value"]
    pi = env.optimal_policy(time_dependent=True)
    assert env.time_policy_expected_return(pi) == pytest.approx(o["value"], abs=1e-9)
    # Flown on "index-time" (the observation gives t), it hovers, then lands just in time:
    # the rewards are drawn at the UAV's position in its cell, so one flight's return is not
    # the expectation, but its path is the optimal one.
    e = aru.UavEnv(config=TIMED, observation="index-time")
    obs, info = e.reset(seed=0)
    t, done, term = 0, False, False
    while not done:
        assert obs == t * e.num_states + info["state"]
        obs, r, term, trunc, info = e.step(int(pi[t, info["state"]]))
        t, done = t + 1, term or trunc
    assert term and e.shortest_steps < t <= e.max_steps
    for scenario in ("updown", "mission"):
        assert aru.UavEnv(scenario).optimum()["stationary"] is True


def test_stochastic_policy_return_against_the_deterministic_ones():
    env = aru.UavEnv(config={"grid.cells_x": 3, "grid.cells_y": 2})
    n, na = env.num_states, env.num_actions
    rng = np.random.default_rng(0)
    for _ in range(3):
        pi = rng.integers(0, na, size=n)
        onehot = np.eye(na)[pi]
        assert env.stochastic_policy_expected_return(onehot) == pytest.approx(
            env.policy_expected_return(pi), abs=1e-12
        )
    with pytest.raises(ValueError, match=r"probs\[0\]"):
        env.stochastic_policy_expected_return(np.full((n, na), 0.3))
    with pytest.raises(ValueError, match="shape"):
        env.stochastic_policy_expected_return(np.full((n, na + 1), 0.2))
    with pytest.raises(ValueError, match="integers"):
        env.time_policy_expected_return(np.zeros((env.max_steps, n)))


def test_every_env_has_int8_masks():
    env = gym.make("aru/UavGrid-v0", config=SMALL_GRID)
    _, info = env.reset(seed=0)
    assert info["action_mask"].dtype == np.int8 and info["action_mask"].tolist() == [1, 1, 1, 1]
    assert env.unwrapped.action_masks().tolist() == [1, 1, 1, 1]
    assert env.unwrapped.legal_actions().shape == (env.unwrapped.num_states, 4)
    m = aru.UavEnv("mission")
    m.reset(seed=0)
    np.testing.assert_array_equal(m.legal_actions()[m.state], m.action_masks())


def test_seeds_of_any_size():
    env = aru.UavEnv(config=SMALL_GRID)
    env.reset()  # seeded from entropy: Gymnasium's seed has 128 bits
    big = env.np_random_seed
    actions = [2, 2, 0, 0, 2]
    first = [env.step(a)[4]["link_metric"] for a in actions]
    env.reset(seed=big)  # replays the unseeded episode
    assert [env.step(a)[4]["link_metric"] for a in actions] == first
    env.reset(seed=2**64 + 5)
    a = [env.step(x)[4]["link_metric"] for x in actions]
    env.reset(seed=5)
    b = [env.step(x)[4]["link_metric"] for x in actions]
    assert a != b
    envs = aru.UavVectorEnv(2, config=SMALL_GRID)
    envs.reset(seed=2**100)
    with pytest.raises(ValueError, match="allowed 0 or more"):
        envs.reset(seed=[-1, 0])


def test_vector_env_parity_and_action_checks():
    envs = aru.UavVectorEnv(3, config=SMALL_GRID)
    assert envs.get_attr("max_steps") == (envs.max_steps,) * 3
    assert envs.call("optimum") == (envs.optimum(),) * 3
    assert envs.call("action_masks")[1].tolist() == [1, 1, 1, 1]
    with pytest.raises(AttributeError):
        envs.get_attr("nonsense")
    envs.reset(seed=0)
    envs.step(np.array([2, 2, 2]))
    obs, info = envs.reset(options={"reset_mask": np.array([True, False, True])})
    assert info["_state"].tolist() == [True, False, True]
    assert info["_action_mask"].tolist() == [True, False, True]
    with pytest.raises(TypeError, match="integers"):
        envs.step(np.array([0.7, 1.2, 2.0]))
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.array([[0, 1, 2]]))
    pi = np.zeros(envs.num_states, dtype=np.int64)
    assert envs.policy_expected_return(pi) == aru.UavEnv(config=SMALL_GRID).policy_expected_return(pi)


@pytest.mark.sb3
def test_sb3_adapter_parity():
    from aru.sb3 import AruVecEnv

    venv = AruVecEnv(2, config=SMALL_GRID, seed=0)
    single = aru.UavEnv(config=SMALL_GRID)
    assert venv.optimum() == single.optimum()
    pi = np.full(venv.num_states, 2)
    assert venv.env_method("policy_expected_return", pi) == [single.policy_expected_return(pi)] * 2
    assert venv.get_attr("max_steps", indices=[1]) == [single.max_steps]
    venv.reset()
    with pytest.raises(TypeError, match="integers"):
        venv.step(np.array([0.5, 1.0]))
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.array([0, 1, 2]))
    venv.step(np.array([[1], [2]]))  # (n, 1), as some SB3 policies give
    assert AruVecEnv(1, config=SMALL_GRID, max_episode_steps=6).max_steps == 6


def test_the_text_render_shows_the_no_fly_cells():
    from conftest import ROOT

    env = aru.UavEnv(config=str(ROOT / "examples" / "scenes" / "corridor.toml"), render_mode="ansi")
    env.reset(seed=0)
    grid = env.render().splitlines()[:-1]
    blocked = sum(row.count("#") for row in grid)
    assert blocked > 0
    # Every '#' is a cell the known model refuses (a move east into it from the west bumps:
    # the UAV stays), every '.' one it enters.
    k = env.known_model()
    nxt = {(int(s), int(a)): int(t) for s, a, t in zip(k["state"], k["action"], k["next_state"])}
    rows, cols = len(grid), len(grid[0])
    checked = 0
    for r in range(rows):
        line = grid[rows - 1 - r]  # north up
        for c in range(1, cols):
            west = r * cols + c - 1
            if line[c - 1] == "#" or (west, 2) not in nxt:
                continue
            assert (nxt[(west, 2)] == west) == (line[c] == "#"), (r, c)
            checked += 1
    assert checked > blocked


@pytest.mark.parametrize("observation", ["index-time", "features-time"])
def test_gymnasiums_checker_passes_on_the_time_aware_observations(observation):
    from gymnasium.utils.env_checker import check_env

    env = gym.make("aru/UavGrid-v0", config=SMALL_GRID, observation=observation, max_episode_steps=9)
    check_env(env.unwrapped, skip_render_check=True)
