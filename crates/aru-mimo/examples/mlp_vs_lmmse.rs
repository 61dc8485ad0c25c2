//! The MLP equaliser against LMMSE on the same symbols, under the amplifiers a deployment
//! would see: Rapp (p = 2) at input back-offs 0, 3 and 6 dB, the third-order form with its
//! peak at the same back-offs (and at the issue's beta = -0.1), and a linear front end, at
//! SNRs 5 to 30 dB. Prints Markdown tables (the MIMO section of BENCHMARKS.md).
//!
//! ```text
//! cargo run --release -p aru-mimo --example mlp_vs_lmmse -- [qpsk|16qam] [--quick] [--only NAME]
//! ```
//!
//! The 2 x 2 x 100 relay over i.i.d. Rayleigh channels, UAV and CU noise at the same SNR per
//! antenna, 512 pilots per frame, the CLI's default MLP (hidden 32, 32; 60 epochs; batch 64;
//! Adam 3e-3). Verdicts: the paired SER difference over frames (channel draws) with its
//! Student-t 95% interval ("tie" when it contains 0). Every point uses seed 1: the same channels, symbols and unit noise at every
//! point (common random numbers), and every receiver decides the same symbols.

use aru_mimo::{
    ChannelModel, MlpSpec, Modulation, Nonlinearity, PointResult, ReceiverKind, ReceiverMetrics,
    RelaySpec, SerComparison, SimSpec, paired_ser_difference, simulate_point,
    third_order_beta_at_backoff,
};
use std::time::Instant;

fn spec(
    modulation: Modulation,
    nonlinearity: Nonlinearity,
    beta: f64,
    backoff_db: f64,
    snr_db: f64,
    frames: usize,
    data: usize,
) -> SimSpec {
    SimSpec {
        relay: RelaySpec {
            nt: 2,
            nu: 2,
            ncu: 100,
            uplink: ChannelModel::Rayleigh,
            fronthaul: ChannelModel::Rayleigh,
            nonlinearity,
            beta,
            rapp_smoothness: 2.0,
            input_backoff_db: backoff_db,
            snr_db,
            cu_snr_offset_db: 0.0,
            uav_noise: true,
            modulation,
        },
        receivers: vec![
            ReceiverKind::Lmmse,
            ReceiverKind::LmmsePilot,
            ReceiverKind::Mlp,
        ],
        frames,
        pilots: 512,
        data,
        mlp: MlpSpec {
            hidden: vec![32, 32],
            epochs: 60,
            batch: 64,
            learning_rate: 3e-3,
        },
    }
}

/// `a` against `b`: the paired SER difference over frames and its 95% Student-t interval,
/// "better" / "worse" / "tie".
fn verdict(a: &ReceiverMetrics, b: &ReceiverMetrics) -> String {
    match paired_ser_difference(a, b) {
        Some(d) => format!(
            "{} ({:+.1e} [{:+.1e}, {:+.1e}])",
            match d.verdict {
                SerComparison::Lower => "**better**",
                SerComparison::Higher => "worse",
                SerComparison::NotResolved => "tie",
            },
            d.mean,
            d.ci95[0],
            d.ci95[1]
        ),
        None => "-".into(),
    }
}

fn ser(m: &ReceiverMetrics) -> String {
    if m.symbol_errors == 0 {
        format!("0 (< {:.1e})", m.ser_ci95[1])
    } else {
        format!("{:.2e}", m.ser)
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let modulation = if args.iter().any(|a| a == "16qam") {
        Modulation::Qam16
    } else {
        Modulation::Qpsk
    };
    let quick = args.iter().any(|a| a == "--quick");
    // `--only rapp|third-order|none`: one family of front ends.
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .and_then(|n| Nonlinearity::from_name(n));
    let (frames, data) = if quick { (4, 1000) } else { (32, 2000) };
    let snrs = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0];
    // (label, nonlinearity, beta, back-off dB)
    let mut cases: Vec<(String, Nonlinearity, f64, f64)> = Vec::new();
    for ibo in [0.0, 3.0, 6.0] {
        cases.push((format!("rapp, IBO {ibo} dB"), Nonlinearity::Rapp, 0.0, ibo));
    }
    for ibo in [0.0, 3.0, 6.0] {
        // Peak input power at IBO over the signal power N_t = 2.
        let beta = third_order_beta_at_backoff(ibo, 2.0);
        cases.push((
            format!("third-order, beta {beta:.4} (peak at IBO {ibo} dB)"),
            Nonlinearity::ThirdOrder,
            beta,
            ibo,
        ));
    }
    cases.push((
        "third-order, beta -0.1 (peak at IBO 0.46 dB)".into(),
        Nonlinearity::ThirdOrder,
        -0.1,
        3.0,
    ));
    cases.push(("none (linear)".into(), Nonlinearity::None, 0.0, 3.0));
    cases.retain(|c| only.is_none_or(|o| o == c.1));

    println!(
        "{} x 2 x 2 x 100 Rayleigh relay, {} frames x {} data vectors x 2 streams = {} decisions per receiver and point, 512 pilots per frame, seed 1\n",
        modulation.name(),
        frames,
        data,
        2 * frames * data
    );
    println!(
        "| front end | SNR dB | SER LMMSE | SER LMMSE-pilot | SER MLP | MLP vs LMMSE (SER diff., paired 95%) | MLP vs LMMSE-pilot | SINR LMMSE / MLP dB | SER-equiv. SNR LMMSE / MLP dB | const. rate LMMSE / MLP | order exceptions |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let t0 = Instant::now();
    for (label, nl, beta, ibo) in &cases {
        for snr in snrs {
            let s = spec(modulation, *nl, *beta, *ibo, snr, frames, data);
            let r: PointResult = match simulate_point(&s, 1, None) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{label} {snr} dB: {e}");
                    std::process::exit(1);
                }
            };
            let (l, p, m) = (&r.receivers[0], &r.receivers[1], &r.receivers[2]);
            let eq = |x: &ReceiverMetrics| {
                x.ser_equivalent_snr_db
                    .map_or("-".to_string(), |v| format!("{v:.1}"))
            };
            let exceptions: Vec<String> = r
                .order_exceptions
                .iter()
                .map(|e| {
                    format!(
                        "{} < {} ({:?})",
                        e.lower_ser.name(),
                        e.higher_sinr.name(),
                        e.reason
                    )
                })
                .collect();
            println!(
                "| {label} | {snr} | {} | {} | {} | {} | {} | {:.1} / {:.1} | {} / {} | {:.2} / {:.2} | {} |",
                ser(l),
                ser(p),
                ser(m),
                verdict(m, l),
                verdict(m, p),
                l.sinr_unbiased_db,
                m.sinr_unbiased_db,
                eq(l),
                eq(m),
                l.rate_constellation_bps_hz,
                m.rate_constellation_bps_hz,
                if exceptions.is_empty() {
                    "-".to_string()
                } else {
                    exceptions.join("; ")
                }
            );
        }
    }
    eprintln!("{:.1} s", t0.elapsed().as_secs_f64());
}
