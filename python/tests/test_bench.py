"""The benchmark protocol (aru.bench): frozen tasks, exact returns of every policy form, the
normalised score's anchors, flights, the statistics, and a tiny-budget smoke run of the
comparison (the real one is `python -m aru.bench compare`, docs/benchmark.md)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import aru
from aru import bench


def _keys(toml_text: str) -> dict[str, set[str]]:
    """The keys of each section of a TOML file as aru writes it (Python 3.10 has no tomllib)."""
    out: dict[str, set[str]] = {}
    section = ""
    for line in toml_text.splitlines():
        if m := re.match(r"^\[([\w.]+)\]\s*$", line):
            section = m.group(1)
            out.setdefault(section, set())
        elif m := re.match(r"^(\w+)\s*=", line):
            out.setdefault(section, set()).add(m.group(1))
    return out


def test_every_task_freezes_every_key_of_the_configuration():
    # A key added to aru later (with its default) would change a task silently: the frozen
    # file must hold every key the configuration has, and load back to itself.
    for t in bench.TASKS.values():
        env = t.make()
        frozen = _keys(open(t.config).read())
        current = _keys(env.config_toml)
        for section, keys in current.items():
            if section == "rl":
                continue  # the learner's keys; the env sets rl.scenario
            assert section in frozen, (t.id, section)
            missing = set(keys) - set(frozen[section])
            assert not missing, (t.id, section, missing)
        assert env.optimum()["kind"] == "exact"


def test_the_normalised_score_is_one_at_the_optimum_and_zero_at_random():
    env = bench.task("grid10-v0").make("index")
    best = env.optimal_policy()
    e = bench.evaluate(env, best, flights=5)
    assert e["gap"] == pytest.approx(0.0, abs=1e-9)
    assert e["normalised_score"] == pytest.approx(1.0, abs=1e-12)
    assert e["landing_rate"] == 1.0 and len(e["flown_returns"]) == 5
    r = bench.evaluate(env, bench.uniform_policy(env), flights=0)
    assert r["normalised_score"] == pytest.approx(0.0, abs=1e-12)
    assert r["expected_return"] == pytest.approx(bench.random_return(env), abs=1e-12)
    assert r["random_return"] < e["expected_return"]


def test_the_random_return_is_the_mean_over_all_deterministic_policies_on_a_tiny_grid():
    # Uniform random play is not the mean of deterministic policies in general; but on one
    # step it is: with max_steps = 1 the return is the mean reward of A's four moves.
    env = aru.UavEnv(config={"grid.cells_x": 3, "grid.cells_y": 2, "grid.max_steps": 1})
    start = env.start_state
    returns = []
    for a in range(env.num_actions):
        pi = np.zeros(env.num_states, dtype=np.int64)
        pi[start] = a
        returns.append(env.policy_expected_return(pi))
    assert bench.random_return(env) == pytest.approx(np.mean(returns), abs=1e-12)


def test_a_callable_is_tabulated_on_every_state_and_every_step():
    env = aru.UavEnv(config={"grid.cells_x": 4, "grid.cells_y": 3}, observation="features")
    pi = np.arange(env.num_states) % env.num_actions
    feats = env.state_features()
    lookup = {f.tobytes(): a for f, a in zip(feats, pi)}
    call = lambda obs: np.array([lookup[o.tobytes()] for o in obs])  # noqa: E731
    kind, table = bench.policy_table(env, call)
    assert kind == "deterministic"
    np.testing.assert_array_equal(table, pi)
    assert bench.expected_return(env, call) == env.policy_expected_return(pi)
    timed = aru.UavEnv(config={"grid.cells_x": 4, "grid.cells_y": 3}, observation="features-time")
    kind, table = bench.policy_table(timed, lambda obs: (obs[:, -1] > 0.5).astype(np.int64) * 2)
    assert kind == "time" and table.shape == (timed.max_steps, timed.num_states)
    # Row t: east while more than half the steps are left.
    t_half = [t for t in range(timed.max_steps) if (timed.max_steps - t) / timed.max_steps > 0.5]
    assert (table[t_half] == 2).all() and (table[len(t_half):] == 0).all()
    with pytest.raises(ValueError, match="allowed"):
        bench.policy_table(env, np.zeros(3))
    with pytest.raises(TypeError, match="integer actions"):
        bench.policy_table(env, lambda obs: np.zeros(len(obs)) + 0.5)


def test_flights_of_the_optimal_policy_average_to_its_expected_return():
    # The rewards are drawn at the UAV's position, so the flown mean estimates the exact
    # expected return: within 5 standard errors over 200 flights.
    env = bench.task("grid10-v0").make("index")
    f = bench.fly(env, env.optimal_policy(), flights=200, seed=3)
    se = f["returns"].std(ddof=1) / np.sqrt(200)
    assert abs(f["returns"].mean() - env.best_expected_return()) < 5 * se + 1e-9
    assert f["landed"].all() and (f["steps"] == env.shortest_steps).all()


def test_iqm_and_the_bootstrap_against_brute_force():
    x = [5.0, 1.0, 9.0, 3.0, 7.0, 2.0, 8.0, 4.0]
    assert bench.iqm(x) == pytest.approx(np.mean([3.0, 4.0, 5.0, 7.0]))
    s = bench.summarise(x, seed=1)
    assert s["n"] == 8 and s["median"] == 4.5
    assert s["iqm_low"] <= s["iqm"] <= s["iqm_high"]
    assert bench.summarise(x, seed=1) == s  # seeded
    # Student-t 95% half-width, by hand: t(0.975, 7) = 2.364624...
    sd = np.std(x, ddof=1)
    assert s["ci95"] == pytest.approx(2.3646242510102993 * sd / np.sqrt(8), rel=1e-9)


def test_the_unknown_task_names_the_known_ones():
    with pytest.raises(ValueError, match="grid10-v0"):
        bench.task("grid11")


def test_the_command_line_lists_and_shows(capsys):
    assert bench.main(["list"]) == 0
    assert "timed-v0" in capsys.readouterr().out
    assert bench.main(["show", "timed-v0"]) == 0
    shown = json.loads(capsys.readouterr().out)[0]
    assert shown["optimum"]["stationary"] is False


@pytest.mark.sb3
def test_compare_smoke_at_a_tiny_budget(tmp_path, capsys):
    # Seconds: every agent runs end to end on 10 x 10 with 600 env steps.
    rc = bench.main([
        "compare", "--tasks", "grid10-v0", "--agents", "random,q-learning,dqn,maskable-ppo",
        "--seeds", "1", "--budget", "600", "--flights", "3", "--curve-points", "2",
        "--out", str(tmp_path),
    ])
    assert rc == 0
    saved = json.loads((tmp_path / "results.json").read_text())
    runs = saved["runs"]
    assert {r["agent"] for r in runs} == {"random", "q-learning", "dqn", "maskable-ppo"}
    # Without --tune the deep agents run with the recorded search's choice.
    from aru import agents

    for a in ("dqn", "maskable-ppo"):
        assert saved["tuned"][a] == {**agents.SETTINGS[a], **agents.CHOSEN[a]}
    for r in runs:
        assert np.isfinite(r["gap"]) and r["gap"] >= -1e-9
        if r["agent"] in ("dqn", "q-learning"):
            assert r["steps_used"] <= 600
    # PPO's sampling policy is measured beside its greedy one; the others have none.
    (m,) = [r for r in runs if r["agent"] == "maskable-ppo"]
    assert m["sampled"]["gap"] >= -1e-9 and 0.0 <= m["sampled"]["landing_rate"] <= 1.0
    assert all("sampled" not in r for r in runs if r["agent"] != "maskable-ppo")
    assert "| grid10-v0 | dqn |" in (tmp_path / "results.md").read_text()
    svg = (tmp_path / "grid10-v0-steps.svg").read_text()
    assert svg.startswith("<svg") and svg.count("<polyline") == 3  # q-learning, dqn, maskable-ppo


@pytest.mark.sb3
def test_tune_settings_seed_list_and_merge(tmp_path, capsys):
    # The stated search runs every TUNE_GRID change on seed 0 and reuses the chosen one's run;
    # --set and --seed-list pick settings and seeds; merge joins two result directories.
    from aru import agents

    a, b, m = tmp_path / "a", tmp_path / "b", tmp_path / "m"
    assert bench.main(["compare", "--tasks", "grid10-v0", "--agents", "dqn", "--seeds", "1",
                       "--budget", "400", "--flights", "2", "--tune", "dqn", "--out", str(a)]) == 0
    ra = json.loads((a / "results.json").read_text())
    assert [t["change"] for t in ra["tune_trials"]] == agents.TUNE_GRID["dqn"]
    assert ra["runs"][0].get("tuning_trial") is True
    assert bench.main(["compare", "--tasks", "grid10-v0", "--agents", "q-learning", "--seed-list", "2,5",
                       "--budget", "400", "--flights", "2", "--set", "dqn.exploration_fraction=0.6",
                       "--out", str(b)]) == 0
    rb = json.loads((b / "results.json").read_text())
    assert [r["seed"] for r in rb["runs"]] == [2, 5]
    assert rb["tuned"]["dqn"]["exploration_fraction"] == 0.6
    with pytest.raises(SystemExit, match="--tune-seeds '0,x'"):
        bench.main(["compare", "--agents", "dqn", "--tune", "dqn", "--tune-seeds", "0,x"])
    with pytest.raises(SystemExit, match="--seed-list '-1'"):
        bench.main(["compare", "--agents", "random", "--seed-list", "-1"])
    with pytest.raises(SystemExit, match="AGENT.KEY=VALUE"):
        bench.main(["compare", "--agents", "dqn", "--set", "dqn.no_such_key=1"])
    capsys.readouterr()
    assert bench.main(["merge", str(m), str(a), str(b)]) == 0
    merged = json.loads((m / "results.json").read_text())["runs"]
    assert len(merged) == 3
    assert "| grid10-v0 | q-learning | 2 |" in (m / "results.md").read_text()


@pytest.mark.sb3
def test_the_sampled_policy_is_the_network_s_and_its_exact_return_is_what_it_flies(tmp_path):
    # The (S, A) table of PPO's action probabilities is the policy the network samples: its
    # argmax is the network's deterministic action in every state, and its exact expected
    # return agrees with 4,000 flights drawn from it (within 4 standard errors).
    import torch
    from sb3_contrib import MaskablePPO

    from aru import agents

    torch.set_num_threads(1)
    t = bench.task("mission-v0")
    env = t.make()
    model = MaskablePPO("MlpPolicy", t.make_sb3(2, 0), n_steps=64, batch_size=64, seed=0, device="cpu")
    model.learn(total_timesteps=128)
    p = agents._sampled_table(model, env, "maskable-ppo")
    legal = env.unwrapped.legal_actions().astype(bool)
    assert p.shape == legal.shape and np.allclose(p.sum(axis=1), 1.0)
    assert (p[~legal] == 0.0).all()  # masked moves are never drawn
    obs, _ = bench._observations(env.unwrapped)
    greedy = model.predict(obs, deterministic=True, action_masks=legal)[0]
    assert (p.argmax(axis=1) == greedy).all()
    exact = bench.expected_return(env, p)
    flown = bench.fly(env, p, flights=4000, seed=3)["returns"]
    se = flown.std(ddof=1) / np.sqrt(len(flown))
    assert abs(flown.mean() - exact) < 4 * se, (flown.mean(), exact, se)


def test_the_search_prefers_landing_on_every_seed_then_the_median_score(monkeypatch):
    # The stated search's choice, without training: runs made up per (change, seed).
    from aru import agents

    grid = [{}, {"learning_rate": 1e-3}, {"n_epochs": 5}]
    made = {  # change index -> per seed (landing rate, normalised score)
        0: [(1.0, 0.999), (0.0, 0.3), (1.0, 0.998)],  # closest where it lands, but not on seed 1
        1: [(1.0, 0.990), (1.0, 0.991), (1.0, 0.992)],  # lands on all three
        2: [(1.0, 0.995), (1.0, 0.996), (1.0, 0.990)],  # lands on all three, higher median
    }

    def fake_run_one(task, agent, seed, budget, *, flights, curve_points, settings):
        k = next(i for i, c in enumerate(grid) if {**agents.SETTINGS["ppo"], **c} == settings)
        land, score = made[k][seed]
        return {"task": task.id, "agent": agent, "seed": seed, "budget_steps": budget,
                "landing_rate": land, "normalised_score": score, "wall_s": 0.0}

    monkeypatch.setattr(agents, "run_one", fake_run_one)
    monkeypatch.setitem(agents.TUNE_GRID, "ppo", grid)
    best, trials = agents._tune(bench.task("grid10-v0"), "ppo", 100, 0, [0, 1, 2])
    assert best == {**agents.SETTINGS["ppo"], **grid[2]}
    assert [(t["change"], t["seed"]) for t in trials] == [(c, s) for c in grid for s in (0, 1, 2)]
    # With seed 1 alone, only the later two land: the first of them with the higher score.
    made[1][1] = (1.0, 0.999)
    best, _ = agents._tune(bench.task("grid10-v0"), "ppo", 100, 0, [1])
    assert best == {**agents.SETTINGS["ppo"], **grid[1]}


@pytest.mark.parametrize("task_id", ["grid20-v0", "grid40-v0"])
def test_the_agents_discount_does_not_change_the_grid_tasks_optimum(task_id):
    # The deep agents learn with gamma = 0.99 and are judged on the undiscounted optimum. On
    # the grid tasks the two agree: the optimal policy of the discounted problem (value
    # iteration here, on the known model) flown undiscounted attains aru's optimum exactly,
    # so a gap is the agent's, not its discount's. (A short horizon does change it: 0.9.)
    env = bench.task(task_id).make().unwrapped
    km = env.known_model()
    s, a, s2, p, r = (np.asarray(km[k]) for k in ("state", "action", "next_state", "prob", "reward"))
    n, na = km["num_states"], km["num_actions"]
    goal = np.zeros(n, dtype=bool)
    goal[np.asarray(km["terminal"])] = True
    legal = np.zeros((n, na), dtype=bool)
    legal[s, a] = True
    best = env.optimum()["value"]

    def discounted_optimal(gamma):
        v = np.zeros(n)
        while True:
            q = np.zeros((n, na))
            np.add.at(q, (s, a), p * (r + gamma * np.where(goal[s2], 0.0, v[s2])))
            q[~legal] = -np.inf
            v2 = np.where(goal, 0.0, q.max(axis=1))
            if np.abs(v2 - v).max() < 1e-12:
                return q.argmax(axis=1)
            v = v2

    assert env.policy_expected_return(discounted_optimal(0.99)) == pytest.approx(best, abs=1e-9)
    assert env.policy_expected_return(discounted_optimal(0.9)) < best - 100.0
