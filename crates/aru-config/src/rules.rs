//! Validation, once: [`Spec::check`] runs every section's own check (each library's
//! [`Section::check`], whose section-local field names are prefixed here with the section)
//! and then the rules that span sections, collecting *every* violation. On success it returns
//! a [`Valid`]: the only type the rest of aru builds from. Code after the check never
//! re-validates.

use crate::fronthaul::{
    FRONTHAUL_DRAW_COST_S, MAX_FRONTHAUL_DRAWS, flown_altitudes_m, fronthaul_levels_m,
    fronthaul_nodes_along,
};
use crate::spec::Spec;
use crate::valid::{City, Valid};
use aru_mimo::ReceiverKind;
use aru_params::{FieldError, Section, in_range, num};
use aru_uav::scenario::ScenarioKind;
use aru_uav::scene::{FronthaulModel, LosChoice};
use serde::Serialize;

/// One broken rule: the key it concerns and what is wrong, with the allowed range.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Violation {
    /// The dotted key, e.g. `uav.altitude_m`.
    pub key: String,
    /// What is wrong, with the value and the allowed range.
    pub message: String,
    /// How to fix it, where a fix is known.
    pub hint: Option<String>,
}

/// Largest number of points of `aru map`.
pub const MAX_MAP_POINTS: f64 = 25_000_000.0;

/// Collects violations, keyed by their dotted keys.
#[derive(Debug, Default)]
pub(crate) struct Rules {
    out: Vec<Violation>,
}

impl Rules {
    fn push(&mut self, key: &str, message: String) {
        self.out.push(Violation {
            key: key.into(),
            message,
            hint: None,
        });
    }

    pub(crate) fn hint(&mut self, key: &str, message: String, hint: impl Into<String>) {
        self.out.push(Violation {
            key: key.into(),
            message,
            hint: Some(hint.into()),
        });
    }

    fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if let Some(m) = in_range(v, lo, hi, unit) {
            self.push(key, m);
        }
    }

    /// Every entry of a list in `[lo, hi]`.
    fn each_in(&mut self, key: &str, xs: &[f64], lo: f64, hi: f64, unit: &str) {
        for (i, &x) in xs.iter().enumerate() {
            if let Some(m) = in_range(x, lo, hi, unit) {
                self.push(key, format!("entry {i}: {m}"));
            }
        }
    }

    /// A section's own check, its fields prefixed by the section; whether it passed.
    fn section<T>(&mut self, name: &str, checked: Result<T, Vec<FieldError>>) -> Option<T> {
        match checked {
            Ok(t) => Some(t),
            Err(errors) => {
                self.out.extend(errors.into_iter().map(|e| Violation {
                    key: format!("{name}.{}", e.field),
                    message: e.message,
                    hint: e.hint,
                }));
                None
            }
        }
    }
}

impl Spec {
    /// Checks every section and every rule across sections; every violation is reported.
    pub fn check(self) -> Result<Valid, Vec<Violation>> {
        let mut c = Rules::default();
        let s = &self;
        let (a, u) = (&s.area, &s.uav);
        c.section("area", a.check());
        c.section("uav", u.check());
        c.section("nodes", s.nodes.check());
        c.range(
            "nodes.cluster_offset_m",
            s.nodes.cluster_offset_m,
            0.0,
            (a.subregion_x_m.min(a.subregion_y_m) / 2.0).max(0.0),
            " m (at most half a sub-region)",
        );
        c.range(
            "nodes.height_m",
            s.nodes.height_m,
            0.0,
            (u.min_altitude_m - 1.0).min(10_000.0),
            " m (at least 1 m below uav.min_altitude_m, so that no link has zero length)",
        );
        c.section("towers", s.towers.check());
        c.range(
            "towers.height_m",
            s.towers.height_m,
            0.0,
            (u.min_altitude_m - 1.0).min(1000.0),
            " m (at least 1 m below uav.min_altitude_m: the air-to-ground model needs the UAV above the tower, and no link of zero length)",
        );
        if s.scene.file.is_empty() {
            // With a scene file the rule waits for the file: its towers may replace these.
            towers_in_area(&mut c, s);
        }
        c.section("radio", s.radio.check());
        if a.subregion_x_m >= 1.0 && a.subregion_y_m >= 1.0 {
            let cells = (a.x_m / a.subregion_x_m).round() * (a.y_m / a.subregion_y_m).round();
            let map = &s.radio.environment_map;
            if !map.is_empty() && map.len() as f64 != cells {
                c.push(
                    "radio.environment_map",
                    format!(
                        "has {} entries but the area has {cells} sub-regions (one name per sub-region, row-major)",
                        map.len()
                    ),
                );
            }
        }
        let min_side = a.x_m.min(a.y_m);
        let res = s.map.resolution_m;
        let lo_res = (a.x_m * a.y_m / MAX_MAP_POINTS).sqrt().max(0.01);
        if !(res.is_finite() && res >= lo_res && res <= min_side.max(lo_res)) {
            c.push(
                "map.resolution_m",
                format!(
                    "{} is out of range; allowed [{}, {}] m (at most 25 million points, at most the area's shorter side)",
                    num(res),
                    num((lo_res * 1000.0).ceil() / 1000.0),
                    num(min_side)
                ),
            );
        }
        c.section("rl", s.rl.check());
        let grid = c.section("grid", s.grid.check());
        let flown = " m (uav.min_altitude_m to uav.max_altitude_m)";
        c.each_in(
            "grid.altitude_levels_m",
            &s.grid.altitude_levels_m,
            u.min_altitude_m,
            u.max_altitude_m,
            flown,
        );
        let updown = c.section("updown", s.updown.check());
        c.each_in(
            "updown.altitude_levels_m",
            &s.updown.altitude_levels_m,
            u.min_altitude_m,
            u.max_altitude_m,
            flown,
        );
        let mission = c.section("mission", s.mission.check());
        let en = &s.energy;
        c.section("energy", en.check());
        if en.u_tip_mps.is_finite() && u.speed_mps.is_finite() && u.speed_mps > en.u_tip_mps {
            c.push(
                "uav.speed_mps",
                format!(
                    "{} m/s is above the rotor tip speed energy.u_tip_mps = {} m/s",
                    num(u.speed_mps),
                    num(en.u_tip_mps)
                ),
            );
        }
        if en.check().is_ok() && u.speed_mps.is_finite() && u.speed_mps > 0.0 {
            let p = en.power_w(u.speed_mps);
            if !(p.is_finite() && p > 0.0) {
                c.hint(
                    "energy.p0_w",
                    format!(
                        "the propulsion power at uav.speed_mps = {} m/s is {} W: energy costs are relative to one move's energy, so it must be positive",
                        num(u.speed_mps),
                        num(p)
                    ),
                    "give energy.p0_w, energy.pi_w or energy.d0 a positive value",
                );
            }
        }
        let m = &s.mimo;
        c.section("mimo", m.check());
        c.each_in(
            "mimo.fronthaul_altitudes_m",
            &m.fronthaul_altitudes_m,
            u.min_altitude_m,
            u.max_altitude_m,
            flown,
        );
        if s.radio.fronthaul_model == FronthaulModel::MimoErgodic {
            check_map(&mut c, s);
        }
        if m.pilots < s.nodes.antennas {
            c.push(
                "mimo.pilots",
                format!(
                    "{} pilot vectors cannot estimate {} streams; allowed at least nodes.antennas = {}",
                    m.pilots, s.nodes.antennas, s.nodes.antennas
                ),
            );
        }
        if m.receivers.contains(&ReceiverKind::Zf) {
            let ncu = s.towers.array_rows * s.towers.array_cols;
            if s.nodes.antennas > u.rx_antennas.min(ncu) {
                c.hint(
                    "mimo.receivers",
                    format!(
                        "zero-forcing needs as many receive as transmit antennas at every hop: nodes.antennas = {}, uav.rx_antennas = {}, tower array {ncu}",
                        s.nodes.antennas, u.rx_antennas
                    ),
                    "drop zf from mimo.receivers or use fewer streams",
                );
            }
        }
        c.section("scene", s.scene.check());
        if s.radio.los_model == LosChoice::Geometric && s.scene.file.is_empty() {
            c.hint(
                "radio.los_model",
                "\"geometric\" decides the LoS from the buildings of a scene file, and scene.file is empty".into(),
                "set scene.file (e.g. examples/scenes/city.geojson) or use radio.los_model = \"corrected\"",
            );
        }
        if !s.scene.file.is_empty() && s.rl.scenario == ScenarioKind::Updown {
            c.hint(
                "scene.file",
                "scene files are supported by the gridworld only, not by rl.scenario = \"updown\""
                    .into(),
                "use rl.scenario = \"grid\", or clear scene.file",
            );
        }
        match (grid, updown, mission) {
            (Some(grid), Some(updown), Some(mission)) if c.out.is_empty() => {
                Ok(Valid::new(self, grid, updown, mission))
            }
            _ => Err(c.out),
        }
    }
}

/// The rules that need the parsed scene file: geometric LoS needs buildings; in 2-D, A and B
/// free and B reachable from A around the blocked cells. Attaches the file to `valid`.
pub(crate) fn attach_city(valid: &mut Valid, city: City) -> Vec<Violation> {
    let v = city_rules(valid, &city);
    valid.set_city(city);
    v
}

/// Every configured tower in the area's rectangle (`towers.positions_m`).
fn towers_in_area(c: &mut Rules, s: &Spec) {
    let a = &s.area;
    if !(a.x_m.is_finite() && a.y_m.is_finite()) {
        return;
    }
    for (i, p) in s.towers.positions_m.iter().enumerate() {
        if !((0.0..=a.x_m).contains(&p[0]) && (0.0..=a.y_m).contains(&p[1])) {
            c.hint(
                "towers.positions_m",
                format!(
                    "entry {i}: [{}, {}] m lies outside the area; allowed [0, {}] x [0, {}] m (area.x_m x area.y_m)",
                    num(p[0]),
                    num(p[1]),
                    num(a.x_m),
                    num(a.y_m)
                ),
                "move the tower into the area, or enlarge area.x_m / area.y_m",
            );
        }
    }
}

/// The ranges of the configuration keys a scene file's cluster and tower properties replace
/// (`nodes.tx_power_dbm`, `nodes.antennas`, `nodes.height_m`, `towers.height_m`), and the
/// configured towers where the file has none: in the area and not inside a building unless
/// above its roof, as the file's own towers must be.
fn scene_nodes(c: &mut Rules, s: &Spec, city: &City) {
    let sc = &city.scene;
    let u = &s.uav;
    let key = "scene.file";
    let name = &city.name;
    let [plo, phi] = aru_uav::layout::TX_POWER_DBM;
    let node_h = (u.min_altitude_m - 1.0).min(10_000.0);
    let tower_h = (u.min_altitude_m - 1.0).min(1000.0);
    for k in &sc.clusters {
        let f = k.feature;
        if let Some(m) = k
            .tx_power_dbm
            .and_then(|v| in_range(v, plo, phi, " dBm (as nodes.tx_power_dbm)"))
        {
            c.push(key, format!("{name}: feature {f}: tx_power_dbm = {m}"));
        }
        if let Some(n) = k.antennas
            && !(1..=aru_uav::layout::MAX_NODE_ANTENNAS).contains(&n)
        {
            c.push(
                key,
                format!(
                    "{name}: feature {f}: antennas = {n} is out of range; allowed 1 to {} (as nodes.antennas)",
                    aru_uav::layout::MAX_NODE_ANTENNAS
                ),
            );
        }
        if let Some(m) = k.height_m.and_then(|v| {
            in_range(
                v,
                0.0,
                node_h,
                " m (as nodes.height_m: at least 1 m below uav.min_altitude_m)",
            )
        }) {
            c.push(key, format!("{name}: feature {f}: height_m = {m}"));
        }
    }
    for t in &sc.towers {
        if let Some(m) = t.height_m.and_then(|v| {
            in_range(
                v,
                0.0,
                tower_h,
                " m (as towers.height_m: at least 1 m below uav.min_altitude_m)",
            )
        }) {
            c.push(
                key,
                format!("{name}: feature {}: height_m = {m}", t.feature),
            );
        }
    }
    if !sc.towers.is_empty() {
        return;
    }
    towers_in_area(c, s);
    let h = s.towers.height_m;
    for (i, p) in s.towers.positions_m.iter().enumerate() {
        if let Some(b) = sc.building_at(p[0], p[1])
            && h <= b.height_m
        {
            c.hint(
                "towers.positions_m",
                format!(
                    "entry {i}: the tower at [{}, {}] m stands inside a building of {name} ({} m high) and towers.height_m = {} m is not above its roof",
                    num(p[0]),
                    num(p[1]),
                    num(b.height_m),
                    num(h)
                ),
                "move the tower to the street, or place it in the scene file as a \"tower\" with a height_m above the roof",
            );
        }
    }
}

fn city_rules(valid: &Valid, city: &City) -> Vec<Violation> {
    let mut c = Rules::default();
    let s = valid.spec();
    let sc = &city.scene;
    scene_nodes(&mut c, s, city);
    if s.radio.los_model == LosChoice::Geometric && sc.num_buildings() == 0 {
        c.hint(
            "radio.los_model",
            format!("\"geometric\" needs buildings, and {} has none", city.name),
            "add \"building\" features to the scene file or use radio.los_model = \"corrected\"",
        );
    }
    if s.grid.altitude_levels_m.is_empty() {
        let errors = valid
            .grid_checked()
            .check_on_scene(sc, s.uav.altitude_m, &city.name);
        c.section::<()>(
            "grid",
            if errors.is_empty() {
                Ok(())
            } else {
                Err(errors)
            },
        );
    }
    c.out
}

/// The rules of the fronthaul rate map: its levels cover every altitude flown, and its size
/// (nodes x draws) is one aru-mimo accepts and computes in minutes, not hours. Skipped where a
/// value it needs is itself out of range (already reported).
fn check_map(c: &mut Rules, s: &Spec) {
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
