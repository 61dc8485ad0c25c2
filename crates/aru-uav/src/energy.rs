//! Propulsion power and flight energy of the rotary-wing UAV (docs/model.md §9; beyond the paper).
//!
//! Zeng, Xu and Zhang, "Energy minimization for wireless communication with rotary-wing UAV",
//! IEEE TWC 2019, eq. 12:
//!
//! `P(V) = P0 (1 + 3 V^2 / U_tip^2) + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^{1/2}
//!        + (1/2) d0 rho s A V^3`
//!
//! (blade profile, induced and parasite power). The induced bracket `sqrt(1 + x^2) - x`,
//! `x = V^2 / (2 v0^2)`, is evaluated as `1 / (sqrt(1 + x^2) + x)`, equal in exact arithmetic
//! and free of cancellation at high speed. The maximum-endurance speed (least power) and the
//! maximum-range speed (least energy per metre, `P(V)/V`) are found numerically: a coarse scan
//! over `(0, U_tip]` brackets the minimum, bisection on the analytic derivative's sign refines
//! it to 1e-9 m/s.

use aru_params::{Checks, FieldError, Section};
use serde::{Deserialize, Serialize};

/// The rotary-wing power model (`[energy]`; its defaults are Zeng et al.'s parameter set).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerModel {
    /// Blade profile power in hover `P0`, W.
    pub p0_w: f64,
    /// Induced power in hover `Pi`, W.
    pub pi_w: f64,
    /// Rotor blade tip speed `U_tip`, m/s.
    pub u_tip_mps: f64,
    /// Mean rotor induced velocity in hover `v0`, m/s.
    pub v0_mps: f64,
    /// Fuselage drag ratio `d0`.
    pub d0: f64,
    /// Air density `rho`, kg/m^3.
    pub rho_kg_m3: f64,
    /// Rotor solidity `s`.
    pub solidity: f64,
    /// Rotor disc area `A`, m^2.
    pub rotor_area_m2: f64,
    /// Aircraft weight `W`, N: a climb of `dh` needs `W dh` of work beyond hovering.
    pub weight_n: f64,
    /// Vertical speed of climbs and descents, m/s *(chosen here)*.
    pub climb_speed_mps: f64,
}

/// Length, time and energy of a flight along a path: horizontal legs at the cruise speed,
/// climbs and descents at [`PowerModel::climb_speed_mps`], and a zero-length step (a bump
/// into the boundary) as hovering for one step's time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Flight {
    /// Path length (sum of 3-D segment lengths), m.
    pub length_m: f64,
    /// Flight time `length / V`, s.
    pub time_s: f64,
    /// Propulsion energy `P(V) * time`, J.
    pub energy_j: f64,
}

/// Slots of a [`FlightMeter`]'s move cache.
const MOVE_SLOTS: usize = 8;

/// A flight accumulated move by move along the cell centres (what an environment reports
/// after each step): equal to [`PowerModel::flight`] of the same path, the same terms summed
/// in the same order. The last few distinct moves are cached, keyed by the exact bits of the
/// displacement (the move's cost depends on nothing else), so a gridworld, which has a
/// handful of distinct moves, evaluates the power model a handful of times, not once per step.
#[derive(Debug, Clone)]
pub struct FlightMeter {
    power: PowerModel,
    speed_mps: f64,
    hover_time_s: f64,
    so_far: Flight,
    keys: [[u64; 3]; MOVE_SLOTS],
    values: [(f64, f64, f64); MOVE_SLOTS],
    len: usize,
    next: usize,
}

impl FlightMeter {
    /// A meter for a UAV flying at `speed_mps` whose steps that go nowhere hover
    /// `hover_time_s`.
    pub fn new(power: PowerModel, speed_mps: f64, hover_time_s: f64) -> Self {
        Self {
            power,
            speed_mps,
            hover_time_s,
            so_far: Flight {
                length_m: 0.0,
                time_s: 0.0,
                energy_j: 0.0,
            },
            keys: [[0; 3]; MOVE_SLOTS],
            values: [(0.0, 0.0, 0.0); MOVE_SLOTS],
            len: 0,
            next: 0,
        }
    }

    /// A new flight (the cache is kept).
    pub fn reset(&mut self) {
        self.so_far = Flight {
            length_m: 0.0,
            time_s: 0.0,
            energy_j: 0.0,
        };
    }

    /// Adds the move from the centre `a` to the centre `b`.
    #[inline]
    pub fn add(&mut self, a: [f64; 3], b: [f64; 3]) {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let key = [d[0].to_bits(), d[1].to_bits(), d[2].to_bits()];
        let (l, t, e) = match self.keys[..self.len].iter().position(|k| *k == key) {
            Some(i) => self.values[i],
            None => {
                let length_m = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let (energy_j, time_s) =
                    self.power
                        .step_energy_j(a, b, self.speed_mps, self.hover_time_s);
                let v = (length_m, time_s, energy_j);
                let i = self.next;
                self.keys[i] = key;
                self.values[i] = v;
                self.len = (self.len + 1).min(MOVE_SLOTS);
                self.next = (i + 1) % MOVE_SLOTS;
                v
            }
        };
        self.so_far.length_m += l;
        self.so_far.time_s += t;
        self.so_far.energy_j += e;
    }

    /// The flight so far.
    pub fn flight(&self) -> Flight {
        self.so_far
    }
}

/// Points of the coarse scan that brackets a minimum.
const SCAN_POINTS: usize = 2000;
/// Golden-section stopping width, m/s.
const SPEED_TOL_MPS: f64 = 1e-9;

impl Section for PowerModel {
    type Checked = ();
    /// Every parameter finite and in its range: `P0, Pi, d0, rho, s, A, W >= 0`, `U_tip, v0,
    /// climb speed > 0`.
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.range("p0_w", self.p0_w, 0.0, 1.0e5, " W");
        c.range("pi_w", self.pi_w, 0.0, 1.0e5, " W");
        c.positive("u_tip_mps", self.u_tip_mps, " m/s");
        c.positive("v0_mps", self.v0_mps, " m/s");
        c.range("d0", self.d0, 0.0, 100.0, "");
        c.range("rho_kg_m3", self.rho_kg_m3, 0.0, 100.0, " kg/m^3");
        c.range("solidity", self.solidity, 0.0, 1.0, "");
        c.range("rotor_area_m2", self.rotor_area_m2, 0.0, 1.0e3, " m^2");
        c.range("weight_n", self.weight_n, 0.0, 1.0e6, " N");
        c.positive("climb_speed_mps", self.climb_speed_mps, " m/s");
        c.finish(|| ())
    }
}

impl PowerModel {
    /// Propulsion power at horizontal speed `speed_mps` (its magnitude), W.
    pub fn power_w(&self, speed_mps: f64) -> f64 {
        let v = speed_mps.abs();
        let v2 = v * v;
        let blade = self.p0_w * (1.0 + 3.0 * v2 / (self.u_tip_mps * self.u_tip_mps));
        let x = v2 / (2.0 * self.v0_mps * self.v0_mps);
        let induced = self.pi_w * (1.0 / ((1.0 + x * x).sqrt() + x)).sqrt();
        let parasite = 0.5 * self.d0 * self.rho_kg_m3 * self.solidity * self.rotor_area_m2 * v2 * v;
        blade + induced + parasite
    }

    /// `dP/dV` at `speed_mps >= 0`, W/(m/s) (analytic).
    pub fn dpower_w_per_mps(&self, speed_mps: f64) -> f64 {
        let v = speed_mps.abs();
        let v02 = self.v0_mps * self.v0_mps;
        let x = v * v / (2.0 * v02);
        let root = (1.0 + x * x).sqrt();
        let g = 1.0 / (root + x);
        let blade = 6.0 * self.p0_w * v / (self.u_tip_mps * self.u_tip_mps);
        let induced = -self.pi_w * g.sqrt() * v / (2.0 * v02 * root);
        let parasite = 1.5 * self.d0 * self.rho_kg_m3 * self.solidity * self.rotor_area_m2 * v * v;
        blade + induced + parasite
    }

    /// Hover power `P0 + Pi`, W.
    pub fn hover_power_w(&self) -> f64 {
        self.power_w(0.0)
    }

    /// Energy per metre `P(V) / V` at `speed_mps > 0`, J/m (infinite at 0).
    pub fn energy_per_m_j(&self, speed_mps: f64) -> f64 {
        self.power_w(speed_mps) / speed_mps.abs()
    }

    /// The maximum-endurance speed (least power) in `[0, U_tip]`, m/s.
    pub fn max_endurance_speed_mps(&self) -> f64 {
        minimise(
            |v| self.power_w(v),
            |v| self.dpower_w_per_mps(v),
            0.0,
            self.u_tip_mps,
        )
    }

    /// The maximum-range speed (least energy per metre) in `(0, U_tip]`, m/s.
    pub fn max_range_speed_mps(&self) -> f64 {
        // d(P/V)/dV = (V P'(V) - P(V)) / V^2: the sign of V P' - P.
        minimise(
            |v| self.energy_per_m_j(v),
            |v| v * self.dpower_w_per_mps(v) - self.power_w(v),
            self.u_tip_mps / SCAN_POINTS as f64,
            self.u_tip_mps,
        )
    }

    /// Energy of hovering for `time_s`, J.
    pub fn hover_energy_j(&self, time_s: f64) -> f64 {
        self.hover_power_w() * time_s
    }

    /// Energy of a climb of `dh_m` (> 0) at the climb speed: the work `W dh` plus hovering for
    /// the climb's time, J.
    pub fn climb_energy_j(&self, dh_m: f64) -> f64 {
        self.weight_n * dh_m + self.hover_energy_j(dh_m / self.climb_speed_mps)
    }

    /// Energy of a descent of `dh_m` (> 0) at the climb speed: hovering for its time, J.
    pub fn descent_energy_j(&self, dh_m: f64) -> f64 {
        self.hover_energy_j(dh_m / self.climb_speed_mps)
    }

    /// Energy and time of one step from `a` to `b` (`[x_m, y_m, h_m]`): the horizontal leg at
    /// `speed_mps`, then the climb or descent; a step that goes nowhere hovers for
    /// `hover_time_s`. `(energy_j, time_s)`.
    pub fn step_energy_j(
        &self,
        a: [f64; 3],
        b: [f64; 3],
        speed_mps: f64,
        hover_time_s: f64,
    ) -> (f64, f64) {
        let dx = b[0] - a[0];
        let dy = b[1] - a[1];
        let dh = b[2] - a[2];
        let horizontal = (dx * dx + dy * dy).sqrt();
        if horizontal == 0.0 && dh == 0.0 {
            return (self.hover_energy_j(hover_time_s), hover_time_s);
        }
        let mut energy = 0.0;
        let mut time = 0.0;
        if horizontal > 0.0 {
            time += horizontal / speed_mps;
            energy += self.power_w(speed_mps) * horizontal / speed_mps;
        }
        if dh > 0.0 {
            time += dh / self.climb_speed_mps;
            energy += self.climb_energy_j(dh);
        } else if dh < 0.0 {
            time += -dh / self.climb_speed_mps;
            energy += self.descent_energy_j(-dh);
        }
        (energy, time)
    }

    /// Length, time and energy of a flight through `path_m` (`[x_m, y_m, h_m]` points) at
    /// cruise speed `speed_mps`, each zero-length step hovering for `hover_time_s`; a speed
    /// that is not positive gives infinite time and energy.
    pub fn flight(&self, path_m: &[[f64; 3]], speed_mps: f64, hover_time_s: f64) -> Flight {
        let length_m: f64 = path_m
            .windows(2)
            .map(|w| {
                let d = [w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .sum();
        if speed_mps.is_nan() || speed_mps <= 0.0 {
            return Flight {
                length_m,
                time_s: f64::INFINITY,
                energy_j: f64::INFINITY,
            };
        }
        let (mut energy_j, mut time_s) = (0.0, 0.0);
        for w in path_m.windows(2) {
            let (e, t) = self.step_energy_j(w[0], w[1], speed_mps, hover_time_s);
            energy_j += e;
            time_s += t;
        }
        Flight {
            length_m,
            time_s,
            energy_j,
        }
    }
}

/// Minimises `f` on `[lo, hi]` given the sign of its derivative `df`: a scan of
/// `SCAN_POINTS + 1` points brackets the least value, bisection on `df` refines it to
/// `SPEED_TOL_MPS`. Comparing values (golden section) cannot locate a flat minimum better than
/// about `sqrt(f_eps)`, here ~1e-6 m/s; the derivative's sign can. If the least scanned value
/// is at an end of the interval with `df` pointing outward, that end is the minimum.
fn minimise<F: Fn(f64) -> f64, D: Fn(f64) -> f64>(f: F, df: D, lo: f64, hi: f64) -> f64 {
    let step = (hi - lo) / SCAN_POINTS as f64;
    let at = |i: usize| lo + step * i as f64;
    let mut best = 0;
    let mut best_f = f64::INFINITY;
    for i in 0..=SCAN_POINTS {
        let y = f(at(i));
        if y < best_f {
            best_f = y;
            best = i;
        }
    }
    let (mut a, mut b) = (at(best.saturating_sub(1)), at((best + 1).min(SCAN_POINTS)));
    if df(a) >= 0.0 {
        return a;
    }
    if df(b) <= 0.0 {
        return b;
    }
    for _ in 0..200 {
        if b - a <= SPEED_TOL_MPS {
            break;
        }
        let m = 0.5 * (a + b);
        if df(m) < 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Zeng, Xu and Zhang's parameter set (IEEE TWC 2019, Table I), the published values these
    /// tests check against (the configuration's `[energy]` defaults are the same set).
    fn zeng() -> PowerModel {
        PowerModel {
            p0_w: 79.86,
            pi_w: 88.63,
            u_tip_mps: 120.0,
            v0_mps: 4.03,
            d0: 0.6,
            rho_kg_m3: 1.225,
            solidity: 0.05,
            rotor_area_m2: 0.503,
            weight_n: 20.0,
            climb_speed_mps: 5.0,
        }
    }

    #[test]
    fn power_at_5_mps() {
        assert!((zeng().power_w(5.0) - 143.6135).abs() < 1e-4);
    }

    #[test]
    fn hover_power_is_p0_plus_pi_exactly() {
        let m = zeng();
        assert_eq!(m.hover_power_w(), 79.86 + 88.63);
        assert_eq!(m.power_w(0.0), m.p0_w + m.pi_w);
    }

    #[test]
    fn power_at_20_mps_by_hand() {
        // V = 20: blade 79.86 (1 + 3*400/14400) = 79.86 * 1.083333... = 86.515;
        // x = 400 / (2 * 16.2409) = 12.3145885; sqrt(1 + x^2) - x = 0.0405355;
        // induced 88.63 * sqrt(0.0405355) = 17.84427;
        // parasite 0.5 * 0.6 * 1.225 * 0.05 * 0.503 * 8000 = 73.941; total 178.3003 W.
        let m = zeng();
        let blade: f64 = 79.86 * (1.0 + 3.0 * 400.0 / 14400.0);
        let x = 400.0 / (2.0 * 4.03f64.powi(2));
        let induced = 88.63 * ((1.0 + x * x).sqrt() - x).sqrt();
        let parasite: f64 = 0.5 * 0.6 * 1.225 * 0.05 * 0.503 * 8000.0;
        assert!((blade - 86.515).abs() < 1e-9);
        assert!((parasite - 73.941).abs() < 1e-9);
        assert!((induced - 17.84427).abs() < 1e-5, "{induced}");
        let p = m.power_w(20.0);
        assert!((p - (blade + induced + parasite)).abs() < 1e-9, "{p}");
        assert!((p - 178.30027).abs() < 1e-5, "{p}");
        assert_eq!(m.power_w(-20.0), p);
    }

    fn brute_argmin<F: Fn(f64) -> f64>(f: F, lo: f64, hi: f64, n: usize) -> f64 {
        (0..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .min_by(|a, b| f(*a).total_cmp(&f(*b)))
            .unwrap()
    }

    #[test]
    fn optimum_speeds_match_a_fine_scan_and_zero_derivative() {
        let m = zeng();
        let ve = m.max_endurance_speed_mps();
        let vr = m.max_range_speed_mps();
        // A brute-force scan at 1e-4 m/s resolution over [0, 40].
        let be = brute_argmin(|v| m.power_w(v), 0.0, 40.0, 400_000);
        let br = brute_argmin(|v| m.energy_per_m_j(v), 1e-3, 40.0, 400_000);
        assert!((ve - be).abs() < 2e-4, "{ve} {be}");
        assert!((vr - br).abs() < 2e-4, "{vr} {br}");
        // Derivatives (central differences) vanish.
        let h = 1e-4;
        let dp = (m.power_w(ve + h) - m.power_w(ve - h)) / (2.0 * h);
        let de = (m.energy_per_m_j(vr + h) - m.energy_per_m_j(vr - h)) / (2.0 * h);
        assert!(dp.abs() < 1e-5, "dP/dV = {dp}");
        assert!(de.abs() < 1e-6, "d(P/V)/dV = {de}");
        // Zeng et al. (2019) quote V_me ~ 10.2 m/s and V_mr ~ 18.3 m/s for these parameters
        // (recalled from the paper's power-versus-speed figure; its text was not available to
        // check here). P(5 m/s) = 143.6 W, as a third-party implementation also tabulates.
        assert!((ve - 10.2).abs() < 0.1, "{ve}");
        assert!((vr - 18.3).abs() < 0.1, "{vr}");
        assert!(vr > ve);
        // The range speed is where the tangent from the origin touches P(V): P'(V) = P(V)/V.
        let dpr = (m.power_w(vr + h) - m.power_w(vr - h)) / (2.0 * h);
        assert!((dpr - m.power_w(vr) / vr).abs() < 1e-4);
    }

    #[test]
    fn analytic_derivative_matches_central_differences() {
        let m = zeng();
        for v in [0.5, 3.0, 10.0, 18.0, 30.0, 60.0] {
            let h = 1e-5;
            let num = (m.power_w(v + h) - m.power_w(v - h)) / (2.0 * h);
            assert!((m.dpower_w_per_mps(v) - num).abs() < 1e-5, "{v}");
        }
        assert_eq!(m.dpower_w_per_mps(0.0), 0.0);
    }

    #[test]
    fn a_pure_blade_model_is_minimised_at_hover() {
        let m = PowerModel {
            pi_w: 0.0,
            d0: 0.0,
            ..zeng()
        };
        assert_eq!(m.max_endurance_speed_mps(), 0.0);
        // P/V = P0/V + 3 P0 V / U^2: minimum at V = U / sqrt(3).
        assert!((m.max_range_speed_mps() - 120.0 / 3f64.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn flight_along_a_path() {
        let m = zeng();
        let path = [
            [0.0, 0.0, 150.0],
            [300.0, 400.0, 150.0],
            [300.0, 400.0, 270.0],
        ];
        // 500 m at 20 m/s (25 s), then a climb of 120 m at 5 m/s (24 s): W dh = 20 N x 120 m
        // of work plus 24 s of hover power.
        let f = m.flight(&path, 20.0, 4.0);
        assert!((f.length_m - 620.0).abs() < 1e-12);
        assert!((f.time_s - 49.0).abs() < 1e-12);
        let want = 25.0 * m.power_w(20.0) + 2400.0 + 24.0 * m.hover_power_w();
        assert!((f.energy_j - want).abs() < 1e-9, "{} {want}", f.energy_j);
        // The same climb down costs only the hover power; a step in place hovers 4 s.
        let down = [[0.0, 0.0, 270.0], [0.0, 0.0, 150.0], [0.0, 0.0, 150.0]];
        let f = m.flight(&down, 20.0, 4.0);
        assert!((f.time_s - 28.0).abs() < 1e-12);
        assert!((f.energy_j - 28.0 * m.hover_power_w()).abs() < 1e-9);
        assert_eq!(
            m.flight(&path[..1], 20.0, 4.0),
            Flight {
                length_m: 0.0,
                time_s: 0.0,
                energy_j: 0.0
            }
        );
        assert_eq!(m.flight(&path, 0.0, 4.0).energy_j, f64::INFINITY);
        assert_eq!(m.flight(&path, f64::NAN, 4.0).time_s, f64::INFINITY);
    }

    #[test]
    fn the_meter_sums_the_flights_terms_in_order() {
        let m = zeng();
        let path = [
            [0.0, 0.0, 150.0],
            [80.0, 0.0, 150.0],
            [80.0, 0.0, 150.0],
            [80.0, 80.0, 200.0],
            [160.0, 80.0, 200.0],
            [160.0, 80.0, 100.0],
            [240.0, 80.0, 100.0],
            [240.0, 0.0, 100.0],
            [320.0, 0.0, 100.0],
            [400.0, 0.0, 100.0],
        ];
        let mut meter = FlightMeter::new(m, 20.0, 4.0);
        for w in path.windows(2) {
            meter.add(w[0], w[1]);
        }
        // Bit for bit: the same terms in the same order, cached or not.
        assert_eq!(meter.flight(), m.flight(&path, 20.0, 4.0));
        meter.reset();
        assert_eq!(meter.flight().energy_j, 0.0);
    }

    #[test]
    fn check_names_the_parameter() {
        assert_eq!(zeng().check(), Ok(()));
        let e = PowerModel {
            v0_mps: 0.0,
            ..zeng()
        }
        .check()
        .unwrap_err();
        assert_eq!(e[0].field, "v0_mps");
        assert_eq!(e[0].message, "0 must be a finite number > 0 m/s");
        let e = PowerModel {
            rho_kg_m3: f64::NAN,
            ..zeng()
        }
        .check()
        .unwrap_err();
        assert_eq!(e[0].field, "rho_kg_m3");
    }
}
