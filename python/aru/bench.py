"""aru's benchmark protocol: named frozen tasks, and any policy measured exactly against the
optimum.

A **task** (:data:`TASKS`) is a stable id (``grid10-v0``), a frozen configuration (the file
``aru/tasks/ID.toml``, every key explicit, so that no later change of a default can change it;
a change is a new id), the observation agents see, and an env-step budget. For a **policy**,
given as

* a deterministic state policy: ints, ``(num_states,)``;
* a stochastic state policy: floats, ``(num_states, num_actions)``, rows summing to 1;
* a time-dependent policy: ints, ``(max_steps, num_states)``, row ``t`` the action after ``t``
  steps (for the ``"index-time"`` / ``"features-time"`` observations);
* or a callable that maps a batch of observations to a batch of actions (``lambda obs:
  model.predict(obs, deterministic=True)[0]``), tabulated on the observation of every state
  (and every step for the time-aware observations), so it is one of the above;

:func:`evaluate` gives the exact expected return (on the known model, within the step limit),
the exact uniform-random return (uniform over the legal actions), the optimum, the gap
``R* - R``, the normalised score ``(R - R_rand) / (R* - R_rand)``, and, from ``flights``
flights on aru's evaluation stream, the landing rate and the flown returns. :func:`summarise`
gives the median, the interquartile mean with a seeded percentile-bootstrap interval and the
Student-t interval of the mean over training seeds.

``python -m aru.bench list`` lists the tasks; ``python -m aru.bench show TASK`` their optimum,
random return and whether a stationary policy attains the optimum; ``python -m aru.bench
compare ...`` trains agents on tasks at equal budgets (:mod:`aru.agents`); ``python -m
aru.bench merge OUT DIR...`` writes one table of several ``compare --out`` directories.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from . import ENV_IDS, _aru
from .envs import UavEnv
from .vector import UavVectorEnv

__all__ = [
    "Task",
    "TASKS",
    "task",
    "policy_table",
    "expected_return",
    "random_return",
    "fly",
    "evaluate",
    "summarise",
    "main",
]


@dataclass(frozen=True)
class Task:
    """A frozen benchmark task."""

    #: The stable id (``grid10-v0``).
    id: str
    #: The Gymnasium id of its environment.
    env_id: str
    #: The observation agents see (``"features"``; ``"features-time"`` where the optimum
    #: needs the time).
    observation: str
    #: The env-step budget of one training run.
    budget_steps: int
    #: What it is, in a line.
    description: str
    #: The configuration file's name in ``aru/tasks``.
    file: str = field(default="")

    @property
    def scenario(self) -> str:
        return ENV_IDS[self.env_id]

    @property
    def config(self) -> str:
        """The path of the frozen configuration (``config=``)."""
        name = self.file or f"{self.id}.toml"
        return str(resources.files("aru") / "tasks" / name)

    def make(self, observation: str | None = None, **kwargs: Any) -> UavEnv:
        """The task's environment (:class:`aru.UavEnv`), on its observation unless given."""
        return UavEnv(self.scenario, self.config, observation or self.observation, **kwargs)

    def make_vec(self, num_envs: int, observation: str | None = None) -> UavVectorEnv:
        """The task's native vector env."""
        return UavVectorEnv(num_envs, self.scenario, self.config, observation or self.observation)

    def make_sb3(self, n_envs: int, seed: int, observation: str | None = None) -> Any:
        """The task's Stable-Baselines3 ``VecEnv`` (:class:`aru.sb3.AruVecEnv`)."""
        from .sb3 import AruVecEnv

        return AruVecEnv(
            n_envs, self.scenario, self.config, observation or self.observation, seed=seed
        )


#: The tasks by id. Budgets are env steps of one training run.
TASKS: dict[str, Task] = {
    t.id: t
    for t in [
        Task("grid10-v0", "aru/UavGrid-v0", "features", 100_000, "10 x 10 gridworld A to B (100 states)"),
        Task("grid20-v0", "aru/UavGrid-v0", "features", 300_000, "20 x 20 gridworld A to B (400 states)"),
        Task("grid40-v0", "aru/UavGrid-v0", "features", 1_000_000, "40 x 40 gridworld A to B (1,600 states)"),
        Task("grid3d-v0", "aru/UavGrid-v0", "features", 200_000, "10 x 10 x 3 levels, actions up and down"),
        Task("city-v0", "aru/UavGrid-v0", "features", 300_000, "20 x 20 over the city scene (buildings, no-fly zones, geometric LoS)"),
        Task("updown-v0", "aru/UavUpDown-v0", "features", 50_000, "the up/down MDP with wind slip (45 states)"),
        Task("timed-v0", "aru/UavGrid-v0", "features-time", 200_000, "10 x 10, landing bonus 5, energy weight 0.2: the optimum needs the time"),
        Task("mission-v0", "aru/UavMission-v0", "features", 500_000, "Bayerlein et al. 2018's mission, 15 x 15, 50 moves, masked moves"),
    ]
}


def task(task_id: str) -> Task:
    """The task ``task_id``; refused with the known ids."""
    try:
        return TASKS[task_id]
    except KeyError:
        raise ValueError(
            f"task = {task_id!r} is not known; allowed: {', '.join(TASKS)}"
        ) from None


def _env_of(target: Task | UavEnv | Any) -> Any:
    if isinstance(target, Task):
        return target.make()
    return getattr(target, "unwrapped", target)


def _observations(env: Any) -> tuple[np.ndarray, bool]:
    """The observation of every state (and every step, for the time-aware observations), as
    one batch, and whether it is time-indexed (``max_steps * num_states`` rows, row ``t * S +
    s``)."""
    n, t_max, obs = env.num_states, env.max_steps, env.observation
    if obs == "index":
        return np.arange(n, dtype=np.int64), False
    if obs == "features":
        return env.state_features(), False
    t = np.repeat(np.arange(t_max), n)
    s = np.tile(np.arange(n), t_max)
    if obs == "index-time":
        return t * n + s, True
    f = env.state_features()[s]
    left = ((t_max - t) / t_max).astype(np.float32)[:, None]
    return np.concatenate([f, left], axis=1), True


def policy_table(env: Any, policy: Any) -> tuple[str, np.ndarray]:
    """``policy`` as a table: ``("deterministic", (S,) int64)``, ``("stochastic", (S, A)
    float64)`` or ``("time", (T, S) int64)``. A callable is called once on the batch of
    every state's observation (see the module docs)."""
    env = _env_of(env)
    n, na, t_max = env.num_states, env.num_actions, env.max_steps
    if callable(policy) and not isinstance(policy, np.ndarray):
        batch, timed = _observations(env)
        actions = np.asarray(policy(batch)).reshape(-1)
        if not np.issubdtype(actions.dtype, np.integer):
            raise TypeError(f"policy(obs) must return integer actions, got dtype {actions.dtype}")
        actions = actions.astype(np.int64)
        if timed:
            return "time", actions.reshape(t_max, n)
        return "deterministic", actions
    a = np.asarray(policy)
    if a.ndim == 1 and a.shape == (n,) and np.issubdtype(a.dtype, np.integer):
        return "deterministic", a.astype(np.int64)
    if a.ndim == 2 and a.shape == (n, na) and np.issubdtype(a.dtype, np.floating):
        return "stochastic", a.astype(np.float64)
    if a.ndim == 2 and a.shape == (t_max, n) and np.issubdtype(a.dtype, np.integer):
        return "time", a.astype(np.int64)
    raise ValueError(
        f"policy has shape {a.shape} and dtype {a.dtype}; allowed: ints ({n},), floats "
        f"({n}, {na}), ints ({t_max}, {n}), or a callable of a batch of observations"
    )


def expected_return(env: Any, policy: Any) -> float:
    """The exact expected undiscounted return from A within the step limit of ``policy``
    (any form :func:`policy_table` takes)."""
    env = _env_of(env)
    kind, table = policy_table(env, policy)
    if kind == "deterministic":
        return env.policy_expected_return(table)
    if kind == "stochastic":
        return env.stochastic_policy_expected_return(table)
    return env.time_policy_expected_return(table)


def uniform_policy(env: Any) -> np.ndarray:
    """The uniform random policy over each state's legal actions, ``(S, A)``."""
    env = _env_of(env)
    legal = env.legal_actions().astype(np.float64)
    rows = legal.sum(axis=1, keepdims=True)
    # A state with no legal action (the mission's refused state) is never entered.
    return np.where(rows > 0, legal / np.maximum(rows, 1.0), 1.0 / env.num_actions)


def random_return(env: Any) -> float:
    """The exact expected return of the uniform random policy over the legal actions."""
    env = _env_of(env)
    return env.stochastic_policy_expected_return(uniform_policy(env))


def fly(env: Any, policy: Any, flights: int = 100, seed: int = 0) -> dict[str, np.ndarray]:
    """``flights`` flights of ``policy`` (deterministic or time-dependent; a stochastic one
    draws its actions from a generator seeded with ``seed``) on aru's evaluation stream of
    ``seed`` (flight ``i`` on seed ``seed + i``), in one native vector env: their returns,
    steps and whether each landed (ended terminated in a goal state)."""
    env = _env_of(env)
    kind, table = policy_table(env, policy)
    # The same scenario from its checked configuration (every key), observed by index.
    venv = UavVectorEnv(flights, env.scenario, env.config, "index")
    rng = np.random.default_rng(seed)
    states, info = venv.reset(seed=seed, options={"stream": "evaluation"})
    returns = np.zeros(flights)
    steps = np.zeros(flights, dtype=np.int64)
    landed = np.zeros(flights, dtype=bool)
    done = np.zeros(flights, dtype=bool)
    for t in range(env.max_steps + 1):
        if done.all():
            break
        if kind == "deterministic":
            a = table[states]
        elif kind == "time":
            a = table[min(t, env.max_steps - 1), states]
        else:
            p = table[states]
            a = (rng.random((flights, 1)) > np.cumsum(p, axis=1)).sum(axis=1)
            a = np.minimum(a, env.num_actions - 1)
        # A copy that has ended is reset by the next call (its action ignored).
        states, r, term, trunc, info = venv.step(a.astype(np.int64))
        live = ~done
        returns[live] += r[live]
        steps[live] += 1
        ended = live & (term | trunc)
        landed |= ended & term & np.array([env.is_goal(int(s)) for s in info["state"]])
        done |= ended
    return {"returns": returns, "steps": steps, "landed": landed}


def evaluate(
    target: Task | Any, policy: Any, *, flights: int = 100, seed: int = 0
) -> dict[str, Any]:
    """The protocol's numbers of ``policy`` on a task or an environment: ``expected_return``
    (exact), ``optimum`` (its value), ``optimum_kind``, ``stationary`` (whether a stationary
    policy attains the optimum), ``random_return`` (exact, uniform over the legal actions),
    ``gap`` (``optimum - expected_return``), ``normalised_score`` (``(R - R_rand) / (R* -
    R_rand)``: 1 at the optimum, 0 for the random policy), ``landing_rate`` and
    ``flown_returns`` / ``flown_mean`` of ``flights`` flights on the evaluation stream of
    ``seed`` (none with ``flights = 0``)."""
    env = _env_of(target)
    opt = env.optimum()
    r = expected_return(env, policy)
    r_rand = random_return(env)
    best = opt["value"]
    out: dict[str, Any] = {
        "expected_return": r,
        "optimum": best,
        "optimum_kind": opt["kind"],
        "stationary": opt.get("stationary"),
        "random_return": r_rand,
        "gap": best - r,
        "normalised_score": (r - r_rand) / (best - r_rand) if best != r_rand else float("nan"),
    }
    if flights > 0:
        f = fly(env, policy, flights, seed)
        out["landing_rate"] = float(f["landed"].mean())
        out["flown_returns"] = f["returns"].tolist()
        out["flown_mean"] = float(f["returns"].mean())
    return out


def iqm(values: Sequence[float]) -> float:
    """The interquartile mean: the mean of the middle half (25% trimmed each side, by
    position in the sorted sample, as Agarwal et al. 2021)."""
    x = np.sort(np.asarray(values, dtype=np.float64))
    n = len(x)
    if n == 0:
        return float("nan")
    lo, hi = int(np.floor(0.25 * n)), int(np.ceil(0.75 * n))
    return float(x[lo:hi].mean()) if hi > lo else float(x.mean())


def summarise(
    values: Sequence[float], *, seed: int = 0, resamples: int = 2000, level: float = 0.95
) -> dict[str, Any]:
    """A sample over training seeds: aru's ``spread`` (``n``, ``mean``, ``ci95`` the
    Student-t half-width, ``median``, ``q1``, ``q3``, ``min``, ``max``), ``iqm`` and its
    percentile-bootstrap interval ``iqm_low``, ``iqm_high`` (``resamples`` resamples drawn
    from ``numpy.random.default_rng(seed)``)."""
    x = [float(v) for v in values]
    out = dict(_aru.spread(x))
    out["iqm"] = iqm(x)
    if len(x) >= 2:
        rng = np.random.default_rng(seed)
        idx = rng.integers(0, len(x), size=(resamples, len(x)))
        arr = np.asarray(x)
        boots = np.array([iqm(arr[i]) for i in idx])
        a = (1.0 - level) / 2.0
        out["iqm_low"], out["iqm_high"] = (float(q) for q in np.quantile(boots, [a, 1.0 - a]))
    else:
        out["iqm_low"] = out["iqm_high"] = float("nan")
    return out


# ---- the command line ------------------------------------------------------------------


def _show(task_id: str) -> dict[str, Any]:
    t = task(task_id)
    env = t.make()
    opt = env.optimum()
    return {
        "task": t.id,
        "env_id": t.env_id,
        "observation": t.observation,
        "budget_steps": t.budget_steps,
        "states": env.num_states,
        "actions": env.num_actions,
        "max_steps": env.max_steps,
        "optimum": opt,
        "random_return": random_return(env),
        "config": t.config,
        "description": t.description,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m aru.bench {list, show, compare}``."""
    p = argparse.ArgumentParser(prog="python -m aru.bench", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="the tasks")
    s = sub.add_parser("show", help="a task's optimum, random return and frozen configuration")
    s.add_argument("tasks", nargs="+")
    c = sub.add_parser("compare", help="train agents on tasks at equal env-step budgets")
    from .agents import add_arguments

    add_arguments(c)
    m = sub.add_parser("merge", help="one table from several compare --out directories")
    m.add_argument("out")
    m.add_argument("dirs", nargs="+")
    args = p.parse_args(argv)
    if args.command == "merge":
        from pathlib import Path

        from .agents import merge, table

        print(table(merge(Path(args.out), [Path(d) for d in args.dirs])))
        return 0
    if args.command == "list":
        for t in TASKS.values():
            print(f"{t.id:12} {t.env_id:20} {t.observation:14} {t.budget_steps:>9,} steps  {t.description}")
        return 0
    if args.command == "show":
        print(json.dumps([_show(t) for t in args.tasks], indent=2))
        return 0
    from .agents import run_compare

    return run_compare(args)


if __name__ == "__main__":
    sys.exit(main())
