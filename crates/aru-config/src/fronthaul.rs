//! The fronthaul rate map a configuration implies (`radio.fronthaul_model = "mimo-ergodic"`):
//! its altitude levels, its nodes, and the rule that bounds its size. The engine builds the
//! map from these (`aru_experiment::scene`); the check refuses a map that would take hours.

use crate::rules::Rules;
use crate::spec::Spec;
use aru_params::num;
use aru_uav::updown::Axis;

/// Most channel draws (nodes x `mimo.fronthaul_trials`) a fronthaul rate map may take: about
/// five minutes of one core at [`FRONTHAUL_DRAW_COST_S`].
pub const MAX_FRONTHAUL_DRAWS: f64 = 2e7;

/// What one geometric 2 x 100 fronthaul draw and its log-det cost on one core, s: the
/// `fronthaul_map/one_node_2000_trials` benchmark of aru-mimo (BENCHMARKS.md), rounded up. Used
/// only to estimate, in a refusal, how long a map would take.
pub const FRONTHAUL_DRAW_COST_S: f64 = 15e-6;

/// The altitude levels of the fronthaul rate map, m, strictly increasing:
/// `mimo.fronthaul_altitudes_m` if given, else every altitude the configuration flies:
/// `uav.altitude_m` (the 2-D gridworld, the lateral up/down MDP, `aru map`), the gridworld's
/// `grid.altitude_levels_m`, and `updown.altitude_levels_m` when `updown.axis = "altitude"`.
pub fn fronthaul_levels_m(spec: &Spec) -> Vec<f64> {
    if !spec.mimo.fronthaul_altitudes_m.is_empty() {
        return spec.mimo.fronthaul_altitudes_m.clone();
    }
    let mut v = flown_altitudes_m(spec);
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Every altitude the configuration flies (unsorted, with repeats).
pub fn flown_altitudes_m(spec: &Spec) -> Vec<f64> {
    let mut v = vec![spec.uav.altitude_m];
    v.extend_from_slice(&spec.grid.altitude_levels_m);
    if spec.updown.axis == Axis::Altitude {
        v.extend_from_slice(&spec.updown.altitude_levels_m);
    }
    v
}

/// Nodes of the fronthaul rate map along a side of `len_m` metres: the fewest (at least 2)
/// whose spacing is at most `spacing_m`. Both must be finite and positive.
pub fn fronthaul_nodes_along(len_m: f64, spacing_m: f64) -> usize {
    // The small slack keeps an exact divisor (400 m / 40 m) from gaining a node by rounding.
    let cells = (len_m / spacing_m * (1.0 - 1e-12)).ceil();
    (cells.clamp(1.0, 1e9) as usize) + 1
}

/// The rules of the fronthaul rate map: its levels cover every altitude flown, and its size
/// (nodes x draws) is one aru-mimo accepts and computes in minutes, not hours. Skipped where a
/// value it needs is itself out of range (already reported).
pub(crate) fn check_map(c: &mut Rules, s: &Spec) {
    let m = &s.mimo;
    let key = "mimo.fronthaul_altitudes_m";
    let flown = flown_altitudes_m(s);
    if flown.iter().any(|h| !h.is_finite()) {
        return;
    }
    let levels = fronthaul_levels_m(s);
    if !m.fronthaul_altitudes_m.is_empty() {
        let (lo, hi) = (levels[0], levels[levels.len() - 1]);
        if let Some(h) = flown.iter().find(|h| **h < lo || **h > hi) {
            c.hint(
                key,
                format!(
                    "[{}, {}] m does not cover the altitude {} m that the configuration flies (uav.altitude_m, grid.altitude_levels_m or updown.altitude_levels_m): the map would clamp to its nearest level there",
                    num(lo),
                    num(hi),
                    num(*h)
                ),
                "add the level, or leave mimo.fronthaul_altitudes_m empty (every altitude flown)",
            );
        }
    }
    if levels.len() > aru_uav::cells::MAX_LEVELS {
        c.hint(
            key,
            format!(
                "{} altitude levels for the fronthaul rate map; allowed at most {}",
                levels.len(),
                aru_uav::cells::MAX_LEVELS
            ),
            "give the levels explicitly in mimo.fronthaul_altitudes_m",
        );
        return;
    }
    let a = &s.area;
    let sp = m.fronthaul_spacing_m;
    let sides_ok = [a.x_m, a.y_m].iter().all(|v| v.is_finite() && *v >= 1.0);
    if !(sides_ok && sp.is_finite() && sp >= 1.0) || m.fronthaul_trials == 0 {
        return;
    }
    let (nx, ny) = (
        fronthaul_nodes_along(a.x_m, sp),
        fronthaul_nodes_along(a.y_m, sp),
    );
    let most = 4096;
    if nx.max(ny) > most {
        c.hint(
            "mimo.fronthaul_spacing_m",
            format!(
                "{} m over the {} x {} m area gives {nx} x {ny} fronthaul map nodes; allowed at most {most} along a side",
                num(sp),
                num(a.x_m),
                num(a.y_m)
            ),
            format!(
                "use a spacing of at least {} m",
                num((a.x_m.max(a.y_m) / (most - 1) as f64 * 1000.0).ceil() / 1000.0)
            ),
        );
        return;
    }
    let nodes = nx * ny * levels.len();
    let draws = nodes as f64 * m.fronthaul_trials as f64;
    if nodes > aru_mimo::fronthaul::MAX_NODES || draws > MAX_FRONTHAUL_DRAWS {
        c.hint(
            "mimo.fronthaul_spacing_m",
            format!(
                "the fronthaul rate map (radio.fronthaul_model = \"mimo-ergodic\") would take {nx} x {ny} nodes (spacing at most {} m over {} x {} m) x {} altitude level{} x {} draws each (mimo.fronthaul_trials) = {} channel draws, about {} of one core at ~{} us per draw; allowed at most {} draws (about {})",
                num(sp),
                num(a.x_m),
                num(a.y_m),
                levels.len(),
                if levels.len() == 1 { "" } else { "s" },
                m.fronthaul_trials,
                sci(draws),
                duration(draws * FRONTHAUL_DRAW_COST_S),
                num(FRONTHAUL_DRAW_COST_S * 1e6),
                sci(MAX_FRONTHAUL_DRAWS),
                duration(MAX_FRONTHAUL_DRAWS * FRONTHAUL_DRAW_COST_S)
            ),
            "raise mimo.fronthaul_spacing_m, lower mimo.fronthaul_trials, or give fewer levels in mimo.fronthaul_altitudes_m",
        );
    }
}

/// `1.2e7`-style, two significant digits.
fn sci(v: f64) -> String {
    format!("{v:.1e}")
}

/// A duration in s, min or h, rounded.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}
