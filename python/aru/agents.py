"""The agents of ``python -m aru.bench compare``, trained at equal env-step budgets and
measured with :mod:`aru.bench`'s exact protocol.

* ``q-learning``: aru's tabular Q-learning (``aru.train``, the Rust learner) with the settings
  of ``configs/tuned.toml`` (alpha 0.5 decaying linearly to 0.01, epsilon 0.3 decaying linearly
  to 0, gamma 0.99), on the state index. Its budget is in episodes, so it runs the largest
  number of episodes whose total env steps fit in the budget (found by bisection; the steps
  used are reported).
* ``dqn``, ``ppo``: Stable-Baselines3 on the task's observation through :class:`aru.sb3.
  AruVecEnv`; ``maskable-ppo``: sb3-contrib's ``MaskablePPO`` with the env's action masks.
  Their settings are :data:`SETTINGS` (the tuning is stated there).
* ``random``: the uniform random policy over the legal actions (exact, no training).

Each run records the exact expected return of its greedy policy at a few points of training
(the learning curve, in env steps and wall-clock seconds) and at the end, the landing rate and
flown returns of ``--flights`` flights; a PPO or MaskablePPO run also the same numbers of the
policy it samples from (``"sampled"``: the network's action probabilities in every state). Everything is seeded: SB3 with ``seed``, the env copies
with ``seed + i``, aru's learner with ``rl.seed = seed``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import bench
from ._aru import train

__all__ = ["SETTINGS", "TUNE_GRID", "CHOSEN", "chosen_settings", "TABULAR", "AGENTS", "run_one", "run_compare", "add_arguments"]

#: aru's tuned tabular settings (configs/tuned.toml's [rl]).
TABULAR = {
    "rl.alpha": 0.5,
    "rl.alpha_schedule": "linear",
    "rl.alpha_final": 0.01,
    "rl.epsilon": 0.3,
    "rl.epsilon_schedule": "linear",
    "rl.epsilon_final": 0.0,
    "rl.decay_episodes": 0,
    "rl.gamma": 0.99,
    "rl.q_init": 0.0,
}

#: The deep agents' settings. DQN: 4 copies and one gradient step per vector step
#: (``train_freq=1``: one per 4 transitions; the old example's ``train_freq=4`` with 8 copies
#: was one per 32, which never landed, issue 25), a target update every 1,000 steps,
#: exploration over the first 30% of the budget, one-step targets. PPO: 8 copies, 256 steps
#: each per update, entropy 0.01. ``normalize_reward``: SB3's ``VecNormalize`` scales the
#: rewards (not the observations) by a running deviation of the discounted return. The
#: tuning search (``--tune``) is :data:`TUNE_GRID`.
SETTINGS: dict[str, dict[str, Any]] = {
    "dqn": {
        "n_envs": 4,
        "learning_rate": 1e-3,
        "buffer_size": 100_000,
        "learning_starts": 1_000,
        "batch_size": 64,
        "gamma": 0.99,
        "train_freq": 1,
        "gradient_steps": 1,
        "target_update_interval": 1_000,
        "exploration_fraction": 0.3,
        "exploration_final_eps": 0.02,
        "n_steps": 1,
        "net_arch": [64, 64],
        "normalize_reward": False,
    },
    "ppo": {
        "n_envs": 8,
        "learning_rate": 3e-4,
        "n_steps": 256,
        "batch_size": 256,
        "n_epochs": 10,
        "gamma": 0.99,
        "ent_coef": 0.01,
        "gae_lambda": 0.95,
        "net_arch": [64, 64],
        "normalize_reward": False,
    },
}
SETTINGS["maskable-ppo"] = dict(SETTINGS["ppo"])

#: The stated tuning search of ``--tune``: for each agent, the changes to :data:`SETTINGS`
#: tried (the first, no change, is the default), each trained on the tuning task
#: (``--tune-task``, default the first task) with the seeds ``--tune-seeds`` (default 0) and
#: the task's budget; the best (:func:`_tune`: the most seeds landing every flight, then the
#: median normalised score) is then used for every task and seed. One factor at a time from
#: the default, and for PPO the two that made seed 2 of grid20-v0 land, together:
#:
#: * DQN: a lower learning rate (the earlier search's choice), 10-step returns (``n_steps``:
#:   the landing's value reaches the start 10 times faster), SB3's running reward scale.
#:   ``train_freq=1`` is fixed: it is what made DQN land at all.
#: * PPO and MaskablePPO: the learning rate, the reward scale, a wider network (128-128).
TUNE_GRID: dict[str, list[dict[str, Any]]] = {
    "dqn": [
        {},
        {"learning_rate": 3e-4},
        {"n_steps": 10},
        {"normalize_reward": True},
    ],
    "ppo": [
        {},
        {"learning_rate": 1e-3},
        {"normalize_reward": True},
        {"net_arch": [128, 128]},
        {"normalize_reward": True, "net_arch": [128, 128]},
    ],
}
TUNE_GRID["maskable-ppo"] = list(TUNE_GRID["ppo"])

#: The changes to :data:`SETTINGS` the stated search chose (docs/benchmark.md, fourth run:
#: ``--tune`` on grid20-v0 over seeds 0-2, extended to 0-5 for PPO). The agents
#: run with these unless ``--tune`` searches again or ``--set`` changes them. SB3's reward
#: scale is what made DQN and PPO land on every seed; MaskablePPO's own search, on
#: mission-v0 (seed 0), chose it too (no setting landed there).
CHOSEN: dict[str, dict[str, Any]] = {
    "dqn": {"normalize_reward": True},
    "ppo": {"normalize_reward": True},
    "maskable-ppo": {"normalize_reward": True},
}


def chosen_settings(agent: str) -> dict[str, Any]:
    """:data:`SETTINGS` of ``agent`` with the search's :data:`CHOSEN` changes."""
    return {**SETTINGS[agent], **CHOSEN.get(agent, {})}


AGENTS = ("random", "q-learning", "dqn", "ppo", "maskable-ppo")


def _greedy(model: Any) -> Any:
    return lambda obs: model.predict(obs, deterministic=True)[0]


def _tabular(task: bench.Task, budget: int, seed: int) -> tuple[np.ndarray, int, float]:
    """The greedy state policy of aru's Q-learning after the largest number of episodes whose
    env steps fit in ``budget``, the steps used and the wall time of that run."""
    config = (task.config, TABULAR)
    env = task.make("index")

    def run(episodes: int) -> dict[str, Any]:
        return train(config, scenario=task.scenario, algo="q-learning", episodes=episodes, seed=seed)

    lo, hi = 0, max(1, budget // max(1, env.max_steps))
    best: dict[str, Any] | None = None
    # Grow hi until it overshoots, then bisect on the largest episodes within the budget.
    while True:
        r = run(hi)
        if r["steps_total"] > budget:
            break
        lo, best = hi, r
        if hi >= budget:  # every episode takes at least one step
            break
        hi *= 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        r = run(mid)
        if r["steps_total"] <= budget:
            lo, best = mid, r
        else:
            hi = mid
    if best is None:
        best = run(1)
    t0 = time.perf_counter()
    best = run(lo or 1)
    wall = time.perf_counter() - t0
    q = np.asarray(best["q"])
    # The greedy action over the legal ones (the learner's Q table ranges over them).
    legal = env.legal_actions().astype(bool)
    q = np.where(legal, q, -np.inf)
    return q.argmax(axis=1).astype(np.int64), int(best["steps_total"]), wall


def run_one(
    task: bench.Task,
    agent: str,
    seed: int,
    budget: int,
    *,
    flights: int = 100,
    curve_points: int = 5,
    settings: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One training run of ``agent`` on ``task`` with ``budget`` env steps: the protocol's
    numbers (:func:`aru.bench.evaluate`) with ``steps_used``, ``wall_s`` and ``curve`` (a
    list of ``[env_steps, wall_s, expected_return]``)."""
    env = task.make()
    curve: list[list[float]] = []
    if agent == "random":
        policy: Any = bench.uniform_policy(env)
        steps, wall = 0, 0.0
    elif agent == "q-learning":
        # Its curve: the same seed at a quarter, half and the whole budget (separate runs).
        for frac in (0.25, 0.5):
            pi, used, w = _tabular(task, int(budget * frac), seed)
            curve.append([used, w, bench.expected_return(task.make("index"), pi)])
        policy, steps, wall = _tabular(task, budget, seed)
        curve.append([steps, wall, bench.expected_return(task.make("index"), policy)])
        env = task.make("index")
    elif agent in ("dqn", "ppo", "maskable-ppo"):
        policy, steps, wall, curve, sampled = _deep(task, agent, seed, budget, curve_points, settings)
    else:
        raise ValueError(f"agent = {agent!r} is not one of: {', '.join(AGENTS)}")
    out = bench.evaluate(env, policy, flights=flights, seed=seed)
    if agent in ("ppo", "maskable-ppo") and sampled is not None:
        # PPO's objective is the return of its sampling policy: measured exactly beside the
        # greedy one (the table's), with its own flights.
        s = bench.evaluate(env, sampled, flights=flights, seed=seed)
        out["sampled"] = {k: s[k] for k in ("expected_return", "gap", "normalised_score", "landing_rate")}
    out.update({"task": task.id, "agent": agent, "seed": seed, "budget_steps": budget,
                "steps_used": steps, "wall_s": wall, "curve": curve})
    return out


def _deep(
    task: bench.Task,
    agent: str,
    seed: int,
    budget: int,
    curve_points: int,
    settings: dict[str, Any] | None,
) -> tuple[Any, int, float, list[list[float]], np.ndarray | None]:
    import torch
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import BaseCallback

    # One thread: small networks on a shared machine run several times faster than with
    # PyTorch's default of one per core (measured), and runs are reproducible.
    torch.set_num_threads(1)

    s = dict(chosen_settings(agent) if settings is None else settings)
    n_envs = s.pop("n_envs")
    net = s.pop("net_arch")
    venv = task.make_sb3(n_envs, seed)
    if agent == "dqn" and s.get("n_steps") == 1:
        # One-step targets: SB3's default, and the only kind before SB3 2.7 (the floor is 2.6).
        s.pop("n_steps")
    if s.pop("normalize_reward", False):
        # SB3's running scale of the discounted return (rewards only; the observations are
        # aru's features, already in [0, 1] or [-1, 1]).
        from stable_baselines3.common.vec_env import VecNormalize

        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=s["gamma"])
    env = task.make()
    every = max(1, budget // max(1, curve_points))
    curve: list[list[float]] = []
    t0 = time.perf_counter()

    class Curve(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next = every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                self.next += every
                # Wall time excludes the evaluation itself.
                w = time.perf_counter() - t0
                curve.append([self.num_timesteps, w, bench.expected_return(env, _greedy(self.model))])
            return True

    kw = {"policy_kwargs": {"net_arch": net}, "seed": seed, "device": "cpu", "verbose": 0}
    if agent == "dqn":
        model = DQN("MlpPolicy", venv, **s, **kw)
    elif agent == "ppo":
        model = PPO("MlpPolicy", venv, **s, **kw)
    else:
        from sb3_contrib import MaskablePPO

        model = MaskablePPO("MlpPolicy", venv, **s, **kw)
    model.learn(total_timesteps=budget, callback=Curve())
    wall = time.perf_counter() - t0
    sampled = _sampled_table(model, env, agent) if agent != "dqn" else None
    if agent == "maskable-ppo":
        masks = env.legal_actions().astype(bool)
        if env.observation.endswith("-time"):
            masks = np.tile(masks, (env.max_steps, 1))

        def policy(obs: Any) -> Any:
            return model.predict(obs, deterministic=True, action_masks=masks)[0]

        return bench.policy_table(env, policy)[1], int(model.num_timesteps), wall, curve, sampled
    return bench.policy_table(env, _greedy(model))[1], int(model.num_timesteps), wall, curve, sampled


def _sampled_table(model: Any, env: Any, agent: str) -> np.ndarray | None:
    """The policy PPO optimises and samples from while it trains: its action probabilities in
    every state, ``(S, A)`` (masked for MaskablePPO), or ``None`` for the time-aware
    observations (the protocol has no stochastic time-dependent policies)."""
    import torch

    u = env.unwrapped
    if u.observation.endswith("-time"):
        return None
    obs, _ = bench._observations(u)
    with torch.no_grad():
        t = torch.as_tensor(np.asarray(obs))
        if agent == "maskable-ppo":
            d = model.policy.get_distribution(t, action_masks=u.legal_actions().astype(bool))
        else:
            d = model.policy.get_distribution(t)
        p = d.distribution.probs.numpy().astype(np.float64)
    return p / p.sum(axis=1, keepdims=True)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--tasks", default="grid10-v0,grid20-v0", help="comma-separated task ids")
    p.add_argument("--agents", default="random,q-learning,dqn,ppo", help=f"comma-separated, of: {', '.join(AGENTS)}")
    p.add_argument("--seeds", type=int, default=3, help="training seeds 0 .. N-1")
    p.add_argument("--seed-list", default="", help="comma-separated training seeds (overrides --seeds)")
    p.add_argument("--set", action="append", default=[], metavar="AGENT.KEY=VALUE",
                   help="change one of aru.agents.SETTINGS (a JSON value), e.g. dqn.exploration_fraction=0.6")
    p.add_argument("--budget-scale", type=float, default=1.0, help="times each task's env-step budget")
    p.add_argument("--budget", type=int, default=0, help="env-step budget for every task (overrides the scale)")
    p.add_argument("--flights", type=int, default=100)
    p.add_argument("--curve-points", type=int, default=5)
    p.add_argument("--tune", nargs="?", const="all", default="",
                   help="the stated search first (aru.agents.TUNE_GRID), for every deep agent or a comma-separated list")
    p.add_argument("--tune-task", default="", help="the task the search trains on (default: the first task)")
    p.add_argument("--tune-seeds", default="0", help="comma-separated seeds each setting of the search trains on")
    p.add_argument("--out", default="", help="directory for results.json and results.md")


def _tune(task: bench.Task, agent: str, budget: int, flights: int,
          seeds: list[int] | None = None) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The best of :data:`TUNE_GRID`'s settings for ``agent`` on ``task``, each trained on
    ``seeds`` (default seed 0), and every trial's run (each with its ``change``). Best: the
    most seeds whose greedy policy lands every flight, then the highest median normalised
    score (a setting that lands on every seed beats one that is closer on some and never
    lands on others); ties keep the earlier setting."""
    seeds = seeds or [0]
    best, best_score = SETTINGS[agent], (-1, -np.inf)
    trials: list[dict[str, Any]] = []
    for change in TUNE_GRID[agent]:
        s = {**SETTINGS[agent], **change}
        rs = []
        for seed in seeds:
            r = run_one(task, agent, seed, budget, flights=flights, curve_points=5, settings=s)
            r["change"] = change
            trials.append(r)
            rs.append(r)
            print(f"tune {agent} on {task.id} {change or 'default'} seed {seed}: normalised score "
                  f"{r['normalised_score']:.4f}, landed {r.get('landing_rate', float('nan')):.0%}, "
                  f"{r['wall_s']:.1f} s", flush=True)
        score = (sum(1 for r in rs if r.get("landing_rate") == 1.0),
                 float(np.median([r["normalised_score"] for r in rs])))
        if score > best_score:
            best, best_score = s, score
    return best, trials


def table(runs: list[dict[str, Any]]) -> str:
    """The results as a Markdown table, one row per task and agent over seeds."""
    lines = [
        "| task | agent | seeds | env steps (budget) | normalised score: median, IQM [95% bootstrap] | gap: median (IQM) | landing rate | seeds landing every flight | sampled policy: normalised median, landing rate | wall s (mean) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    keys = sorted({(r["task"], r["agent"]) for r in runs}, key=lambda k: (k[0], bench_order(k[1])))
    for t, a in keys:
        rs = [r for r in runs if r["task"] == t and r["agent"] == a]
        sc = bench.summarise([r["normalised_score"] for r in rs])
        gap = bench.summarise([r["gap"] for r in rs])
        land = np.mean([r.get("landing_rate", np.nan) for r in rs])
        steps = int(np.mean([r["steps_used"] for r in rs]))
        every = sum(1 for r in rs if r.get("landing_rate") == 1.0)
        ss = [r["sampled"] for r in rs if "sampled" in r]
        sampled = (f"{np.median([x['normalised_score'] for x in ss]):.4f}, "
                   f"{np.mean([x['landing_rate'] for x in ss]):.0%}") if ss else "-"
        lines.append(
            f"| {t} | {a} | {len(rs)} | {steps:,} ({rs[0]['budget_steps']:,}) | "
            f"{sc['median']:.4f}, {sc['iqm']:.4f} [{sc['iqm_low']:.4f}, {sc['iqm_high']:.4f}] | "
            f"{gap['median']:.4f} ({gap['iqm']:.4f}) | {land:.0%} | {every}/{len(rs)} | {sampled} | "
            f"{np.mean([r['wall_s'] for r in rs]):.1f} |"
        )
    return "\n".join(lines) + "\n"


COLOURS = {"random": "#888888", "q-learning": "#1f77b4", "dqn": "#d62728", "ppo": "#2ca02c",
           "maskable-ppo": "#9467bd"}


def curves_svg(runs: list[dict[str, Any]], task_id: str, x: str = "steps") -> str:
    """The learning curves of a task as an SVG: the normalised score of the exact expected
    return of each run's greedy policy against env steps (``x="steps"``) or wall seconds
    (``"wall"``), one line per run, coloured by agent."""
    rs = [r for r in runs if r["task"] == task_id and r["curve"]]
    w, h, left, bottom, top, right = 640, 400, 60, 50, 30, 130
    col = 0 if x == "steps" else 1
    xmax = max((c[col] for r in rs for c in r["curve"]), default=1.0) or 1.0
    ymin = min([0.0] + [(c[2] - r["random_return"]) / (r["optimum"] - r["random_return"])
                        for r in rs for c in r["curve"]])
    ymin = max(ymin, -1.0)

    def px(v: float) -> float:
        return left + (w - left - right) * v / xmax

    def py(v: float) -> float:
        v = max(v, ymin)
        return top + (h - top - bottom) * (1.0 - (v - ymin) / (1.0 - ymin))

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="18" text-anchor="middle">{task_id}: normalised score of the greedy policy (exact)</text>',
           f'<line x1="{left}" y1="{h - bottom}" x2="{w - right}" y2="{h - bottom}" stroke="black"/>',
           f'<line x1="{left}" y1="{top}" x2="{left}" y2="{h - bottom}" stroke="black"/>']
    for v in (ymin, 0.0, 0.5, 1.0):
        out.append(f'<text x="{left - 6}" y="{py(v) + 4:.1f}" text-anchor="end">{v:.2f}</text>')
        out.append(f'<line x1="{left}" y1="{py(v):.1f}" x2="{w - right}" y2="{py(v):.1f}" stroke="#dddddd"/>')
    for k in range(5):
        v = xmax * k / 4
        label = f"{v:,.0f}" if x == "steps" else f"{v:.0f}"
        out.append(f'<text x="{px(v):.1f}" y="{h - bottom + 16}" text-anchor="middle">{label}</text>')
    out.append(f'<text x="{(left + w - right) / 2}" y="{h - 12}" text-anchor="middle">'
               f'{"env steps" if x == "steps" else "wall seconds (training, loaded machine)"}</text>')
    for r in rs:
        pts = " ".join(
            f"{px(c[col]):.1f},{py((c[2] - r['random_return']) / (r['optimum'] - r['random_return'])):.1f}"
            for c in r["curve"])
        out.append(f'<polyline points="{pts}" fill="none" stroke="{COLOURS.get(r["agent"], "black")}" stroke-width="1.5"/>')
    for k, a in enumerate(sorted({r["agent"] for r in rs}, key=bench_order)):
        y = top + 20 * k + 10
        out.append(f'<line x1="{w - right + 10}" y1="{y}" x2="{w - right + 30}" y2="{y}" stroke="{COLOURS.get(a, "black")}" stroke-width="2"/>')
        out.append(f'<text x="{w - right + 35}" y="{y + 4}">{a}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def write_outputs(out: Path, runs: list[dict[str, Any]], tuned: dict[str, Any],
                  trials: list[dict[str, Any]] | None = None) -> None:
    """``results.json`` (with the tuning ``trials``), ``results.md`` and the curves
    ``TASK-steps.svg`` / ``TASK-wall.svg``."""
    (out / "results.json").write_text(json.dumps(
        {"runs": runs, "settings": SETTINGS, "tuned": tuned, "tune_grid": TUNE_GRID,
         "tune_trials": trials or [], "tabular": TABULAR}, indent=1))
    (out / "results.md").write_text(table(runs))
    for t in sorted({r["task"] for r in runs}):
        for x in ("steps", "wall"):
            (out / f"{t}-{x}.svg").write_text(curves_svg(runs, t, x))


def bench_order(agent: str) -> int:
    return AGENTS.index(agent) if agent in AGENTS else len(AGENTS)


def merge(out: Path, dirs: list[Path]) -> list[dict[str, Any]]:
    """Writes the runs of several ``compare --out`` directories (their ``results.json``) as one
    table into ``out``; the settings and tuning trials are kept per source directory."""
    runs: list[dict[str, Any]] = []
    sources: dict[str, Any] = {}
    for d in dirs:
        r = json.loads((d / "results.json").read_text())
        runs.extend(r["runs"])
        sources[str(d)] = {k: r.get(k) for k in ("tuned", "tune_trials", "settings")}
    out.mkdir(parents=True, exist_ok=True)
    write_outputs(out, runs, {str(d): sources[str(d)]["tuned"] for d in dirs},
                  [t for s in sources.values() for t in (s["tune_trials"] or [])])
    return runs


def _seeds(flag: str, text: str) -> list[int]:
    """A comma-separated list of seeds (integers >= 0), or a one-line error naming ``flag``."""
    try:
        seeds = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SystemExit(f"error: {flag} {text!r}: expected comma-separated integers >= 0, e.g. 0,1,2") from None
    if any(x < 0 for x in seeds):
        raise SystemExit(f"error: {flag} {text!r}: seeds must be >= 0")
    return seeds


def run_compare(args: argparse.Namespace) -> int:
    tasks = [bench.task(t) for t in args.tasks.split(",") if t]
    agents = [a for a in args.agents.split(",") if a]
    for a in agents:
        if a not in AGENTS:
            raise SystemExit(f"error: agent {a!r} is not one of: {', '.join(AGENTS)}")
    tune = [a for a in agents if a in TUNE_GRID] if args.tune == "all" else [a for a in args.tune.split(",") if a]
    for a in tune:
        if a not in TUNE_GRID:
            raise SystemExit(f"error: --tune agent {a!r} is not one of: {', '.join(TUNE_GRID)}")
    seeds = _seeds("--seed-list", args.seed_list) if args.seed_list else list(range(args.seeds))
    tune_seeds = _seeds("--tune-seeds", args.tune_seeds) or [0]
    out = Path(args.out) if args.out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    # Without --tune or --set, an agent runs with the recorded search's choice.
    tuned: dict[str, Any] = {a: chosen_settings(a) for a in agents if a in SETTINGS}
    for item in args.set:
        key, _, value = item.partition("=")
        a, _, k = key.partition(".")
        if a not in SETTINGS or k not in SETTINGS[a] or not value:
            raise SystemExit(f"error: --set {item!r}: expected AGENT.KEY=VALUE with AGENT.KEY one of "
                             f"{', '.join(f'{x}.{y}' for x in SETTINGS for y in SETTINGS[x])}")
        tuned[a] = {**tuned.get(a, chosen_settings(a)), k: json.loads(value)}
    trials: list[dict[str, Any]] = []
    runs: list[dict[str, Any]] = []
    # The search first, on its task, with that task's budget.
    if tune and tasks:
        tt = bench.task(args.tune_task) if args.tune_task else tasks[0]
        tbudget = args.budget or max(1, int(tt.budget_steps * args.budget_scale))
        for a in tune:
            tuned[a], ts = _tune(tt, a, tbudget, args.flights, tune_seeds)
            trials.extend(ts)
            if out:
                write_outputs(out, runs, tuned, trials)
    for t in tasks:
        budget = args.budget or max(1, int(t.budget_steps * args.budget_scale))
        for a in agents:
            for seed in seeds:
                # Seed 0 of the tuning task with the chosen setting was a trial: reuse it (runs
                # are deterministic; that seed is the one the setting was selected on).
                same = [r for r in trials if r["task"] == t.id and r["agent"] == a and r["seed"] == seed
                        and r["budget_steps"] == budget and {**SETTINGS[a], **r["change"]} == tuned.get(a)]
                if same:
                    r = {k: v for k, v in same[0].items() if k != "change"}
                    r["tuning_trial"] = True
                else:
                    r = run_one(t, a, seed, budget, flights=args.flights,
                                curve_points=args.curve_points, settings=tuned.get(a))
                runs.append(r)
                sampled = (f" (sampled policy: gap {r['sampled']['gap']:.4f}, landed "
                           f"{r['sampled']['landing_rate']:.0%})") if "sampled" in r else ""
                print(f"{t.id} {a} seed {seed}: gap {r['gap']:.4f}, normalised {r['normalised_score']:.4f}, "
                      f"landed {r.get('landing_rate', float('nan')):.0%}{sampled}, {r['steps_used']} steps, "
                      f"{r['wall_s']:.1f} s", flush=True)
                if out:
                    write_outputs(out, runs, tuned, trials)
    print()
    print(table(runs))
    return 0
