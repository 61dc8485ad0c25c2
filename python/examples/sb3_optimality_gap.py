"""Deep RL against the exact optimum: Stable-Baselines3 on a 40 x 40 gridworld's features.

Run from the repository root after ``pip install "./python[sb3]"``::

    python python/examples/sb3_optimality_gap.py                     # DQN, 200k steps
    python python/examples/sb3_optimality_gap.py --algo ppo --steps 400000
    python python/examples/sb3_optimality_gap.py --set grid.landing_bonus=2

A 40 x 40 grid has 1,600 cells and episodes of up to ``grid.max_steps`` moves: tabular
Q-learning with the same budget of environment steps visits most cells a handful of times. The
deep agent sees the ``"features"`` observation (the cell's normalised position, altitude,
distance to B, expected link metric, direction to the tower) through aru's native
Stable-Baselines3 ``VecEnv``. Because the features are a function of the cell, the trained
network's greedy action in every cell is a policy over states, and aru evaluates it exactly on
the scenario's known model (finite-horizon DP, undiscounted, within the step limit): the
optimality gap ``best expected return - policy's expected return`` is exact, not an estimate.
Flown greedy returns (mean of ``--eval-episodes`` flights) are reported beside it.

It uses aru's default reward rule, ``grid.reward_rule = "markov"`` (the link reward minus the
step's energy cost): the reward is Markov in the cell, so the known model is the environment in
expectation and its optimum is exact (``env.optimum()["kind"] == "exact"``). Under the
``"paper"`` rule (the revisit penalty depends on the path) a 40 x 40 grid has no exact optimum,
only a lower bound, and the script says so. Configuration keys pass through ``--set`` to aru's
loader unchanged.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import aru
from aru.sb3 import AruVecEnv

DEFAULTS = {"grid.cells_x": 40, "grid.cells_y": 40, "grid.max_steps": 200}


def fly_greedy(
    env: aru.UavEnv, actions: np.ndarray, episodes: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Undiscounted returns of ``episodes`` flights of the state policy ``actions`` on the
    evaluation stream of ``seed``, and whether each landed in B."""
    out = np.empty(episodes)
    landed = np.zeros(episodes, dtype=bool)
    for k in range(episodes):
        if k == 0:
            env.reset(seed=seed, options={"stream": "evaluation"})
        else:
            env.reset()
        g = 0.0
        while True:
            # The observation is the feature vector; the policy is indexed by the state.
            _, r, term, trunc, _ = env.step(int(actions[env.state]))
            g += r
            if term or trunc:
                landed[k] = term
                break
        out[k] = g
    return out, landed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--algo", choices=["dqn", "ppo"], default="dqn")
    p.add_argument("--steps", type=int, default=200_000, help="environment steps of training")
    p.add_argument("--envs", type=int, default=8, help="copies in the vector env")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--eval-episodes", type=int, default=100)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="an aru configuration key, as `aru --set` (after the defaults above)")
    args = p.parse_args()

    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.vec_env import VecMonitor

    config = {**DEFAULTS, **dict(aru.parse_set(s) for s in args.set)}
    env = aru.UavEnv(config=config, observation="features")
    optimum = env.optimum()
    best = optimum["value"]
    features = env.state_features()
    print(f"{env.num_states} states, step limit {env.max_steps}, shortest flight "
          f"{env.shortest_steps} moves; best expected return {best:.4f} "
          f"({optimum['kind']}: {optimum['method']})")

    venv = VecMonitor(AruVecEnv(args.envs, config=config, observation="features", seed=args.seed))
    if args.algo == "dqn":
        model = DQN("MlpPolicy", venv, learning_rate=5e-4, buffer_size=100_000,
                    learning_starts=5_000, batch_size=128, gamma=0.99, train_freq=4,
                    target_update_interval=2_000, exploration_fraction=0.3,
                    exploration_final_eps=0.02, policy_kwargs={"net_arch": [128, 128]},
                    seed=args.seed, device="cpu", verbose=0)
    else:
        model = PPO("MlpPolicy", venv, n_steps=512, batch_size=1024, gamma=0.99,
                    ent_coef=0.01, policy_kwargs={"net_arch": [128, 128]},
                    seed=args.seed, device="cpu", verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    train_s = time.perf_counter() - t0

    actions, _ = model.predict(features, deterministic=True)
    deep = env.policy_expected_return(actions)
    flown, landed = fly_greedy(env, actions, args.eval_episodes, args.seed)

    # Tabular Q-learning with about the same number of environment steps (aru's Rust learner).
    episodes = max(1, args.steps // env.max_steps)
    tab = aru.train({**config, "rl.gamma": 0.99}, algo="q-learning", episodes=episodes, seed=args.seed)

    half = 1.96 * flown.std(ddof=1) / np.sqrt(len(flown)) if len(flown) > 1 else float("nan")
    print(f"\n| policy | training env-steps | expected return (exact) | gap to the optimum | flown greedy return (mean, 95%) |")
    print("|---|---|---|---|---|")
    print(f"| DP optimum ({optimum['kind']}) | - | {best:.4f} | 0 | - |")
    print(f"| {args.algo.upper()} (SB3, features) | {args.steps} | {deep:.4f} | {best - deep:.4f} "
          f"({100 * (best - deep) / abs(best):.1f}%) | {flown.mean():.4f} +- {half:.4f} |")
    print(f"| tabular Q-learning (aru, {episodes} episodes) | {tab['steps_total']} | "
          f"{tab['policy_expected_return']:.4f} | {tab['optimality_gap']:.4f} "
          f"({100 * tab['optimality_gap'] / abs(best):.1f}%) | {tab['trajectory']['return']:.4f} (one flight) |")
    print(f"\n{args.algo.upper()} trained in {train_s:.0f} s; {landed.mean():.0%} of its greedy "
          f"flights landed in B.")


if __name__ == "__main__":
    main()
