//! The observation features of a scenario's states (what a deep agent sees instead of the
//! state index, `observation="features"` in the Python package), a deterministic function of
//! the state, so they are Markov whenever the cell state is and a policy over them is a
//! policy over states, whose expected return the known model gives exactly:
//!
//! | index | name | value |
//! |---|---|---|
//! | 0 | `x` | the cell centre's x over the area's width, [0, 1] |
//! | 1 | `y` | the cell centre's y over the area's depth, [0, 1] |
//! | 2 | `altitude` | `(h - h_min) / (h_max - h_min)` over the scenario's levels (0 with one), [0, 1] |
//! | 3 | `distance_to_goal` | horizontal distance from the cell centre to B's centre over the area's diagonal, [0, 1] |
//! | 4 | `link_metric` | the cell's expected link metric, min-max over every state's (0 if all equal), [0, 1] |
//! | 5, 6 | `tower_dx`, `tower_dy` | the horizontal unit vector from the cell centre to its associated tower (lowest path loss), [-1, 1] (0, 0 above the tower) |

use crate::scenario::Scenario;

/// Number of features.
pub const N_FEATURES: usize = 7;
/// Their names, in order.
pub const FEATURE_NAMES: [&str; N_FEATURES] = [
    "x",
    "y",
    "altitude",
    "distance_to_goal",
    "link_metric",
    "tower_dx",
    "tower_dy",
];
/// Lower bounds of the features.
pub const FEATURE_LOW: [f32; N_FEATURES] = [0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0];
/// Upper bounds of the features.
pub const FEATURE_HIGH: [f32; N_FEATURES] = [1.0; N_FEATURES];

/// The features of every state of `scenario`, `num_states x N_FEATURES`, row-major.
pub fn feature_table<S: Scenario>(scenario: &S) -> Vec<f32> {
    let scene = scenario.scene();
    let n = scenario.num_states();
    let centres: Vec<[f64; 3]> = (0..n).map(|s| scenario.centre_m(s)).collect();
    let (x_m, y_m) = (scene.layout.x_m, scene.layout.y_m);
    let diagonal_m = x_m.hypot(y_m);
    let range = |xs: &mut dyn Iterator<Item = f64>| {
        xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
    };
    let (h_lo, h_hi) = range(&mut centres.iter().map(|c| c[2]));
    let metric = scenario.expected_metric();
    let (m_lo, m_hi) = range(&mut metric.iter().copied());
    let goal = scenario.goal_centre_m();
    let unit = |v: f64, lo: f64, hi: f64| {
        if hi > lo {
            ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    let mut out = Vec::with_capacity(n * N_FEATURES);
    for (s, c) in centres.iter().enumerate() {
        let (tower, _) = scene.fronthaul(*c);
        let t = scene.layout.towers_m[tower];
        let (dx, dy) = (t[0] - c[0], t[1] - c[1]);
        let d = dx.hypot(dy);
        let (ux, uy) = if d > 1e-9 {
            (dx / d, dy / d)
        } else {
            (0.0, 0.0)
        };
        let to_goal_m = (goal[0] - c[0]).hypot(goal[1] - c[1]);
        let row = [
            unit(c[0], 0.0, x_m),
            unit(c[1], 0.0, y_m),
            unit(c[2], h_lo, h_hi),
            unit(to_goal_m, 0.0, diagonal_m),
            unit(metric[s], m_lo, m_hi),
            ux.clamp(-1.0, 1.0),
            uy.clamp(-1.0, 1.0),
        ];
        out.extend(row.iter().map(|&v| v as f32));
    }
    out
}
