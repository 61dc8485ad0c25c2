"""The examples compute what they claim: numpy Q-learning on aru's stream is aru's Rust learner
bit for bit; on its own Generator it learns as well in distribution."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import aru
from conftest import ROOT
from q_learning_numpy import NumpyDraws, q_learning, settings


@pytest.mark.parametrize(
    "env_id, config",
    [
        ("aru/UavGrid-v0", {"rl.episodes": 300, "rl.seed": 4}),
        ("aru/UavGrid-v0", {"grid.cells_x": 7, "grid.cells_y": 4, "rl.episodes": 200, "rl.seed": 11, "rl.epsilon": 0.2, "rl.q_init": 0.5}),
        ("aru/UavUpDown-v0", {"rl.episodes": 400, "rl.seed": 2}),
    ],
)
def test_numpy_q_learning_on_arus_stream_is_the_rust_learner_bit_for_bit(env_id, config):
    env = gym.make(env_id, config=config)
    st = settings(env)
    rust = aru.train(config, scenario=env.unwrapped.scenario, algo="q-learning")
    q, returns = q_learning(env, st["episodes"], st["alpha"], st["gamma"], st["epsilon"],
                            seed=st["seed"], draws=env.unwrapped.aru_rng, q_init=st["q_init"])
    np.testing.assert_array_equal(returns, rust["episode_return"])
    np.testing.assert_array_equal(q, rust["q"])
    # Another seed is another run.
    q2, _ = q_learning(env, st["episodes"], st["alpha"], st["gamma"], st["epsilon"],
                       seed=st["seed"] + 1, draws=env.unwrapped.aru_rng, q_init=st["q_init"])
    assert not np.array_equal(q2, rust["q"])


def test_numpy_q_learning_with_its_own_generator_learns_the_same_policy_value():
    # The 5 x 5 gridworld (the default markov rule, a landing bonus of 2): over 8 seeds each,
    # the greedy policies of the numpy runs and of aru's Rust runs are near the exact optimum
    # alike. A run either finds B or learns a loop that never lands (return about -14), so the
    # runs are compared by their medians, not their means (which count the loops).
    config = {"grid.max_steps": 40, "rl.episodes": 1500, "grid.landing_bonus": 2.0}
    env = gym.make("aru/UavGrid-v0", config=config)
    st = settings(env)
    u = env.unwrapped
    best = u.optimum()
    assert best["kind"] == "exact"
    ours, theirs = [], []
    for seed in range(8):
        q, _ = q_learning(env, st["episodes"], st["alpha"], st["gamma"], st["epsilon"],
                          seed=seed, draws=NumpyDraws(seed))
        ours.append(u.policy_expected_return(q.argmax(axis=1)))
        theirs.append(aru.train(config, algo="q-learning", seed=seed)["policy_expected_return"])
    assert max(ours + theirs) <= best["value"] + 1e-9
    assert np.median(ours) == pytest.approx(np.median(theirs), rel=0.05)
    assert np.median(ours) == pytest.approx(best["value"], rel=0.1)


def test_the_q_learning_example_runs_and_reports_equality():
    out = subprocess.run(
        [sys.executable, str(ROOT / "python/examples/q_learning_numpy.py"), "--episodes", "200"],
        capture_output=True, text=True, check=True,
    )
    assert "equals the Rust learner bit for bit: True" in out.stdout
    assert "best expected return" in out.stdout


@pytest.mark.sb3
def test_the_sb3_example_runs_a_task_and_reports_its_exact_gap():
    out = subprocess.run(
        [sys.executable, str(ROOT / "python/examples/sb3_optimality_gap.py"), "--algo", "ppo",
         "--task", "updown-v0", "--steps", "512", "--flights", "2"],
        capture_output=True, text=True, check=True,
    )
    assert "(exact: " in out.stdout
    from aru import bench

    best = bench.task("updown-v0").make().best_expected_return()
    assert f"| DP optimum (exact) | - | {best:.4f} | 0 | 1 | - | - |" in out.stdout
    assert "| ppo | 2048 |" in out.stdout  # one rollout of 8 x 256 steps
    assert "| random | 0 |" in out.stdout
