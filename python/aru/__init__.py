"""aru for Python: the aerial radio unit's trajectory environments behind Gymnasium's API.

Importing ``aru`` registers three Gymnasium environments:

* ``aru/UavGrid-v0``: scenario 1, the gridworld from take-off A to landing B;
* ``aru/UavUpDown-v0``: scenario 2, the up/down MDP;
* ``aru/UavMission-v0``: scenario 3, the mission, a flight with a budget of moves over ground
  users back to a landing cell, its illegal moves masked (``info["action_mask"]``,
  ``env.action_masks()``); ``config="examples/scenes/bayerlein2018.toml"`` is Bayerlein et
  al. 2018.

Each takes one configuration keyword, ``config=``, read exactly as the ``aru`` command line reads
``--config FILE`` and ``--set key=value``: a TOML path, a dict of dotted keys such as
``{"grid.cells_x": 20}``, or ``(path, dict)``. A refused configuration raises
:class:`ConfigError` (a ``ValueError``) with aru's message.

``gymnasium.make_vec(id, num_envs, vectorization_mode="vector_entry_point")`` returns the
native vector env :class:`UavVectorEnv`; :mod:`aru.sb3` adapts it to Stable-Baselines3.
:func:`train` runs ``aru train`` (one seed) and returns its numbers. :mod:`aru.bench` is the
benchmark protocol (frozen tasks, exact returns of any policy, normalised scores;
``python -m aru.bench``), :mod:`aru.agents` the agents it compares.
"""

from __future__ import annotations

from . import _aru
from ._aru import ConfigError, config_toml, default_config_toml, parse_set, train
from .envs import UavEnv
from .vector import UavVectorEnv

__version__: str = _aru.__version__

__all__ = [
    "ConfigError",
    "UavEnv",
    "UavVectorEnv",
    "config_toml",
    "default_config_toml",
    "parse_set",
    "train",
    "ENV_IDS",
    "register_envs",
]

#: The registered environment ids and their scenarios.
ENV_IDS: dict[str, str] = {
    "aru/UavGrid-v0": "grid",
    "aru/UavUpDown-v0": "updown",
    "aru/UavMission-v0": "mission",
}


def register_envs() -> None:
    """Registers every id of :data:`ENV_IDS` with Gymnasium (done on import; calling it again
    does nothing)."""
    from gymnasium.envs.registration import register, registry

    for env_id, scenario in ENV_IDS.items():
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="aru.envs:UavEnv",
            vector_entry_point="aru.vector:UavVectorEnv",
            # aru truncates at its own step limit (grid.max_steps), as `aru train` does; the
            # mission ends at its budget (mission.budget_moves). The limit depends on the
            # configuration, so the registry holds None; the environment's spec holds the
            # limit, and gym.make(..., max_episode_steps=K) sets it (aru.envs.UavEnv.spec).
            max_episode_steps=None,
            nondeterministic=False,
            kwargs={"scenario": scenario},
        )


register_envs()
