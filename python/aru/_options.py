"""What ``reset(seed=, options=)`` means, for every environment class of the package
(:class:`aru.UavEnv`, :class:`aru.UavVectorEnv`, :class:`aru.sb3.AruVecEnv`), checked in one
place with one set of messages:

* ``options["stream"]``: ``"learning"`` (the default: the stream ``aru train --seed S`` learns
  on) or ``"evaluation"`` (the stream of its greedy flight, ``aru eval --seed S``);
* ``options["reset_mask"]`` (vector envs): a numpy bool array of N, at least one true;
* an int seed ``S`` of a vector env gives copy ``i`` the seed ``S + i`` (as Gymnasium's
  ``SyncVectorEnv`` and SB3's ``VecEnv.seed`` do); a list gives one seed (or ``None``) per copy;
* a single environment that has never been seeded and is given no seed is seeded with
  Gymnasium's own entropy seed ``np_random_seed`` (so ``reset(seed=env.np_random_seed)``
  replays it); a vector env's copy ``i`` with ``np_random_seed + i``; SB3's adapter, which has
  no such seed, draws 64 bits from an entropy source.

Seeds are non-negative ints of any size (Gymnasium's entropy seeds have 128 bits); the native
module folds one of 2**64 or more to 64 bits (``aru_experiment::rng::fold_seed``) and checks
the sign, naming the copy.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = [
    "STREAMS",
    "SINGLE_OPTIONS",
    "VECTOR_OPTIONS",
    "check_options",
    "stream_of",
    "reset_mask",
    "vector_seeds",
    "entropy_seed",
    "seed_one",
    "seed_copies",
]

#: aru's streams a seed can select.
STREAMS = ("learning", "evaluation")

#: The keys ``reset(options=...)`` reads on a single environment.
SINGLE_OPTIONS = ("stream",)

#: The keys ``reset(options=...)`` reads on a vector environment.
VECTOR_OPTIONS = ("reset_mask", "stream")


def check_options(options: dict[str, Any] | None, allowed: Sequence[str]) -> dict[str, Any]:
    """``options`` (``{}`` for ``None``), refused if it holds a key outside ``allowed``."""
    if not options:
        return {}
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(f"reset options {unknown} are not known; allowed keys: {list(allowed)}")
    return options


def stream_of(options: dict[str, Any], *, seed: Any = None, needs_seed: bool = False) -> str:
    """The stream ``options`` selects (``"learning"`` without one). With ``needs_seed``, a
    stream given without a seed is refused (a single environment's stream is the stream of the
    seed it is reset with)."""
    stream = options.get("stream", "learning")
    if stream not in STREAMS:
        raise ValueError(
            f"options['stream'] = {stream!r} is not one of: {', '.join(map(repr, STREAMS))}"
        )
    if needs_seed and "stream" in options and seed is None:
        raise ValueError("options['stream'] selects the stream of a seed: pass seed= with it")
    return stream


def reset_mask(options: dict[str, Any], n: int) -> np.ndarray | None:
    """``options["reset_mask"]``, checked: a numpy bool array of shape ``(n,)`` with at least
    one True; ``None`` without one."""
    if "reset_mask" not in options:
        return None
    mask = options["reset_mask"]
    if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
        raise ValueError(f"options['reset_mask'] must be a numpy bool array of shape ({n},)")
    if not mask.any():
        raise ValueError("options['reset_mask'] must hold at least one True")
    return mask


def vector_seeds(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """One seed (or ``None``) per copy: ``seed + i`` for an int, the list itself for a list of
    ``n``, ``None`` everywhere for ``None``."""
    if isinstance(seed, (list, tuple)):
        if len(seed) != n:
            raise ValueError(
                f"seed has {len(seed)} entries; expected num_envs = {n} (or one int)"
            )
        return list(seed)
    return [None] * n if seed is None else [seed + i for i in range(n)]


def entropy_seed(rng: np.random.Generator) -> int:
    """A 64-bit seed for aru's stream drawn from ``rng`` (Gymnasium's ``np_random``)."""
    return int(rng.integers(0, 2**64, dtype=np.uint64))


def seed_copies(
    core: Any,
    seeds: Iterable[int | None],
    streams: Iterable[str],
    entropy: np.random.Generator,
    mask: np.ndarray | None = None,
    entropy_seed_value: int | None = None,
) -> None:
    """Seeds copy ``i`` of a native vector env ``core`` with ``seeds[i]`` on ``streams[i]``;
    if it has no seed and was never seeded, with ``entropy_seed_value + i`` (the vector env's
    ``np_random_seed``) or, without one, a draw from ``entropy``; copies outside ``mask`` are
    left alone."""
    for i, (s, stream) in enumerate(zip(seeds, streams)):
        if mask is not None and not mask[i]:
            continue
        if s is not None:
            core.seed(i, s, stream)
        elif not core.seeded(i):
            if entropy_seed_value is not None and int(entropy_seed_value) >= 0:
                core.seed(i, int(entropy_seed_value) + i, stream)
            else:
                core.seed(i, entropy_seed(entropy), stream)


def seed_one(
    core: Any,
    seed: int | None,
    stream: str,
    entropy: np.random.Generator,
    entropy_seed_value: int | None = None,
) -> None:
    """Seeds a native single env ``core`` with ``seed`` on ``stream``; if it has no seed and
    was never seeded, with ``entropy_seed_value`` (Gymnasium's ``np_random_seed``, so that
    ``reset(seed=env.np_random_seed)`` replays the episode) or, without one, a draw from
    ``entropy`` (a reset without a seed continues the stream)."""
    if seed is not None:
        core.seed(seed, stream)
    elif not core.seeded:
        if entropy_seed_value is not None and int(entropy_seed_value) >= 0:
            core.seed(int(entropy_seed_value), stream)
        else:
            core.seed(entropy_seed(entropy), stream)
