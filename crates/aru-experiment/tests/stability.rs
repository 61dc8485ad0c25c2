//! Value stability (rand's style): exact values of a few seeded outputs, so that a refactor
//! cannot change results silently. If a change is meant to alter them (a new random stream,
//! a model fix), update the numbers in the same commit and say why in its message.

use aru_experiment::link::{CapacityParams, capacity};
use aru_experiment::method::method;
use aru_experiment::rng::{Stream, stream_rng};
use aru_experiment::{MethodKind, ScenarioKind, Setup, load, run_one};
use aru_rl::Env;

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
    0.7146101576719746,
    0.5888317341160665,
    0.7310585786300049,
    0.5002499999791666,
    0.586796116017733,
    -1.0,
];
const PINNED_Q_RETURNS: [f64; 3] = [1.8490118382415317, 2.952947723123064, 5.459661210882604];
const PINNED_SARSA_RETURNS: [f64; 3] = [-1.7061362686458503, 3.673214661280695, 4.460365831183213];
const PINNED_CAPACITY: [f64; 3] = [1.663203286320889, 5.5038082744986285, 11.214521902058634];
