//! The receiver study of `aru link ber` as a library: the MLP-vs-LMMSE findings, the swept
//! amplifier parameter, the closed-form AWGN oracle.

use aru_config::load;
use aru_experiment::link::{BerParams, MlpVerdict, ber, mlp_findings};

fn config(sets: &[&str]) -> aru_config::Valid {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load(&[], &sets).expect("config")
}

const SMALL: [&str; 5] = [
    "mimo.snr_db=[5.0, 25.0]",
    "mimo.frames=3",
    "mimo.symbols=1500",
    "mimo.pilots=256",
    "mimo.mlp_epochs=20",
];

/// `mlp_findings` runs only LMMSE and the MLP, yet finds what the full study finds: the MLP's
/// decisions do not depend on which other receivers run.
#[test]
fn mlp_findings_are_those_of_the_full_study() {
    let mut sets = SMALL.to_vec();
    sets.push("mimo.input_backoff_db=[0.0, 6.0]");
    let v = config(&sets);
    let f = mlp_findings(&v).unwrap();
    let full = ber(&v, BerParams::default()).unwrap();
    let from_full: Vec<_> = full
        .summary
        .points
        .iter()
        .map(|p| p.mlp_vs_lmmse.clone().unwrap())
        .collect();
    assert_eq!(f, from_full);
    assert_eq!(f.len(), 4);
    for x in &f {
        assert_eq!(x.against, "lmmse");
        assert_eq!(x.frames, 3);
        let [lo, hi] = x.ci95.unwrap();
        let want = if hi < 0.0 {
            MlpVerdict::Better
        } else if lo > 0.0 {
            MlpVerdict::Worse
        } else {
            MlpVerdict::NotResolved
        };
        assert_eq!(x.verdict, want);
        assert!(x.finding.contains("paired over 3 frames"), "{}", x.finding);
        assert!(x.finding.contains("rapp back-off"), "{}", x.finding);
    }
    assert_eq!(
        full.summary.mlp_findings,
        f.iter().map(|x| x.finding.clone()).collect::<Vec<_>>()
    );
}

#[test]
fn one_frame_cannot_resolve_and_says_why() {
    let mut sets = SMALL.to_vec();
    sets[1] = "mimo.frames=1";
    sets.push("mimo.snr_db=[10.0]");
    let f = mlp_findings(&config(&sets)).unwrap();
    assert_eq!(f.len(), 1);
    assert_eq!(f[0].verdict, MlpVerdict::NotResolved);
    assert!(f[0].ci95.is_none());
    assert!(
        f[0].finding.contains("needs at least 2"),
        "{}",
        f[0].finding
    );
}

/// Each amplifier form sweeps the parameter it uses, and only that one.
#[test]
fn points_sweep_the_parameter_the_amplifier_uses() {
    let base = [
        "mimo.snr_db=[10.0]",
        "mimo.frames=1",
        "mimo.symbols=200",
        "mimo.receivers=[\"lmmse\"]",
        "mimo.beta=[0.0, -0.1, -0.2]",
        "mimo.input_backoff_db=[0.0, 3.0]",
    ];
    for (nl, swept, n) in [
        ("rapp", Some("mimo.input_backoff_db"), 2),
        ("third-order", Some("mimo.beta"), 3),
        ("none", None, 1),
    ] {
        let mut sets = base.to_vec();
        let key = format!("mimo.nonlinearity=\"{nl}\"");
        sets.push(&key);
        let s = ber(&config(&sets), BerParams::default()).unwrap().summary;
        assert_eq!(s.swept, swept, "{nl}");
        assert_eq!(s.points.len(), n, "{nl}");
        for p in &s.points {
            assert_eq!(p.beta.is_some(), nl == "third-order", "{nl}");
            assert_eq!(p.input_backoff_db.is_some(), nl == "rapp", "{nl}");
        }
    }
}

/// The AWGN closed form is offered exactly where the chain is linear: QPSK through Rapp
/// without UAV noise (a constant-modulus input is only scaled, and the relay gain undoes it),
/// not with UAV noise (the amplifier then compresses the noisy sample); and the SER matches it.
#[test]
fn the_awgn_closed_form_only_where_the_chain_is_linear() {
    let sets = |noise: &str| {
        vec![
            "mimo.channel=\"awgn\"".to_string(),
            "nodes.antennas=1".into(),
            "uav.rx_antennas=1".into(),
            "towers.array_rows=1".into(),
            "towers.array_cols=1".into(),
            "mimo.receivers=[\"lmmse\"]".into(),
            "mimo.snr_db=[6.0]".into(),
            "mimo.symbols=100000".into(),
            "mimo.frames=2".into(),
            "mimo.input_backoff_db=[0.0]".into(),
            format!("mimo.uav_noise={noise}"),
        ]
    };
    let run = |noise: &str| {
        ber(&load(&[], &sets(noise)).unwrap(), BerParams::default())
            .unwrap()
            .summary
    };
    let s = run("false");
    let p = &s.points[0];
    let want = p.awgn_closed_form_ser.expect("linear chain");
    // Within 4 binomial standard errors of the closed form (a 95% interval would miss it for
    // one seed in 20; seed 1 at 100 000 symbols is 2.4 standard errors above it, and 1e6
    // symbols over seeds 1-8 showed no bias). A 0.2 dB SNR error would move the SER by 4.7e-3 to 5.1e-3,
    // beyond this tolerance of 2.6e-3.
    let r = &p.receivers[0];
    let n = r.symbols as f64;
    let tol = 4.0 * (want * (1.0 - want) / n).sqrt();
    assert!(
        (r.ser - want).abs() <= tol,
        "{} vs {want} (tol {tol})",
        r.ser
    );
    assert!(run("true").points[0].awgn_closed_form_ser.is_none());
}
