"""The mission (scenario 3, ``aru/UavMission-v0``): its registration and config, the action
masks (``info["action_mask"]``, ``action_masks()``, refused masked actions), the moves left in
its observations, the exact optimum of Bayerlein et al. 2018 (``examples/scenes/
bayerlein2018.toml``) and the flight that reaches it, the vector envs' masks, and render."""

from __future__ import annotations

import copy
import json
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import aru
from aru.envs import LegalDiscrete
from conftest import ROOT

ID = "aru/UavMission-v0"
BAYERLEIN = ROOT / "examples" / "scenes" / "bayerlein2018.toml"
# The exact optimum of the 50-move flight (docs/model.md §11), as the oracle fixture holds it.
OPTIMUM = 2146.9870916758955
NORTH, SOUTH, EAST, WEST, HOVER = range(5)


@pytest.fixture(scope="module")
def oracle() -> dict:
    path = ROOT / "crates" / "aru-experiment" / "tests" / "data" / "cfoh" / "cfoh_oracle.json"
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def optimal_actions(oracle) -> list[int]:
    """cfoh's optimal flight in aru's numbering: cfoh's UP, DOWN, LEFT, RIGHT are north, south,
    west, east."""
    return [[NORTH, SOUTH, WEST, EAST][a] for a in oracle["optimum"]["actions"]]


def test_the_registered_id_makes_the_mission():
    env = gym.make(ID)
    u = env.unwrapped
    assert isinstance(u, aru.UavEnv) and u.scenario == "mission"
    assert env.spec.kwargs == {"scenario": "mission"} and aru.ENV_IDS[ID] == "mission"
    # The defaults: 10 x 10 cells, 40 moves, hover on, masked moves (docs/model.md §11).
    assert u.action_names == ["north", "south", "east", "west", "hover"]
    assert u.num_states == 100 * 41 + 1 and u.max_steps == 40
    assert env.action_space == gym.spaces.Discrete(5) and u.masks_actions
    assert isinstance(u.action_space, LegalDiscrete)
    assert not aru.UavEnv("grid").masks_actions
    # A bumping mission masks nothing: a plain Discrete.
    bump = aru.UavEnv("mission", config={"mission.invalid_moves": "bump"})
    assert not bump.masks_actions and type(bump.action_space) is gym.spaces.Discrete


@pytest.mark.parametrize("config", [None, "bayerlein"])
@pytest.mark.parametrize("observation", ["index", "features"])
def test_gymnasium_check_env_passes_without_warning(config, observation):
    # The start is a corner (two or three legal actions): check_env's random actions are
    # drawn by the LegalDiscrete action space among the legal ones.
    config = BAYERLEIN if config else None
    for render_mode in (None, "ansi"):
        env = gym.make(ID, config=config, observation=observation, render_mode=render_mode)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            gym_check_env(env.unwrapped)


def test_config_path_resolves_the_scene_file_next_to_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # far from examples/scenes
    env = gym.make(ID, config=str(BAYERLEIN))
    u = env.unwrapped
    assert u.num_states == 225 * 51 + 1 and u.max_steps == 50
    assert u.action_names == ["north", "south", "east", "west"]
    assert u.config["scene"]["file"] == str(BAYERLEIN.parent / "bayerlein2018.geojson")
    # The same through (path, dict), the dict applied after the file.
    short = aru.UavEnv("mission", config=(BAYERLEIN, {"mission.budget_moves": 10}))
    assert short.max_steps == 10


def test_bayerlein_optimum_and_the_optimal_flight(oracle, optimal_actions):
    env = gym.make(ID, config=BAYERLEIN)
    u = env.unwrapped
    opt = u.optimum()
    assert opt["kind"] == "exact"
    assert opt["value"] == pytest.approx(OPTIMUM, abs=1e-9)
    assert u.best_expected_return() == opt["value"]
    assert oracle["optimum"]["value"] == OPTIMUM

    obs, info = env.reset(seed=0)
    assert obs == u.start_state == 0
    total, moves = 0.0, 0
    for a in optimal_actions:
        assert info["action_mask"][a] == 1
        obs, r, terminated, truncated, info = env.step(a)
        total += r
        moves += 1
        assert not truncated
        if terminated:
            break
    # Back at the landing cell (0, 0) at move 50 exactly: the state is 50 * 225 + 0.
    assert moves == 50 and terminated
    assert obs == info["state"] == 50 * 225 and u.is_goal(obs)
    assert total == pytest.approx(OPTIMUM, abs=1e-9)
    assert u._core.episode_return == total
    # The flight cannot go on: a step after its end is refused.
    with pytest.raises(RuntimeError, match="flight has ended"):
        env.step(NORTH)


def test_masks_at_the_start_and_masked_actions_are_refused():
    env = gym.make(ID, config=BAYERLEIN)
    u = env.unwrapped
    _, info = env.reset(seed=1)
    # The bottom-left corner: north and east only.
    mask = info["action_mask"]
    assert mask.dtype == np.int8 and mask.shape == (4,)
    np.testing.assert_array_equal(mask, [1, 0, 1, 0])
    np.testing.assert_array_equal(u.action_masks(), mask)
    assert u.action_masks() is not u.action_masks()  # fresh arrays
    for bad, name in [(SOUTH, "south"), (WEST, "west")]:
        with pytest.raises(
            ValueError,
            match=rf"action {bad} \({name}\) is not legal in state 0 \(cell \[0, 0\] after 0 of "
            r"50 moves\): the legal actions there are 0 \(north\), 2 \(east\)",
        ):
            env.step(bad)
    # Refused before the world moved: the flight is still at its start, with nothing earned.
    assert u.state == 0 and u._core.episode_steps == 0 and u._core.episode_return == 0.0
    with pytest.raises(ValueError, match="out of range"):
        env.step(4)  # no hover in this scenario
    _, _, _, _, info = env.step(EAST)
    np.testing.assert_array_equal(info["action_mask"], [1, 0, 1, 1])  # (1, 0): not south
    # The action space draws legal actions only, from the current state.
    u.action_space.seed(0)
    env.reset(seed=1)
    assert {int(u.action_space.sample()) for _ in range(50)} == {NORTH, EAST}
    # An explicit mask is Discrete.sample's.
    assert u.action_space.sample(mask=np.array([0, 0, 0, 1], dtype=np.int8)) == WEST


def test_grid_and_updown_masks_are_all_ones():
    for scenario, n in [("grid", 4), ("updown", 2)]:
        env = aru.UavEnv(scenario)
        _, info = env.reset(seed=0)
        np.testing.assert_array_equal(info["action_mask"], np.ones(n, dtype=np.int8))
        assert info["action_mask"].dtype == np.int8
        _, _, _, _, info = env.step(0)
        np.testing.assert_array_equal(info["action_mask"], np.ones(n, dtype=np.int8))
        np.testing.assert_array_equal(env.action_masks(), np.ones(n, dtype=np.int8))
        assert type(env.action_space) is gym.spaces.Discrete


def test_features_carry_the_moves_left(optimal_actions):
    env = gym.make(ID, config=BAYERLEIN, observation="features")
    u = env.unwrapped
    assert u.feature_names[-1] == "moves_left" and len(u.feature_names) == 8
    assert env.observation_space.shape == (8,)
    assert env.observation_space.dtype == np.float32
    obs, _ = env.reset(seed=0)
    assert obs[-1] == 1.0 and env.observation_space.contains(obs)
    table = u.state_features()
    assert table.shape == (u.num_states, 8) and np.isfinite(table).all()
    for t, a in enumerate(optimal_actions[:5], start=1):
        obs, _, _, _, info = env.step(a)
        assert obs[-1] == pytest.approx((50 - t) / 50)
        np.testing.assert_array_equal(obs, table[info["state"]])
    # A function of (cell, t) as the index is: the cell's features, then the moves left.
    np.testing.assert_array_equal(table[5 * 225 + 7, :7], table[7, :7])
    assert table[5 * 225 + 7, 7] == pytest.approx(45 / 50)
    assert table[-1, 7] == 0.0  # the refused state, which no flight from Python enters
    # The grid's features stay the seven.
    assert aru.UavEnv(observation="features").observation_space.shape == (7,)


def test_copies_keep_their_own_masks():
    env = aru.UavEnv("mission", config=BAYERLEIN)
    env.reset(seed=0)
    twin = copy.deepcopy(env)
    twin.step(NORTH)
    twin.step(EAST)
    # The copy's action space reads the copy's state ((1, 1): every move legal).
    np.testing.assert_array_equal(twin._core.action_mask(), [1, 1, 1, 1])
    np.testing.assert_array_equal(env.action_masks(), [1, 0, 1, 0])
    twin.action_space.seed(3)
    assert {int(twin.action_space.sample()) for _ in range(60)} == {0, 1, 2, 3}
    env.action_space.seed(3)
    assert {int(env.action_space.sample()) for _ in range(60)} == {NORTH, EAST}
    # A pickled action space holds no environment (SB3 saves its spaces this way).
    space = pickle.loads(pickle.dumps(env.action_space))
    assert space == gym.spaces.Discrete(4) and 0 <= space.sample() < 4


def test_vector_env_masks_and_refused_actions(optimal_actions):
    n = 3
    envs = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", config=BAYERLEIN)
    assert isinstance(envs, aru.UavVectorEnv)
    _, infos = envs.reset(seed=0)
    start = np.array([[1, 0, 1, 0]] * n, dtype=np.int8)
    assert infos["action_mask"].dtype == np.int8
    np.testing.assert_array_equal(infos["action_mask"], start)
    np.testing.assert_array_equal(infos["_action_mask"], np.ones(n, dtype=bool))
    np.testing.assert_array_equal(envs.action_masks(), start)
    with pytest.raises(
        ValueError,
        match=r"actions\[1\] = 1 \(south\) is not legal in state 0 of copy 1 .*: the legal "
        r"actions there are 0 \(north\), 2 \(east\)",
    ):
        envs.step(np.array([NORTH, SOUTH, EAST]))
    obs, *_ , infos = envs.step(np.array([NORTH, NORTH, EAST]))
    assert list(obs) == [225 + 15, 225 + 15, 225 + 1]  # the refused call moved nothing
    np.testing.assert_array_equal(infos["action_mask"], [[1, 1, 1, 0], [1, 1, 1, 0], [1, 0, 1, 1]])
    np.testing.assert_array_equal(envs.action_masks(), infos["action_mask"])
    # Masked sampling over the batch: legal actions for every copy.
    envs.action_space.seed(0)
    for _ in range(10):
        actions = envs.action_space.sample(mask=tuple(envs.action_masks()))
        envs.step(actions)

    # All copies fly the optimal flight: its return, terminated at move 50, then reset.
    envs.reset(seed=0)
    total = np.zeros(n)
    for k, a in enumerate(optimal_actions):
        _, r, term, trunc, infos = envs.step(np.full(n, a))
        total += r
        assert not trunc.any() and term.all() == (k == 49)
    np.testing.assert_allclose(total, OPTIMUM, rtol=0, atol=1e-9)
    obs, r, term, _, infos = envs.step(np.full(n, SOUTH))  # ignored: the autoreset step
    assert list(obs) == [0] * n and not r.any() and not term.any()
    np.testing.assert_array_equal(infos["action_mask"], start)


def test_vector_env_equals_single_envs_under_legal_random_actions():
    n = 4
    config = {"mission.budget_moves": 8}  # short flights: many autoresets
    native = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", config=config)
    sync = gym.make_vec(ID, num_envs=n, vectorization_mode="sync", config=config)
    o1, i1 = native.reset(seed=7)
    o2, i2 = sync.reset(seed=7)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(i1["action_mask"], i2["action_mask"])
    native.action_space.seed(1)
    ends = 0
    for _ in range(60):
        actions = native.action_space.sample(mask=tuple(native.action_masks()))
        a, b = native.step(actions), sync.step(actions)
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(a[4]["action_mask"], b[4]["action_mask"])
        np.testing.assert_array_equal(a[4]["state"], b[4]["state"])
        ends += int(a[2].sum())
    assert ends > 10


def test_render_rgb_and_ansi(optimal_actions):
    env = gym.make(ID, config=BAYERLEIN, render_mode="rgb_array")
    env.reset(seed=0)
    blank = env.render()
    for a in optimal_actions[:20]:
        env.step(a)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (560, 640, 3)
    assert frame.std() > 10 and not np.array_equal(frame, blank)  # the path is drawn

    text = gym.make(ID, config=BAYERLEIN, render_mode="ansi")
    text.reset(seed=0)
    lines = text.render().splitlines()
    assert len(lines) == 16 and all(len(row) == 15 for row in lines[:15])
    assert lines[14][0] == "U"  # the UAV at the start, the bottom-left cell
    assert sum(row.count("#") for row in lines[:15]) == 8  # the obstacle: 2 x 4 cells
    assert sum(row.count("u") for row in lines[:15]) == 2  # the two users
    assert lines[15].startswith("move 0 of 50  moves left 50  return 0.0000")
    for a in optimal_actions[:3]:
        text.step(a)
    lines = text.render().splitlines()
    assert [row[0] for row in lines[11:15]] == ["U", "*", "*", "L"]  # start = landing: L
    assert lines[15].startswith("move 3 of 50  moves left 47")


@pytest.mark.sb3
def test_sb3_check_env_and_the_sb3_vec_env_masks():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from aru.sb3 import AruVecEnv, make_vec_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(gym.make(ID, config=BAYERLEIN).unwrapped, warn=True)

    envs = make_vec_env(ID, n_envs=2, seed=0, config=BAYERLEIN)
    envs.reset()
    # sb3-contrib's MaskablePPO: get_attr finds action_masks, env_method calls it per copy.
    assert len(envs.get_attr("action_masks")) == 2
    masks = np.stack(envs.env_method("action_masks"))
    np.testing.assert_array_equal(masks, [[1, 0, 1, 0]] * 2)
    np.testing.assert_array_equal(envs.action_masks(), masks)
    np.testing.assert_array_equal(envs.env_method("action_masks", indices=[1])[0], [1, 0, 1, 0])
    with pytest.raises(ValueError, match=r"actions\[0\] = 3 \(west\) is not legal"):
        envs.step(np.array([WEST, NORTH]))

    # Equal to DummyVecEnv over single envs: the infos' masks are of the info's state.
    n, config = 3, {"mission.budget_moves": 6}
    native = AruVecEnv(n, "mission", config=config, seed=4, infos="all")
    dummy = DummyVecEnv([lambda: aru.UavEnv("mission", config=config) for _ in range(n)])
    dummy.seed(4)
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    rng = np.random.default_rng(2)
    for _ in range(30):
        masks = native.action_masks()
        np.testing.assert_array_equal(masks, np.stack(dummy.env_method("action_masks")))
        actions = np.array([rng.choice(np.flatnonzero(m)) for m in masks])
        o1, r1, d1, i1 = native.step(actions)
        o2, r2, d2, i2 = dummy.step(actions)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for a, b in zip(i1, i2):
            assert a.keys() == b.keys()
            np.testing.assert_array_equal(a["action_mask"], b["action_mask"])
    for a, b in zip(native.reset_infos, dummy.reset_infos):
        np.testing.assert_array_equal(a["action_mask"], b["action_mask"])
