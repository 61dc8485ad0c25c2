"""Deep RL against the exact optimum: one agent on one benchmark task, beside tuned tabular
Q-learning with the same env-step budget, measured by aru's benchmark protocol.

Run from the repository root after ``pip install "./python[sb3]"``::

    python python/examples/sb3_optimality_gap.py                          # DQN on grid10-v0
    python python/examples/sb3_optimality_gap.py --algo ppo --task grid20-v0
    python -m aru.bench list                                              # the tasks

A thin caller of :mod:`aru.bench` (the frozen tasks, the exact returns, the normalised score)
and :mod:`aru.agents` (the agents and their stated settings). The deep agent sees the task's
``"features"`` observation; since the features are a function of the state, its greedy action
in every state is a policy over states, which aru evaluates exactly on the known model within
the step limit: the gap ``R* - R`` is exact, not an estimate. The normalised score is ``(R -
R_rand) / (R* - R_rand)`` (1 at the optimum, 0 for uniform random play); the landing rate and
the flown mean come from ``--flights`` flights on aru's evaluation stream. The whole table over
agents, tasks and seeds is ``python -m aru.bench compare`` (docs/benchmark.md).
"""

from __future__ import annotations

import argparse

from aru import agents, bench


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="grid10-v0", choices=list(bench.TASKS))
    p.add_argument("--algo", choices=["dqn", "ppo", "maskable-ppo"], default="dqn")
    p.add_argument("--steps", type=int, default=0, help="env-step budget (default: the task's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--flights", type=int, default=100)
    args = p.parse_args()

    task = bench.task(args.task)
    budget = args.steps or task.budget_steps
    env = task.make()
    opt = env.optimum()
    print(f"{task.id}: {task.description}; {env.num_states} states, step limit {env.max_steps}; "
          f"optimum {opt['value']:.4f} ({opt['kind']}: {opt['method']}; stationary: {opt['stationary']})")
    rows = [agents.run_one(task, a, args.seed, budget, flights=args.flights, curve_points=1)
            for a in (args.algo, "q-learning", "random")]
    print(f"\n| policy | training env steps | expected return (exact) | gap | normalised score | landing rate | flown mean |")
    print("|---|---|---|---|---|---|---|")
    print(f"| DP optimum ({opt['kind']}) | - | {opt['value']:.4f} | 0 | 1 | - | - |")
    for r in rows:
        print(f"| {r['agent']} | {r['steps_used']} | {r['expected_return']:.4f} | {r['gap']:.4f} | "
              f"{r['normalised_score']:.4f} | {r['landing_rate']:.0%} | {r['flown_mean']:.4f} |")
    print(f"\n{args.algo} trained in {rows[0]['wall_s']:.0f} s.")


if __name__ == "__main__":
    main()
