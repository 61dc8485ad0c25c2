//! The study's parts: each learning part is a built-in sweep specification (`reproduce:PART`,
//! `reproduce-quick:PART`), expanded, run and recorded by the sweep engine exactly as `aru
//! sweep run` does; and the two dynamic-programming studies (a scene where the radio decides
//! the path, the energy-link trade-off), which need no learning. Nothing is built or run here.

use crate::params::{CITY_GEOJSON, ReproduceParams, TUNED_TOML};
use aru_config::{Builder, MethodKind, Origin, Spec};
use aru_experiment::ExperimentError;
use aru_experiment::sweep::{SweepAxis, SweepSpec};
use serde::Serialize;
use toml::Value;

/// The methods of the paper's study (Table I settings).
pub const PAPER_METHODS: [MethodKind; 3] =
    [MethodKind::QLearning, MethodKind::Sarsa, MethodKind::Mdp];
/// Every method (the tuned size study).
pub const ALL_METHODS: [MethodKind; 5] = [
    MethodKind::QLearning,
    MethodKind::Sarsa,
    MethodKind::ExpectedSarsa,
    MethodKind::DoubleQ,
    MethodKind::Mdp,
];
/// The reward forms of Fig. 5.
pub const FORMS: [&str; 2] = ["sigmoid", "inverse-sigmoid"];
/// The main part's rewards: the linear form of the end-to-end rate (the default) and the
/// paper's two forms of the access path loss.
pub const MAIN_FORMS: [(&str, &str); 3] = [
    ("linear", "e2e-rate"),
    ("sigmoid", "access-pl"),
    ("inverse-sigmoid", "access-pl"),
];

/// Which settings a part runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Settings {
    /// Table I of the paper (alpha 0.9, gamma 0.8, epsilon 0.3, all constant).
    TableI,
    /// `configs/tuned.toml` over the configuration.
    Tuned,
}

impl Settings {
    /// The name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Settings::TableI => "Table I",
            Settings::Tuned => "tuned",
        }
    }
}

/// One learning part of the study as a sweep specification: what `aru sweep run
/// reproduce:NAME` runs and what `aru reproduce` runs, through the same expansion, run ids,
/// seeds and records. Its first axis is the part's variable, its last `rl.algo`.
pub struct BuiltinPart {
    /// The part's name.
    pub name: &'static str,
    /// What it shows, in words.
    pub what: &'static str,
    /// Its settings.
    pub settings: Settings,
    /// Its methods, in the order of the sweep's last axis.
    pub methods: Vec<MethodKind>,
    /// A label per variant (step of the first axis).
    pub labels: Vec<String>,
    /// The sweep: the seed (`rl.seed`), the seeds per point (`reproduce.seeds`), the part's
    /// axis, then `rl.algo`.
    pub spec: SweepSpec,
    /// The part's base configuration: the study's base with the part's settings.
    pub base: Builder,
}

/// Prefix of the built-in sweep specifications of `aru reproduce`.
pub const BUILTIN_PREFIX: &str = "reproduce:";
/// Prefix of the built-in specifications of `aru reproduce --quick`.
pub const BUILTIN_QUICK_PREFIX: &str = "reproduce-quick:";

/// The name of part `part`'s built-in sweep specification.
pub fn builtin_name(part: &str, quick: bool) -> String {
    if quick {
        format!("{BUILTIN_QUICK_PREFIX}{part}")
    } else {
        format!("{BUILTIN_PREFIX}{part}")
    }
}

/// The built-in sweep specification `name` (`reproduce:PART` or `reproduce-quick:PART`) over
/// the embedded defaults; `None` if `name` has neither prefix; an error naming the parts if
/// the part is unknown.
pub fn builtin(name: &str) -> Option<Result<BuiltinPart, String>> {
    let (quick, part) = if let Some(p) = name.strip_prefix(BUILTIN_QUICK_PREFIX) {
        (true, p)
    } else {
        (false, name.strip_prefix(BUILTIN_PREFIX)?)
    };
    let parts = match builtin_parts(&Builder::new(), quick) {
        Ok(p) => p,
        Err(e) => return Some(Err(format!("the embedded defaults: {e}"))),
    };
    let names: Vec<&str> = parts.iter().map(|p| p.name).collect();
    Some(parts.into_iter().find(|p| p.name == part).ok_or_else(|| {
        format!(
            "no built-in sweep `{name}`: the parts of aru reproduce are {}",
            names.join(", ")
        )
    }))
}

pub(crate) fn int(v: usize) -> Value {
    Value::Integer(v as i64)
}

pub(crate) fn string(s: &str) -> Value {
    Value::String(s.into())
}

pub(crate) fn cell(a: i64, b: i64) -> Value {
    Value::Array(vec![Value::Integer(a), Value::Integer(b)])
}

fn size_axis(sizes: &[usize]) -> SweepAxis {
    SweepAxis {
        keys: ["grid.cells_x", "grid.cells_y", "grid.start", "grid.goal"]
            .iter()
            .map(|k| k.to_string())
            .collect(),
        values: sizes
            .iter()
            .map(|&n| vec![int(n), int(n), cell(0, 0), cell(-1, -1)])
            .collect(),
    }
}

/// The learning parts of the study over `base` (the defaults with the user's `--config` and
/// `--set`), as sweep specifications; nothing is built or run.
pub fn builtin_parts(base: &Builder, quick: bool) -> Result<Vec<BuiltinPart>, ExperimentError> {
    let valid = base.build()?;
    let s = valid.spec();
    let rp = base.section::<ReproduceParams>("reproduce")?;
    let sc = rp.scale(quick);
    let (episodes, ep_key) = sc.episodes;
    let (tuned_episodes, tuned_key) = sc.tuned_episodes;
    let (nseeds, sizes, t1_sizes) = (sc.seeds, sc.sizes.to_vec(), sc.table_i_sizes.to_vec());
    let mut table1 = base.clone();
    table1.set("rl.episodes", int(episodes), Origin::other(ep_key));
    // Table I's learning settings, explicitly (the embedded defaults solve at gamma = 1): the
    // parts that use them report their gaps against the discounted optimum at 0.8 too.
    for (k, v) in [
        ("rl.alpha", Value::Float(0.9)),
        ("rl.gamma", Value::Float(0.8)),
        ("rl.epsilon", Value::Float(0.3)),
        ("rl.alpha_schedule", string("constant")),
        ("rl.epsilon_schedule", string("constant")),
    ] {
        table1.set(k, v, Origin::other("aru reproduce (Table I)"));
    }
    table1.set(
        "rl.scenario",
        string("grid"),
        Origin::other("aru reproduce"),
    );
    let mut tuned = base.clone();
    tuned.file("configs/tuned.toml (embedded)", TUNED_TOML);
    tuned.set("rl.episodes", int(tuned_episodes), Origin::other(tuned_key));
    tuned.set(
        "rl.scenario",
        string("grid"),
        Origin::other("aru reproduce"),
    );

    // The block city (examples/scenes/city.geojson, embedded): 100 buildings of 14 to 120 m,
    // a no-fly zone across the middle, a tower on a roof and 25 clusters placed by hand; a
    // 10 x 10 grid at 100 m, so that the tallest buildings are obstacles too.
    let mut city = tuned.clone();
    {
        let o = || Origin::other("aru reproduce (city scene)");
        city.set("scene.file", string("examples/scenes/city.geojson"), o());
        city.scene_file_bytes(
            "examples/scenes/city.geojson (embedded)",
            CITY_GEOJSON.as_bytes().to_vec(),
        );
        for (k, v) in [
            ("grid.cells_x", int(10)),
            ("grid.cells_y", int(10)),
            ("grid.start", cell(0, 0)),
            ("grid.goal", cell(-1, -1)),
            ("uav.altitude_m", Value::Float(100.0)),
        ] {
            city.set(k, v, o());
        }
    }

    struct Def {
        name: &'static str,
        what: &'static str,
        settings: Settings,
        methods: Vec<MethodKind>,
        axis: SweepAxis,
        labels: Vec<String>,
    }
    let one = |key: &str, vals: Vec<Value>| SweepAxis::one(key, vals);
    // The paper rule's exact optimum by layers takes about 10 s and 0.9 GB on 5 x 5.
    let paper_sizes: [usize; 2] = if quick { [3, 4] } else { [4, 5] };
    let p3 = PAPER_METHODS.to_vec();
    let defs = vec![
        Def {
            name: "main",
            what: "Table I's settings (gamma = 0.8) on the default grid, the linear reward of the end-to-end rate (chosen here) and the paper's two forms of the access path loss (Fig. 5-7): the sigmoid rewards high loss, the inverse sigmoid low loss with a floor of 0.73 close to a hover's cost of 0.945 of a move. Gaps are given against the undiscounted optimum and against the discounted optimum at 0.8, the objective the methods optimise.",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: SweepAxis {
                keys: vec!["grid.reward".into(), "grid.metric".into()],
                values: MAIN_FORMS
                    .iter()
                    .map(|(f, m)| vec![string(f), string(m)])
                    .collect(),
            },
            labels: MAIN_FORMS
                .iter()
                .map(|(f, m)| match *f {
                    "linear" => format!("linear reward of {m} (chosen here)"),
                    "sigmoid" => format!("paper sigmoid of {m}: rewards high loss"),
                    _ => format!("paper inverse sigmoid of {m}: rewards low loss"),
                })
                .collect(),
        },
        Def {
            name: "gamma",
            what: "Table I's settings with each candidate discount factor (eq. 9).",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: one(
                "rl.gamma",
                s.rl.gamma_candidates
                    .iter()
                    .map(|&g| Value::Float(g))
                    .collect(),
            ),
            labels: s
                .rl
                .gamma_candidates
                .iter()
                .map(|g| format!("gamma = {g}"))
                .collect(),
        },
        Def {
            name: "size-table-i",
            what: "Table I's settings per grid size.",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: size_axis(&t1_sizes),
            labels: t1_sizes.iter().map(|n| format!("{n} x {n}")).collect(),
        },
        Def {
            name: "size-tuned",
            what: "The tuned settings per grid size, all five methods.",
            settings: Settings::Tuned,
            methods: ALL_METHODS.to_vec(),
            axis: size_axis(&sizes),
            labels: sizes.iter().map(|n| format!("{n} x {n}")).collect(),
        },
        Def {
            name: "literal",
            what: "Paper-literal normalisation (none): the reward of the path loss in dB.",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: SweepAxis {
                keys: vec![
                    "grid.reward".into(),
                    "grid.normalisation".into(),
                    "grid.metric".into(),
                ],
                values: FORMS
                    .iter()
                    .map(|f| vec![string(f), string("none"), string("access-pl")])
                    .collect(),
            },
            labels: FORMS
                .iter()
                .map(|f| format!("{f}, normalisation none"))
                .collect(),
        },
        Def {
            name: "paper-rule",
            what: "The paper's reward rule with the paper's sigmoid of the access path loss: exact optimum over (cell, visited set) on 4 x 4 and 5 x 5 (3 x 3 and 4 x 4 with --quick), beside the best cell-stationary policy, the most a tabular learner's greedy policy can reach.",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: SweepAxis {
                keys: [
                    "grid.reward_rule",
                    "grid.reward",
                    "grid.metric",
                    "grid.cells_x",
                    "grid.cells_y",
                    "grid.start",
                    "grid.goal",
                ]
                .iter()
                .map(|k| k.to_string())
                .collect(),
                values: paper_sizes
                    .iter()
                    .map(|&n| {
                        vec![
                            string("paper"),
                            string("sigmoid"),
                            string("access-pl"),
                            int(n),
                            int(n),
                            cell(0, 0),
                            cell(-1, -1),
                        ]
                    })
                    .collect(),
            },
            labels: paper_sizes
                .iter()
                .map(|n| format!("paper rule, {n} x {n}"))
                .collect(),
        },
        Def {
            name: "updown",
            what: "Scenario 2, the up/down MDP.",
            settings: Settings::TableI,
            methods: p3,
            axis: one("rl.scenario", vec![string("updown")]),
            labels: vec!["scenario 2".into()],
        },
        Def {
            name: "city",
            what: "The block city of examples/scenes/city.geojson (100 buildings of 14 to 120 m, a no-fly zone over x 160-240 m, y 80-320 m, a tower on a roof, 25 clusters placed by hand) on a 10 x 10 grid at 100 m with the tuned settings: cells in the zone or in a building at least 100 m tall cannot be entered (a move into one is a bump), distances are shortest paths on the free cells, and the exact optimum is DP's on that model. With geometric LoS each link is LoS unless a building's prism cuts it; with the probabilistic (corrected) model the buildings only block cells.",
            settings: Settings::Tuned,
            methods: vec![
                MethodKind::Mdp,
                MethodKind::QLearning,
                MethodKind::ExpectedSarsa,
                MethodKind::Sarsa,
            ],
            axis: one(
                "radio.los_model",
                vec![string("geometric"), string("corrected")],
            ),
            labels: vec![
                "geometric LoS".into(),
                "probabilistic LoS (corrected)".into(),
            ],
        },
    ];
    let mut parts = Vec::new();
    for d in defs {
        let b = if d.name == "city" {
            &city
        } else if d.settings == Settings::Tuned {
            &tuned
        } else {
            &table1
        };
        parts.push(BuiltinPart {
            name: d.name,
            what: d.what,
            settings: d.settings,
            spec: SweepSpec {
                name: builtin_name(d.name, quick),
                seed: s.rl.seed,
                seeds: nseeds,
                config: None,
                set: Vec::new(),
                base: None,
                axes: vec![
                    d.axis,
                    SweepAxis::one("rl.algo", d.methods.iter().map(|m| string(m.name()))),
                ],
            },
            methods: d.methods,
            labels: d.labels,
            base: b.clone(),
        });
    }
    Ok(parts)
}

/// The energy weights of the trade-off: from just above the weight below which hovering
/// over the best cell would pay (the link weight 0.5 over a hover's 0.945 of a move: 0.53),
/// to 4.
pub const PARETO_WEIGHTS: [f64; 9] = [0.55, 0.6, 0.7, 0.8, 1.0, 1.25, 1.5, 2.0, 4.0];

/// The sub-region environment map of the radio scenes: the bottom row of sub-regions
/// `highrise-urban`, the rest `suburban`.
fn radio_environment_map(spec: &Spec) -> Value {
    let nx = (spec.area.x_m / spec.area.subregion_x_m).ceil().max(1.0) as usize;
    let ny = (spec.area.y_m / spec.area.subregion_y_m).ceil().max(1.0) as usize;
    Value::Array(
        (0..nx * ny)
            .map(|i| string(if i < nx { "highrise-urban" } else { "suburban" }))
            .collect(),
    )
}

/// A dynamic-programming study point: a label, its energy weight, its configuration.
pub struct DpCaseDef {
    /// Label.
    pub label: String,
    /// The energy weight.
    pub energy_weight: f64,
    /// The configuration.
    pub base: Builder,
}

/// The DP studies over `base`: a 10 x 10 grid over the base area with the bottom row of
/// sub-regions in highrise-urban and the end-to-end rate as the metric, gamma = 1 (the markov
/// rule is a proper shortest-path problem): the scene where the radio decides (A = (0, 0),
/// B = (9, 9), energy weight 1), and the energy-link trade-off (B = (9, 0), one case per
/// energy weight of [`PARETO_WEIGHTS`]).
pub fn dp_cases(base: &Builder) -> Result<(DpCaseDef, Vec<DpCaseDef>), ExperimentError> {
    let valid = base.build()?;
    let mut radio_base = base.clone();
    let o = || Origin::other("aru reproduce (radio scene)");
    for (k, v) in [
        ("rl.scenario", string("grid")),
        ("rl.algo", string("mdp")),
        ("rl.gamma", Value::Float(1.0)),
        ("rl.episodes", int(1)),
        ("rl.eval_every", int(0)),
        ("grid.reward_rule", string("markov")),
        ("grid.cells_x", int(10)),
        ("grid.cells_y", int(10)),
        ("grid.metric", string("e2e-rate")),
        ("grid.reward", string("linear")),
        ("grid.normalisation", string("minmax")),
        ("grid.landing_bonus", Value::Float(0.0)),
        ("grid.altitude_levels_m", Value::Array(vec![])),
        ("radio.environment_map", radio_environment_map(valid.spec())),
    ] {
        radio_base.set(k, v, o());
    }
    let mut rb = radio_base.clone();
    rb.set("grid.start", cell(0, 0), o());
    rb.set("grid.goal", cell(9, 9), o());
    rb.set("grid.energy_weight", Value::Float(1.0), o());
    let radio = DpCaseDef {
        label: "radio decides".into(),
        energy_weight: 1.0,
        base: rb.clone(),
    };
    let mut pareto = Vec::new();
    for &w in &PARETO_WEIGHTS {
        let mut pb = radio_base.clone();
        pb.set("grid.start", cell(0, 0), o());
        pb.set("grid.goal", cell(9, 0), o());
        pb.set("grid.energy_weight", Value::Float(w), o());
        pareto.push(DpCaseDef {
            label: format!("energy weight {w}"),
            energy_weight: w,
            base: pb,
        });
    }
    Ok((radio, pareto))
}

/// The fronthaul transmit power of the relay study's limited fronthaul, dBm: at 150 m the
/// fronthaul is the bottleneck over about half of the radio scene.
pub const RELAY_LIMITED_TX_DBM: f64 = 14.0;

/// The fronthaul transmit power at which the relay study's fronthaul never binds, dBm.
pub const RELAY_FREE_TX_DBM: f64 = 40.0;

/// The relay study: the radio scene of [`dp_cases`] (A = (0, 0), B = (9, 9)) with the
/// fronthaul at [`RELAY_LIMITED_TX_DBM`] and at [`RELAY_FREE_TX_DBM`], where it never binds.
pub fn relay_cases(base: &Builder) -> Result<[DpCaseDef; 2], ExperimentError> {
    let (radio, _) = dp_cases(base)?;
    let o = || Origin::other("aru reproduce (relay study)");
    let case = |tx: f64, label: &str| {
        let mut b = radio.base.clone();
        b.set("uav.tx_power_dbm", Value::Float(tx), o());
        DpCaseDef {
            label: label.into(),
            energy_weight: radio.energy_weight,
            base: b,
        }
    };
    Ok([
        case(RELAY_LIMITED_TX_DBM, "fronthaul-limited relay"),
        case(RELAY_FREE_TX_DBM, "fronthaul never binding"),
    ])
}
