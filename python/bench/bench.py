"""Speed of aru's Python environments, measured side by side in one run (BENCHMARKS.md).

    python python/bench/bench.py [--seconds 2] [--cells 5] [--json out.json]

1. Single environment: ``step()`` calls per second from Python, aru's ``UavEnv`` against
   :class:`pure_env.PureGridEnv`, the same gridworld written in plain Python (the
   ``grid_parameters()`` of the same configuration), each bare and behind ``gymnasium.make``'s
   wrappers.
2. Vector environments: env-steps per second at N = 1, 64, 1024, aru's native ``UavVectorEnv``
   against Gymnasium's ``SyncVectorEnv`` over N ``UavEnv``.

Actions are uniformly random, drawn beforehand; episodes end and restart as they come (at B or
at the step limit). The process is pinned to one core. Rates are per second of the thread's CPU
time (``time.thread_time``), which does not count the time spent waiting for the core on a
loaded machine; ``--clock wall`` measures wall time instead.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import aru  # noqa: E402
from pure_env import PureGridEnv  # noqa: E402


CLOCK = time.thread_time


def time_single(env: gym.Env, seconds: float, seed: int = 0) -> float:
    """step() calls per second (resets not counted)."""
    actions = np.random.default_rng(seed).integers(0, 4, size=1 << 16).tolist()
    env.reset(seed=seed)
    step, reset = env.step, env.reset
    k, n = 0, len(actions)
    steps = 0
    t_steps = 0.0
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        t0 = CLOCK()
        for _ in range(2000):
            _, _, term, trunc, _ = step(actions[k])
            k = (k + 1) % n
            if term or trunc:
                t_steps += CLOCK() - t0
                reset()
                t0 = CLOCK()
        t_steps += CLOCK() - t0
        steps += 2000
    return steps / t_steps


def time_vector(envs, n: int, seconds: float, seed: int = 0) -> float:
    """env-steps per second (N per call)."""
    rng = np.random.default_rng(seed)
    batches = [rng.integers(0, 4, size=n, dtype=np.int64) for _ in range(64)]
    envs.reset(seed=seed)
    calls = 0
    t0 = CLOCK()
    end = time.perf_counter() + seconds
    while True:
        for a in batches:
            envs.step(a)
        calls += len(batches)
        if time.perf_counter() >= end:
            break
    return calls * n / (CLOCK() - t0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seconds", type=float, default=2.0, help="per measurement")
    p.add_argument("--cells", type=int, default=5, help="grid cells per side")
    p.add_argument("--json", type=Path, help="also write the numbers here")
    p.add_argument("--clock", choices=["cpu", "wall"], default="cpu",
                   help="thread CPU time (default) or wall time")
    args = p.parse_args()
    global CLOCK
    CLOCK = time.thread_time if args.clock == "cpu" else time.perf_counter
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    config = {"grid.cells_x": args.cells, "grid.cells_y": args.cells}
    s = args.seconds

    native = aru.UavEnv(config=config)
    params = native.grid_parameters()
    single = {
        "aru UavEnv (bare)": time_single(native, s),
        "pure Python (bare)": time_single(PureGridEnv(params), s),
        "aru UavEnv via gymnasium.make": time_single(gym.make("aru/UavGrid-v0", config=config), s),
        "pure Python via gymnasium.make-style wrappers": time_single(
            gym.wrappers.OrderEnforcing(gym.wrappers.PassiveEnvChecker(PureGridEnv(params))), s
        ),
    }
    vector = []
    for n in (1, 64, 1024):
        nat = gym.make_vec("aru/UavGrid-v0", num_envs=n, vectorization_mode="vector_entry_point", config=config)
        sync = gym.make_vec("aru/UavGrid-v0", num_envs=n, vectorization_mode="sync", config=config)
        a = time_vector(nat, n, s)
        b = time_vector(sync, n, s)
        vector.append({"num_envs": n, "native_env_steps_per_s": a, "sync_env_steps_per_s": b, "ratio": a / b})

    print(f"aru {aru.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}, "
          f"Python {platform.python_version()}, {args.cells} x {args.cells} grid, one core, "
          f"{s:g} s per measurement, {args.clock} time, load average "
          f"{os.getloadavg()[0]:.1f}\n")
    print("| single environment | step() calls/s | ns per call |")
    print("|---|---|---|")
    for name, v in single.items():
        print(f"| {name} | {v / 1e6:.3f} M | {1e9 / v:.0f} |")
    bare = single["aru UavEnv (bare)"] / single["pure Python (bare)"]
    wrapped = single["aru UavEnv via gymnasium.make"] / single["pure Python via gymnasium.make-style wrappers"]
    print(f"\naru / pure Python: {bare:.1f}x bare, {wrapped:.1f}x behind the wrappers\n")
    print("| N | native UavVectorEnv env-steps/s | SyncVectorEnv env-steps/s | native / Sync |")
    print("|---|---|---|---|")
    for r in vector:
        print(f"| {r['num_envs']} | {r['native_env_steps_per_s'] / 1e6:.2f} M | "
              f"{r['sync_env_steps_per_s'] / 1e6:.3f} M | {r['ratio']:.0f}x |")
    if args.json:
        args.json.write_text(json.dumps({"single": single, "vector": vector}, indent=2))


if __name__ == "__main__":
    main()
