"""The pure-Python baseline of the benchmark is the same environment: fed the same uniforms, it
returns the native environment's states, rewards and flags (exact formula on both sides)."""

from __future__ import annotations

import numpy as np
import pytest

import aru
from pure_env import PureGridEnv


@pytest.mark.parametrize("rule", ["markov", "paper"])
@pytest.mark.parametrize("cells", [5, 8])
def test_pure_python_grid_equals_the_native_grid(rule, cells):
    # The pure-Python baseline writes out the paper's reward (the sigmoid of the access path
    # loss over min-max), with no crash at the step limit.
    config = {"grid.cells_x": cells, "grid.cells_y": cells, "grid.path_loss_table": False,
              "grid.reward_rule": rule, "grid.landing_bonus": 0.5, "grid.max_steps": 30,
              "grid.metric": "access-pl", "grid.reward": "sigmoid", "grid.crash_penalty": 0.0}
    native = aru.UavEnv(config=config)
    feeder = aru.UavEnv(config=config)  # a twin whose stream supplies the same uniforms
    pure = PureGridEnv(native.grid_parameters(), draw=feeder.aru_rng.random)
    rng = np.random.default_rng(3)
    native.reset(seed=8)
    feeder.reset(seed=8)
    pure.reset()
    exact = 0
    for t in range(400):
        a = int(rng.integers(4))
        o1, r1, te1, tr1, i1 = native.step(a)
        o2, r2, te2, tr2, i2 = pure.step(a)
        assert (o1, te1, tr1) == (o2, te2, tr2)
        assert r1 == pytest.approx(r2, abs=1e-12, rel=0)
        assert i1["link_metric"] == pytest.approx(i2["link_metric"], abs=1e-9, rel=0)
        exact += r1 == r2
        if te1 or tr1:
            native.reset()
            feeder.reset()
            pure.reset()
    assert exact > 0


def test_grid_parameters_refuses_what_it_does_not_describe():
    with pytest.raises(ValueError, match="grid"):
        aru.UavEnv(scenario="updown").grid_parameters()
    with pytest.raises(ValueError, match="access-pl"):
        aru.UavEnv(config={"grid.metric": "sinr"}).grid_parameters()
