"""Tabular Q-learning in plain numpy over the Gymnasium environment, against aru's Rust learner.

Run from the repository root after ``pip install ./python``::

    python python/examples/q_learning_numpy.py                  # 5 x 5 gridworld, 2000 episodes
    python python/examples/q_learning_numpy.py --set grid.cells_x=10 --set grid.cells_y=10

Two runs of the same algorithm (aru's Q-learning: epsilon-greedy with random tie-breaks, the
update ``Q(s, a) += alpha (r + gamma max Q(s', .) - Q(s, a))``, no bootstrap at termination,
bootstrap through truncation; docs/model.md §8) with the configuration's alpha, epsilon and
gamma:

* **exact**: the agent draws its exploration from the environment's own aru stream
  (``env.unwrapped.aru_rng``) in the Rust learner's order, so after ``reset(seed=S)`` its Q table
  and every episode return are those of ``aru train --algo q-learning --seed S``, bit for bit
  (checked against ``aru.train``, which runs the CLI's code);
* **numpy**: the agent explores with its own ``numpy.random.Generator``, as a Gymnasium user
  would: a different random path, so the results agree in distribution, not in bits; the table
  compares the learned greedy policy's exact expected return with the Rust run's.
"""

from __future__ import annotations

import argparse
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

import aru


class Draws(Protocol):
    def random(self) -> float: ...
    def below(self, n: int) -> int: ...


class NumpyDraws:
    """Exploration draws from a numpy Generator."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def random(self) -> float:
        return float(self.rng.random())

    def below(self, n: int) -> int:
        return int(self.rng.integers(n))


def greedy_random_tie(row: np.ndarray, draws: Draws) -> int:
    """A greedy action, ties broken uniformly (one draw only when there is a tie)."""
    m = row.max()
    ties = np.flatnonzero(row == m)
    if len(ties) == 1:
        return int(ties[0])
    return int(ties[draws.below(len(ties))])


def epsilon_greedy(row: np.ndarray, eps: float, draws: Draws) -> int:
    """A uniform action with probability ``eps``, else greedy (aru's order of draws)."""
    if eps > 0.0 and draws.random() < eps:
        return draws.below(len(row))
    return greedy_random_tie(row, draws)


def q_learning(
    env: gym.Env,
    episodes: int,
    alpha: float,
    gamma: float,
    epsilon: float,
    seed: int,
    draws: Draws,
    q_init: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Q-learning on an environment with ``Discrete`` observations: the Q table and the
    undiscounted return of every episode. The first reset is seeded with ``seed``; later
    resets continue the environment's stream."""
    n, na = env.observation_space.n, env.action_space.n
    max_steps = env.unwrapped.max_steps
    q = np.full((n, na), q_init, dtype=np.float64)
    returns = np.empty(episodes)
    for ep in range(episodes):
        s, _ = env.reset(seed=seed if ep == 0 else None)
        a = epsilon_greedy(q[s], epsilon, draws)
        g, steps = 0.0, 0
        while True:
            s2, r, terminated, truncated, _ = env.step(a)
            steps += 1
            g += r
            end = terminated or truncated or steps >= max_steps
            boot = 0.0 if terminated else gamma * q[s2].max()
            q[s, a] += alpha * (r + boot - q[s, a])
            if end:
                break
            s = s2
            a = epsilon_greedy(q[s], epsilon, draws)
        returns[ep] = g
    return q, returns


def settings(env: gym.Env) -> dict[str, Any]:
    """alpha, gamma, epsilon and episodes from the environment's checked configuration."""
    rl = env.unwrapped.config["rl"]
    for k in ("alpha_schedule", "epsilon_schedule"):
        if rl[k] != "constant":
            raise SystemExit(f"this example implements constant schedules; rl.{k} = {rl[k]!r}")
    return {"alpha": rl["alpha"], "gamma": rl["gamma"], "epsilon": rl["epsilon"],
            "q_init": rl["q_init"], "episodes": rl["episodes"], "seed": rl["seed"]}


def parse_sets(sets: list[str]) -> dict[str, Any]:
    """``--set key=value`` arguments as a config dict, each value parsed as ``aru --set``
    parses it."""
    return dict(aru.parse_set(s) for s in sets)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="an aru configuration key, as `aru --set`")
    p.add_argument("--episodes", type=int, help="rl.episodes")
    p.add_argument("--seed", type=int, help="rl.seed")
    args = p.parse_args()
    config = parse_sets(args.set)
    if args.episodes is not None:
        config["rl.episodes"] = args.episodes
    if args.seed is not None:
        config["rl.seed"] = args.seed

    env = gym.make("aru/UavGrid-v0", config=config)
    st = settings(env)
    hyper = {k: st[k] for k in ("alpha", "gamma", "epsilon", "q_init")}
    rust = aru.train(config, algo="q-learning")

    q_exact, ret_exact = q_learning(env, st["episodes"], seed=st["seed"],
                                    draws=env.unwrapped.aru_rng, **hyper)
    exact = np.array_equal(q_exact, rust["q"]) and np.array_equal(ret_exact, rust["episode_return"])

    q_np, ret_np = q_learning(env, st["episodes"], seed=st["seed"],
                              draws=NumpyDraws(st["seed"]), **hyper)
    u = env.unwrapped
    best = u.best_expected_return()
    w = min(100, st["episodes"])
    rows = [
        ("Rust (aru.train)", rust["episode_return"], rust["q"]),
        ("numpy, aru's stream", ret_exact, q_exact),
        ("numpy, own Generator", ret_np, q_np),
    ]
    print(f"{u.num_states} states, {st['episodes']} episodes, alpha {st['alpha']}, "
          f"gamma {st['gamma']}, epsilon {st['epsilon']}, seed {st['seed']}")
    print(f"best expected return ({u.optimum()['kind']}, {u.optimum()['method']}): {best:.6f}")
    print(f"{'run':<24} {'mean return, last ' + str(w):>24} {'greedy policy: expected return':>32} {'gap':>10}")
    for name, ret, q in rows:
        pol = u.policy_expected_return(q.argmax(axis=1))
        print(f"{name:<24} {ret[-w:].mean():>24.6f} {pol:>32.6f} {best - pol:>10.6f}")
    print(f"numpy on aru's stream equals the Rust learner bit for bit: {exact}")
    if not exact:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
