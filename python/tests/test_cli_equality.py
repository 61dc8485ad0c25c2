"""Python gets the Rust CLI's numbers: the same seed and the same action sequence give the same
episode returns as `aru train`, bit for bit, on both scenarios and both streams."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import aru
from conftest import run_aru

GRID_SETS = ["--set", "grid.cells_x=6", "--set", "grid.cells_y=5"]
GRID_CONFIG = {"grid.cells_x": 6, "grid.cells_y": 5}


def _greedy(q_json: dict) -> np.ndarray:
    q = q_json["policy"]["q"]
    values = np.asarray(q["values"], dtype=np.float64).reshape(q["num_states"], q["num_actions"])
    return values.argmax(axis=1)  # lowest action on ties, as aru's greedy flights


def _returns(path) -> list[float]:
    with open(path) as f:
        return [float(row["return"]) for row in csv.DictReader(f)]


def _fly(env, policy, seed=None, options=None):
    obs, info = env.reset(seed=seed, options=options)
    total, steps = 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(int(policy[obs]))
        total += r
        steps += 1
        if term or trunc:
            return total, steps, info


@pytest.mark.parametrize(
    "scenario, sets, config",
    [("grid", GRID_SETS, GRID_CONFIG), ("updown", [], None)],
)
def test_mdp_episodes_equal_aru_train_episode_returns(aru_bin, tmp_path, scenario, sets, config):
    # `--algo mdp` flies a fixed greedy policy for every episode on the learning stream: the
    # same actions from Python on reset(seed=S), reset(), ... give the same returns.
    seed, episodes = 7, 40
    out = tmp_path / "mdp"
    run_aru(aru_bin, *sets, "train", "--scenario", scenario, "--algo", "mdp",
            "--episodes", str(episodes), "--seed", str(seed), "--out", str(out), cwd=tmp_path)
    expected = _returns(out / "episodes.csv")
    policy = _greedy(json.loads((out / "q_table.json").read_text()))
    env = aru.UavEnv(scenario=scenario, config=config)
    got = [_fly(env, policy, seed=seed)[0]]
    got += [_fly(env, policy)[0] for _ in range(episodes - 1)]
    assert got == expected
    assert len(set(got)) > 1  # the positions (and slips) are random: not one number repeated


@pytest.mark.parametrize(
    "scenario, sets, config",
    [("grid", GRID_SETS, GRID_CONFIG), ("updown", [], None)],
)
def test_greedy_flight_equals_aru_train_trajectory(aru_bin, tmp_path, scenario, sets, config):
    seed = 3
    out = tmp_path / "q"
    run_aru(aru_bin, *sets, "train", "--scenario", scenario, "--algo", "q-learning",
            "--episodes", "300", "--seed", str(seed), "--out", str(out), cwd=tmp_path)
    summary = json.loads((out / "summary.json").read_text())
    policy = _greedy(json.loads((out / "q_table.json").read_text()))
    env = aru.UavEnv(scenario=scenario, config=config)
    total, steps, info = _fly(env, policy, seed=seed, options={"stream": "evaluation"})
    assert total == summary["trajectory_return"]
    assert steps == summary["trajectory_steps"]
    assert info["flight_length_m"] == summary["flight_length_m"]
    assert info["flight_time_s"] == summary["flight_time_s"]
    assert info["energy_j"] == summary["flight_energy_j"]
    assert env.best_expected_return() == summary["best_expected_return"]
    assert env.optimum()["kind"] == summary["optimum_kind"] == "exact"
    assert env.optimum()["method"] == summary["optimum_method"]
    assert env.policy_expected_return(policy) == summary["policy_expected_return"]


def test_aru_train_from_python_equals_the_cli(aru_bin, tmp_path):
    out = tmp_path / "sarsa"
    run_aru(aru_bin, *GRID_SETS, "train", "--algo", "sarsa", "--episodes", "150", "--seed", "9",
            "--out", str(out), cwd=tmp_path)
    summary = json.loads((out / "summary.json").read_text())
    q_json = json.loads((out / "q_table.json").read_text())
    r = aru.train(GRID_CONFIG, algo="sarsa", episodes=150, seed=9)
    assert list(r["episode_return"]) == _returns(out / "episodes.csv")
    np.testing.assert_array_equal(r["q"].ravel(), np.asarray(q_json["policy"]["q"]["values"]))
    assert r["trajectory"]["return"] == summary["trajectory_return"]
    assert r["best_expected_return"] == summary["best_expected_return"]
    assert r["optimum"]["kind"] == summary["optimum_kind"]
    assert r["optimality_gap"] == summary["optimality_gap"]
    assert r["trajectory"]["energy_j"] == summary["flight_energy_j"]


def test_train_refuses_bad_arguments_with_aru_messages():
    with pytest.raises(aru.ConfigError, match=r'rl.algo.*train\(algo="dqn"\).*q-learning'):
        aru.train(algo="dqn")
    with pytest.raises(aru.ConfigError, match="rl.episodes"):
        aru.train(episodes=0)
    with pytest.raises(ValueError, match="seed"):
        aru.train(seed=-1)
