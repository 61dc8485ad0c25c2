"""`grid.hover_action` (issue 25, deliverable 3): an explicit hover action, so that masking the
bumps keeps hovering. Off by default (the paper's action set and every frozen task unchanged);
on, the mask offers hover in every state and masks only the moves that would bump, the known
model's hover is the bump's stay, the optimum never falls, and MaskablePPO's masked policy can
choose hover but not a bump."""

from __future__ import annotations

import numpy as np
import pytest

import aru
from conftest import SMALL_GRID

HOVER = {**SMALL_GRID, "grid.hover_action": True}
# Hovering at a good cell pays (test_time_and_masks.TIMED's reward), no crash.
PAYS = {**HOVER, "grid.energy_weight": 0.0, "grid.link_weight": 1.0, "grid.crash_penalty": 0.0,
        "grid.max_steps": 12}


def test_off_by_default_every_action_legal():
    env = aru.UavEnv(config=SMALL_GRID)
    assert env.num_actions == 4 and env.action_names == ["north", "south", "east", "west"]
    assert env.legal_actions().all()


def test_hover_is_legal_everywhere_and_only_bumps_are_masked():
    env = aru.UavEnv(config=HOVER)
    assert env.num_actions == 5 and env.action_names[-1] == "hover"
    legal = env.legal_actions()
    assert legal.dtype == np.int8 and legal.shape == (env.num_states, 5)
    k = env.known_model()
    nxt = {(int(s), int(a)): int(t) for s, a, t in zip(k["state"], k["action"], k["next_state"])}
    checked = 0
    for (s, a), t in nxt.items():
        if a == 4:
            assert t == s and legal[s, 4] == 1
        else:
            assert legal[s, a] == (t != s), (s, a)
        checked += 1
    assert checked == 5 * (env.num_states - 1)  # every state but B
    # A = (0, 0): south and west bump, so they are masked; north, east and hover are legal.
    _, info = env.reset(seed=0)
    assert info["action_mask"].tolist() == [1, 0, 1, 0, 1]
    assert env.action_masks().tolist() == [1, 0, 1, 0, 1]
    with pytest.raises(ValueError):
        env.step(1)
    obs, _, term, trunc, info = env.step(4)
    assert obs == 0 and not (term or trunc) and info["state"] == 0
    # An interior cell offers all five.
    env.step(0)
    env.step(2)
    assert env.action_masks().tolist() == [1, 1, 1, 1, 1]


def test_the_hover_reward_is_the_bump_cost_and_the_optimum_never_falls():
    plain = aru.UavEnv(config={k: v for k, v in PAYS.items() if k != "grid.hover_action"})
    hover = aru.UavEnv(config=PAYS)
    kp, kh = plain.known_model(), hover.known_model()
    rp = {(int(s), int(a)): float(r) for s, a, r in zip(kp["state"], kp["action"], kp["reward"])}
    rh = {(int(s), int(a)): float(r) for s, a, r in zip(kh["state"], kh["action"], kh["reward"])}
    # The moves are the plain model's; hover at A (a corner) equals the plain bump there.
    assert all(rh[key] == r for key, r in rp.items())
    assert rh[(0, 4)] == rp[(0, 1)] == rp[(0, 3)]
    assert hover.optimum()["value"] >= plain.optimum()["value"] - 1e-12
    # Under the default reward (every step costs more than a link earns) hover cannot help.
    assert aru.UavEnv(config=HOVER).optimum()["value"] == pytest.approx(
        aru.UavEnv(config=SMALL_GRID).optimum()["value"], abs=1e-12)


def test_the_vector_env_masks_as_the_single_env():
    envs = aru.UavVectorEnv(3, config=HOVER)
    _, info = envs.reset(seed=0)
    assert info["action_mask"].tolist() == [[1, 0, 1, 0, 1]] * 3
    _, _, _, _, info = envs.step(np.array([4, 0, 2]))
    assert info["state"].tolist() == [0, 6, 1]
    assert envs.action_masks()[0].tolist() == [1, 0, 1, 0, 1]
    with pytest.raises(ValueError):
        envs.step(np.array([3, 0, 0]))


@pytest.mark.sb3
def test_maskable_ppo_can_choose_hover_but_not_a_bump():
    torch = pytest.importorskip("torch")
    sb3_contrib = pytest.importorskip("sb3_contrib")
    from aru.sb3 import AruVecEnv

    venv = AruVecEnv(2, config=PAYS, observation="features", seed=0)
    model = sb3_contrib.MaskablePPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1,
                                    seed=0, device="cpu")
    model.learn(128)
    env = aru.UavEnv(config=PAYS, observation="features")
    obs, info = env.reset(seed=0)
    mask = info["action_mask"].astype(bool)
    with torch.no_grad():
        o, _ = model.policy.obs_to_tensor(obs)
        probs = model.policy.get_distribution(o, action_masks=mask).distribution.probs[0].numpy()
    assert probs[4] > 0 and probs[1] == 0 and probs[3] == 0
    assert probs.sum() == pytest.approx(1.0, abs=1e-6)
    a, _ = model.predict(obs, deterministic=True, action_masks=mask)
    assert mask[int(a)]
