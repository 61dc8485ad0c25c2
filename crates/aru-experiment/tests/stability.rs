//! Value stability (rand's style): exact values of a few seeded outputs, so that a refactor
//! cannot change results silently. If a change is meant to alter them (a new random stream,
//! a model fix), update the numbers in the same commit and say why in its message. (Updated
//! when the default reward rule became `markov`: link reward minus the step's energy cost; and
//! when the default reward became the linear form of the end-to-end rate with a crash penalty;
//! and when that rate came from the path-loss and rate tables, ~1e-12 off the formula.)

use aru_config::{MethodKind, load};
use aru_experiment::link::{CapacityParams, capacity};
use aru_experiment::method::method;
use aru_experiment::rng::{Stream, stream_rng};
use aru_experiment::{Setup, run_one};
use aru_rl::Env;
use aru_uav::scenario::ScenarioKind;

fn setup(kind: ScenarioKind) -> Setup {
    let valid = load(&[], &[]).expect("the defaults load");
    Setup::new(&valid, kind, 20).expect("the default setup")
}

/// The first rewards of the default gridworld for seed 1 (learning stream), flying east,
/// north, east, north, west, south.
#[test]
fn gridworld_rewards_for_seed_1() {
    let s = setup(ScenarioKind::Grid);
    let mut w = s.world.clone();
    let mut rng = stream_rng(1, Stream::Learning);
    w.reset(&mut rng);
    let rewards: Vec<f64> = [2, 0, 2, 0, 3, 1]
        .iter()
        .map(|&a| w.step(a, &mut rng).reward)
        .collect();
    println!("{rewards:?}");
    assert_eq!(rewards, PINNED_GRID_REWARDS);
}

/// The first episode returns of Q-learning and SARSA on the default gridworld, seed 1.
#[test]
fn first_returns_of_q_learning_and_sarsa() {
    let s = setup(ScenarioKind::Grid);
    for (m, pinned) in [
        (MethodKind::QLearning, PINNED_Q_RETURNS),
        (MethodKind::Sarsa, PINNED_SARSA_RETURNS),
    ] {
        let r = run_one(&s, method(m).as_ref(), 1, &|| {}).expect("runs");
        let g: Vec<f64> = r.episodes.iter().take(3).map(|e| e.return_).collect();
        println!("{}: {g:?}", m.name());
        assert_eq!(g, pinned, "{}", m.name());
    }
}

/// The ergodic capacity of the 2 x 2 Rayleigh channel at 0, 10 and 20 dB, 2000 draws, seed 1.
#[test]
fn capacity_estimate() {
    let valid = load(
        &[],
        &[
            "mimo.trials=2000".into(),
            "mimo.snr_db=[0.0, 10.0, 20.0]".into(),
            "mimo.channel=rayleigh".into(),
        ],
    )
    .expect("config");
    let out = capacity(
        &valid,
        &CapacityParams {
            nt: Some(2),
            nr: Some(2),
            water_filling: false,
        },
    )
    .expect("capacity");
    let c: Vec<f64> = out.rows.iter().map(|r| r.ergodic_bps_hz).collect();
    println!("{c:?}");
    assert_eq!(c, PINNED_CAPACITY);
}

const PINNED_GRID_REWARDS: [f64; 6] = [
    -0.5542351424084521,
    -0.5366920035593454,
    -0.5676982045125172,
    -0.5015023472329441,
    -0.5364281960050938,
    -0.629928332469482,
];
const PINNED_Q_RETURNS: [f64; 3] = [-37.87761667386383, -204.48343395609788, -27.786513256921204];
const PINNED_SARSA_RETURNS: [f64; 3] =
    [-204.68800036844988, -33.268683528562214, -8.94488743698681];
const PINNED_CAPACITY: [f64; 3] = [1.663203286320889, 5.5038082744986285, 11.214521902058634];
