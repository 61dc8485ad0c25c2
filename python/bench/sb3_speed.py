"""Speed of aru's Stable-Baselines3 adapter and native vector env (BENCHMARKS.md, "Python at
native speed"): env-steps per second at N copies, random actions drawn beforehand.

    python python/bench/sb3_speed.py [--seconds 2] [--envs 1024] [--cells 10] [--metric access-pl]
        [--native-only] [--threads]

Measures, in one process pinned to one core unless --threads: ``aru.sb3.AruVecEnv`` with
``infos="ended"`` (default) and ``"all"``, SB3's ``DummyVecEnv`` over N ``UavEnv`` (N = 64:
it is linear in N), and the native ``UavVectorEnv``. Rates are per second of the thread's CPU
time (``time.thread_time``: waiting for the core on a loaded machine is not counted); with
``--threads`` (the native env steps N >= 512 copies in chunks on rayon's threads) per second
of wall time, which counts every thread."""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import aru
from aru.sb3 import AruVecEnv


CLOCK = time.thread_time


def rate(step, n: int, seconds: float, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    batches = [rng.integers(0, 4, size=n, dtype=np.int64) for _ in range(32)]
    calls = 0
    c0, w0 = CLOCK(), time.perf_counter()
    while time.perf_counter() - w0 < seconds:
        for a in batches:
            step(a)
        calls += len(batches)
    return calls * n / (CLOCK() - c0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--envs", type=int, default=1024)
    p.add_argument("--cells", type=int, default=10)
    p.add_argument("--threads", action="store_true", help="do not pin to one core")
    p.add_argument("--metric", default="", help="grid.metric (default: the configuration's)")
    p.add_argument("--native-only", action="store_true", help="only the native UavVectorEnv")
    args = p.parse_args()
    global CLOCK
    # With threads the work is on rayon's threads too: only wall time counts all of it.
    CLOCK = time.perf_counter if args.threads else time.thread_time
    if not args.threads and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    config = {"grid.cells_x": args.cells, "grid.cells_y": args.cells}
    if args.metric:
        config["grid.metric"] = args.metric
    n, s = args.envs, args.seconds
    rows = []
    for infos in () if args.native_only else ("ended", "all"):
        v = AruVecEnv(n, config=config, observation="features", seed=0, infos=infos)
        v.reset()
        rows.append((f"AruVecEnv(infos={infos!r}), features", n, rate(v.step, n, s)))
    if not args.native_only:
        from stable_baselines3.common.vec_env import DummyVecEnv

        m = 64
        d = DummyVecEnv([lambda: aru.UavEnv(config=config, observation="features") for _ in range(m)])
        d.seed(0)
        d.reset()
        rows.append(("DummyVecEnv over UavEnv, features", m, rate(d.step, m, s)))
    for obs in ("index", "features"):
        u = aru.UavVectorEnv(n, config=config, observation=obs)
        u.reset(seed=0)
        rows.append((f"UavVectorEnv, {obs}", n, rate(u.step, n, s)))
    metric = aru.UavEnv(config=config).unwrapped.config["grid"]["metric"]
    print(f"aru {aru.__version__}, {args.cells} x {args.cells} grid, grid.metric = {metric!r}, "
          f"{'all cores' if args.threads else 'one core'}, {s:g} s each, {'wall' if args.threads else 'CPU'} time, "
          f"load average {os.getloadavg()[0]:.1f}\n")
    print("| vector env | N | M env-steps/s | ns per env-step |")
    print("|---|---|---|---|")
    for name, k, r in rows:
        print(f"| {name} | {k} | {r / 1e6:.3f} | {1e9 / r:.0f} |")


if __name__ == "__main__":
    main()
