#!/usr/bin/env python3
"""Dump a JSON oracle of the cfoh/UAV-Trajectory-Optimization environment.

This script contains no code from cfoh; it imports cfoh's modules from a
checkout supplied on the command line and records what they compute.

Usage:
    SDL_VIDEODRIVER=dummy python dump_oracle.py /path/to/cfoh-checkout [commit] > cfoh_oracle.json

The interpreter needs numpy, shapely and pygame (the versions cfoh pins).
Everything cfoh prints (pygame banner, load_data() messages) is sent to
stderr so that stdout carries only the JSON document.
"""

import contextlib
import json
import os
import random
import sys
import time

DEFAULT_COMMIT = "0b1ce5c"
REPOSITORY = "cfoh/UAV-Trajectory-Optimization"

# Action encoding used by cfoh (uavenv/uav2dgrid.py, class Action).
UP, DOWN, LEFT, RIGHT = 0, 1, 2, 3


def move(col, row, action):
    """Cell reached by `action`, with cfoh's convention UP = row-1."""
    if action == UP:
        return col, row - 1
    if action == DOWN:
        return col, row + 1
    if action == LEFT:
        return col - 1, row
    if action == RIGHT:
        return col + 1, row
    raise ValueError(action)


def step_outcome(rate, end, budget, col, row, step):
    """Reward / end of flight after the UAV arrives at (col,row) on move `step`.

    Mirrors the rules of cfoh's UAVEnv.step(), with the flight budget as a
    parameter and the same floating-point operations:
      reward = min over UEs of the rate at the cell;
      at END on move == budget  -> terminated, reward unchanged;
      at END earlier            -> truncated, reward -= reward*(budget-step);
      not at END on move budget -> truncated, reward -= reward*10.
    Returns (reward, ended).
    """
    reward = min(rate[ue][col][row] for ue in rate)
    at_end = (col, row) == end
    if at_end and step == budget:
        return reward, True
    if at_end:
        reward -= reward * (budget - step)
        return reward, True
    if step == budget:
        reward -= reward * 10
        return reward, True
    return reward, False


def backward_induction(rate, valid, cols, rows, start, end, budget):
    """Exact optimum of the undiscounted episode return over states (col,row,t).

    V[t][c][r] is the best return obtainable from a not-yet-ended state with
    t moves flown.  Ties are broken by the lowest action index (strict >).
    Returns (value, actions, cells, exact_ties, near_ties) for the start state,
    where *_ties count the states on the optimal path at which another valid
    action reaches the same (resp. within 1e-9 relative) Q-value.
    """
    neg = float("-inf")
    V = [[[neg] * rows for _ in range(cols)] for _ in range(budget + 1)]
    best = [[[None] * rows for _ in range(cols)] for _ in range(budget)]
    qtab = [[[None] * rows for _ in range(cols)] for _ in range(budget)]
    for t in range(budget - 1, -1, -1):
        for c in range(cols):
            for r in range(rows):
                acts = valid[c][r]
                if not acts:
                    continue
                qs = {}
                for a in acts:
                    c2, r2 = move(c, r, a)
                    rew, ended = step_outcome(rate, end, budget, c2, r2, t + 1)
                    qs[a] = rew if ended else rew + V[t + 1][c2][r2]
                ba = None
                for a in sorted(qs):
                    if ba is None or qs[a] > qs[ba]:
                        ba = a
                V[t][c][r] = qs[ba]
                best[t][c][r] = ba
                qtab[t][c][r] = qs
    # roll out the policy from the start
    c, r = start
    actions, cells = [], [[c, r]]
    exact_ties, near_ties = [], []
    for t in range(budget):
        a = best[t][c][r]
        qs = qtab[t][c][r]
        others = [b for b in qs if b != a]
        if any(qs[b] == qs[a] for b in others):
            exact_ties.append({"state": [c, r, t], "actions": sorted(b for b in qs if qs[b] == qs[a])})
        elif any(abs(qs[b] - qs[a]) <= 1e-9 * max(1.0, abs(qs[a])) for b in others):
            near_ties.append({"state": [c, r, t],
                              "q": {str(b): qs[b] for b in sorted(qs)}})
        actions.append(a)
        c, r = move(c, r, a)
        cells.append([c, r])
        _, ended = step_outcome(rate, end, budget, c, r, t + 1)
        if ended:
            break
    return V[0][start[0]][start[1]], actions, cells, exact_ties, near_ties


def fly(env, actions, valid):
    """Fly an action sequence through cfoh's own env.reset()/env.step()."""
    state, _ = env.reset()
    steps, total = [], 0.0
    for i, a in enumerate(actions):
        assert a in valid[state.col][state.row], (i, a, str(state))
        state, reward, terminated, truncated, _ = env.step(a)
        total += reward
        steps.append({"state": [state.col, state.row, state.step], "reward": reward,
                      "terminated": terminated, "truncated": truncated})
        if terminated or truncated:
            assert i == len(actions) - 1, f"episode ended at move {i + 1} of {len(actions)}"
    return steps, total


def greedy_table_flight(env, agent_cls, table_file, valid):
    """Fly cfoh's agent greedily (exploration=False) from its saved table."""
    with open(table_file) as fp:
        raw = json.load(fp)  # untouched copy for the tie count
    ai = agent_cls(len(env.action_space), exploration=False)
    with contextlib.redirect_stdout(sys.stderr):
        loaded_round = ai.load_data()
    random.seed(0)
    state, _ = env.reset()
    reward = None
    actions, cells, rewards, total = [], [[state.col, state.row]], [], 0.0
    ties, missing = [], []
    terminated = truncated = False
    while True:
        key = str(state)
        acts = valid[state.col][state.row]
        if key in raw:
            qv = raw[key]
        else:
            missing.append(key)
            qv = [0.0] * len(env.action_space)
        m = max(qv[a] for a in acts)
        tied = [a for a in acts if qv[a] == m]
        action = ai.get_action(state, reward)  # as uav.py does (it also updates the table)
        if len(tied) > 1:
            ties.append({"state": key, "tied_actions": tied, "chosen": int(action)})
        actions.append(int(action))
        state, reward, terminated, truncated, _ = env.step(action)
        cells.append([state.col, state.row])
        rewards.append(reward)
        total += reward
        if terminated or truncated:
            break
    return {
        "table": table_file,
        "states_in_table": len([k for k in raw if k not in ("round", "epsilon")]),
        "round": raw.get("round"),
        "epsilon": raw.get("epsilon"),
        "load_data_returned": loaded_round,
        "gamma": ai.gamma,
        "alpha": ai.alpha,
        "actions": actions,
        "cells": cells,
        "rewards": rewards,
        "total_return": total,
        "flight_time": state.step,
        "returned_on_time": bool(terminated),
        "terminated": bool(terminated),
        "truncated": bool(truncated),
        "random_seed": 0,
        "greedy_ties": len(ties),
        "tie_details": ties,
        "states_missing_from_table": missing,
        "deterministic": len(ties) == 0,
    }


def geometry_audit(Frame, OBSTACLE, UE, SHADOW, Pos):
    """Classify every NLOS (ue, cell) by how its segment meets the obstacle."""
    from shapely.geometry import LineString, Polygon
    from shapely.ops import unary_union
    W, H = Frame.CELL_WIDTH, Frame.CELL_HEIGHT
    rects = []
    for o in OBSTACLE.POS_LIST:
        x, y = o.col * W, o.row * H
        rects.append(Polygon([(x, y), (x + W, y), (x + W, y + H), (x, y + H)]))
    union = unary_union(rects)
    grazing, near_miss = [], []
    for ue, pos in UE.POS.items():
        p1 = Frame.cell_center_xy(pos)
        for col in range(Frame.COLS):
            for row in range(Frame.ROWS):
                p2 = Frame.cell_center_xy(Pos(col, row))
                seg = LineString([p1, p2])
                if SHADOW.NLOS[ue][col][row]:
                    inter = seg.intersection(union)
                    de9im = seg.relate(union)
                    enters_interior = de9im[0] != "F"  # interior/interior
                    if inter.length == 0.0 or not enters_interior:
                        grazing.append({"ue": ue, "cell": [col, row],
                                        "intersection_length": inter.length,
                                        "intersection_wkt": inter.wkt,
                                        "enters_interior": enters_interior})
                else:
                    d = seg.distance(union)
                    if d < 1.0:
                        near_miss.append({"ue": ue, "cell": [col, row], "distance_px": d})
    # Same test with the exact (unrounded) half-cell offset W/2 for UEs and
    # cells: the obstacle keeps its integer pixel edges.  Cells whose verdict
    # flips are listed with how their exact segment meets the obstacle.
    exact_flips = []
    for ue, pos in UE.POS.items():
        p1 = (pos.col * W + W / 2, pos.row * H + H / 2)
        for col in range(Frame.COLS):
            for row in range(Frame.ROWS):
                seg = LineString([p1, (col * W + W / 2, row * H + H / 2)])
                blocked = seg.intersects(union)
                if int(blocked) != SHADOW.NLOS[ue][col][row]:
                    exact_flips.append({"ue": ue, "cell": [col, row], "cfoh_nlos": SHADOW.NLOS[ue][col][row],
                                        "exact_nlos": int(blocked),
                                        "exact_intersection_wkt": seg.intersection(union).wkt,
                                        "exact_enters_interior": seg.relate(union)[0] != "F"})
    return {"obstacle_union_bounds_px": list(union.bounds),
            "nlos_grazing": grazing,
            "los_within_1px": near_miss,
            "exact_half_cell_offset_flips": exact_flips}


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    t0 = time.perf_counter()
    checkout = os.path.abspath(sys.argv[1])
    commit = sys.argv[2] if len(sys.argv) > 2 else DEFAULT_COMMIT
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    sys.path.insert(0, checkout)
    with contextlib.redirect_stdout(sys.stderr):
        from uavenv.uav2dgrid import UAVEnv, UE, SHADOW, State, Frame, UAV, OBSTACLE, Pos
        from rl import Q_Learning, SARSA
        env = UAVEnv()
    t_import = time.perf_counter() - t0

    cols, rows = Frame.COLS, Frame.ROWS
    valid = [[list(int(a) for a in State.valid_action_matrix[c][r]) for r in range(rows)]
             for c in range(cols)]
    rate = {ue: [[float(x) for x in colv] for colv in UE.RATE[ue]] for ue in UE.RATE}
    start = (UAV.START_POS.col, UAV.START_POS.row)
    end = (UAV.END_POS.col, UAV.END_POS.row)
    T = UAV.FLIGHT_TIME
    obstacles = [[o.col, o.row] for o in OBSTACLE.POS_LIST]
    obstacle_set = {tuple(o) for o in obstacles}

    cells = {
        "COLS": cols, "ROWS": rows,
        "WIDTH": Frame.WIDTH, "HEIGHT": Frame.HEIGHT, "FOOTER_SPACE": Frame.FOOTER_SPACE,
        "CELL_WIDTH": Frame.CELL_WIDTH, "CELL_HEIGHT": Frame.CELL_HEIGHT,
        "INITIAL_METER_PER_PIXEL": Frame.INITIAL_METER_PER_PIXEL,
        "ALTITUDE": Frame.ALTITUDE,
        "FLIGHT_TIME": T,
        "start": list(start), "end": list(end),
        "ue_pos": [[float(UE.POS[u].col), float(UE.POS[u].row)] for u in sorted(UE.POS)],
        "ue_xy_px": [list(Frame.cell_center_xy(UE.POS[u])) for u in sorted(UE.POS)],
        "cell_center_px": "x = col*CELL_WIDTH + CELL_WIDTH//2, y = row*CELL_HEIGHT + CELL_HEIGHT//2",
        "obstacles": obstacles,
    }
    comm = {}
    from uavenv.uav2dgrid import COMM
    for k in ("FREQ", "ALPHA", "SIGMA", "BETA_LOS", "BETA_NLOS", "NOISE_dBm", "NOISE",
              "TX_POWER_dBm", "TX_POWER"):
        comm[k] = getattr(COMM, k)
    comm["formula"] = ("d_m = sqrt(ALTITUDE^2+dx^2+dy^2)*INITIAL_METER_PER_PIXEL (px, cell centres); "
                       "rate = log2(1 + TX_POWER * d_m^-ALPHA * beta / NOISE), beta = BETA_NLOS if NLOS else BETA_LOS")
    nlos = [[[int(v) for v in colv] for colv in SHADOW.NLOS[ue]] for ue in range(len(SHADOW.NLOS))]

    # ---------------- hand-written paths through cfoh's env ----------------
    R = lambda n: [RIGHT] * n
    L = lambda n: [LEFT] * n
    U = lambda n: [UP] * n
    D = lambda n: [DOWN] * n
    paths_spec = [
        ("a_on_time_50", "up 14, right 11, back left 11, down 14: returns at move 50",
         U(14) + R(11) + L(11) + D(14)),
        ("b_early_return_10", "right 5, left 5: returns early at move 10", R(5) + L(5)),
        ("c_early_return_2", "up then down: returns at move 2", [UP, DOWN]),
        ("d_no_return_50", "up 14, right 14, down 14, left 8: not home at move 50",
         U(14) + R(14) + D(14) + L(8)),
        ("e_shadow_50", "right 14 along row 14, up 11, down 11, left 14: crosses both UEs' shadows",
         R(14) + U(11) + D(11) + L(14)),
    ]
    opt_value, opt_actions, opt_cells, opt_exact_ties, opt_near_ties = backward_induction(
        rate, valid, cols, rows, start, end, T)
    paths_spec.append(("f_optimal", "backward-induction optimum (ties -> lowest action)", opt_actions))

    paths = []
    for name, desc, acts in paths_spec:
        steps, total = fly(env, acts, valid)
        visited = [tuple(s["state"][:2]) for s in steps]
        shadow_visits = [[c, r, ue] for (c, r) in visited for ue in range(len(nlos)) if nlos[ue][c][r]]
        assert not any(v in obstacle_set for v in visited)
        paths.append({"name": name, "description": desc, "actions": acts, "steps": steps,
                      "total": total, "nlos_visits": shadow_visits})
    assert paths[0]["steps"][-1]["terminated"] and len(paths[0]["steps"]) == T
    assert paths[1]["steps"][-1]["truncated"] and len(paths[1]["steps"]) == 10
    assert paths[2]["steps"][-1]["truncated"] and len(paths[2]["steps"]) == 2
    assert paths[3]["steps"][-1]["truncated"] and tuple(paths[3]["steps"][-1]["state"][:2]) != end
    assert paths[4]["steps"][-1]["terminated"] and {v[2] for v in paths[4]["nlos_visits"]} == {0, 1}

    # ---------------- optimum + budget sweep ----------------
    t1 = time.perf_counter()
    opt_env_total = paths[-1]["total"]
    budgets = []
    saved_ft = UAV.FLIGHT_TIME
    try:
        for b in range(10, 101, 10):
            v, acts, cl, et, nt = backward_induction(rate, valid, cols, rows, start, end, b)
            UAV.FLIGHT_TIME = b  # only for flying the path through cfoh's step()
            steps, total = fly(env, acts, valid)
            budgets.append({"flight_time": b, "value": v, "env_total": total,
                            "returned_on_time": steps[-1]["terminated"],
                            "actions": acts, "exact_ties_on_path": len(et),
                            "near_ties_on_path": len(nt)})
    finally:
        UAV.FLIGHT_TIME = saved_ft
    assert UAV.FLIGHT_TIME == T
    t_dp = time.perf_counter() - t1
    optimum = {
        "flight_time": T,
        "value": opt_value,
        "value_summation": "backward: r1 + (r2 + (... + rT))",
        "env_total": opt_env_total,
        "env_total_summation": "forward through cfoh env.step: ((r1 + r2) + ...) + rT",
        "actions": opt_actions,
        "cells": opt_cells,
        "returned_on_time": paths[-1]["steps"][-1]["terminated"],
        "tie_break": "lowest action index among exactly equal Q-values",
        "exact_ties_on_path": opt_exact_ties,
        "near_ties_on_path": opt_near_ties,
        "budgets": budgets,
    }

    # ---------------- saved tables ----------------
    cwd = os.getcwd()
    os.chdir(checkout)
    try:
        saved = {
            "q_learning": greedy_table_flight(env, Q_Learning, "Q-Learning-load.json", valid),
            "sarsa": greedy_table_flight(env, SARSA, "SARSA-load.json", valid),
        }
    finally:
        os.chdir(cwd)

    # ---------------- summary / audit ----------------
    all_rates = [rate[u][c][r] for u in rate for c in range(cols) for r in range(rows)]
    reward_grid = [min(rate[u][c][r] for u in rate) for c in range(cols) for r in range(rows)
                   if (c, r) not in obstacle_set]
    summary = {
        "nlos_cells_per_ue": [sum(map(sum, nlos[u])) for u in range(len(nlos))],
        "nlos_cells_both": sum(1 for c in range(cols) for r in range(rows)
                               if all(nlos[u][c][r] for u in range(len(nlos)))),
        "rate_min": min(all_rates), "rate_max": max(all_rates),
        "rate_min_per_ue": [min(rate[u][c][r] for c in range(cols) for r in range(rows)) for u in rate],
        "rate_max_per_ue": [max(rate[u][c][r] for c in range(cols) for r in range(rows)) for u in rate],
        "reward_min_free_cell": min(reward_grid), "reward_max_free_cell": max(reward_grid),
        "geometry": geometry_audit(Frame, OBSTACLE, UE, SHADOW, Pos),
    }
    # timings go to stderr so that the JSON is reproducible byte for byte
    print(f"timing: import+env {t_import:.3f}s, dp budget sweep {t_dp:.3f}s, "
          f"total {time.perf_counter() - t0:.3f}s", file=sys.stderr)
    with contextlib.redirect_stdout(sys.stderr):
        env.close()

    doc = {
        "source": {"repository": REPOSITORY, "commit": commit},
        "actions": {"UP": UP, "DOWN": DOWN, "LEFT": LEFT, "RIGHT": RIGHT,
                    "convention": "UP=row-1, DOWN=row+1, LEFT=col-1, RIGHT=col+1; arrays are [col][row]"},
        "cells": cells,
        "comm": comm,
        "rate": [rate[u] for u in sorted(rate)],
        "nlos": nlos,
        "valid_actions": valid,
        "paths": paths,
        "optimum": optimum,
        "saved_table": saved,
        "summary": summary,
    }
    json.dump(doc, sys.stdout, separators=(",", ":"))
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
