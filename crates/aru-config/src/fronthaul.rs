//! The fronthaul rate map a configuration implies (`radio.fronthaul_model = "mimo-ergodic"`):
//! its altitude levels, its nodes, and the rule that bounds its size. The engine builds the
//! map from these (`aru_experiment::scene`); the check refuses a map that would take hours.

use crate::spec::Spec;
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
