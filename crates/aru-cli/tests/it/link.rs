//! Integration tests of `aru link`.
use super::common::*;
use serde_json::Value;

fn json(s: &str) -> Value {
    serde_json::from_str(s).expect("aru link capacity prints JSON")
}

fn rows(v: &Value) -> &Vec<Value> {
    v["rows"].as_array().expect("rows")
}

fn num(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"))
}

#[test]
fn capacity_siso_rayleigh_reproduces_the_closed_form() {
    let d = tmp();
    let out = json(&ok(
        d.path(),
        &[
            "link",
            "capacity",
            "--nt",
            "1",
            "--nr",
            "1",
            "--snr-db",
            "0,10,20",
            "--channel",
            "rayleigh",
            "--trials",
            "200000",
            "--seed",
            "3",
        ],
    ));
    // log2(e) e^{1/snr} E1(1/snr), 25 digits from mpmath: 0.86035, 2.90651, 5.88405.
    for (r, want) in rows(&out)
        .iter()
        .zip([0.860_347_382, 2.906_514_808, 5.884_048_234])
    {
        let got = num(r, "ergodic_bps_hz");
        let se = num(r, "std_error");
        assert!((got - want).abs() < 4.0 * se, "{got} vs {want} (se {se})");
        assert!((num(r, "closed_form_bps_hz") - want).abs() < 1e-8);
        assert!(r["outage_bps_hz"].as_f64().unwrap() < got);
    }
}

#[test]
fn capacity_2x100_grows_with_snr_and_receive_antennas_and_is_reproducible() {
    let d = tmp();
    let args = [
        "link",
        "capacity",
        "--nt",
        "2",
        "--nr",
        "100",
        "--snr-db",
        "-10,0,10,20",
        "--trials",
        "20000",
        "--outage",
        "0.05",
        "--seed",
        "1",
    ];
    let a = ok(d.path(), &args);
    assert_eq!(a, ok(d.path(), &args), "same seed, same bytes");
    let big = json(&a);
    let caps: Vec<f64> = rows(&big)
        .iter()
        .map(|r| num(r, "ergodic_bps_hz"))
        .collect();
    assert!(caps.windows(2).all(|w| w[1] > w[0]), "{caps:?}");
    // 2 x 100 at 10 dB: close to 2 log2(1 + 10 * 100 / 2) = 17.94 (channel hardening), below it.
    assert!(caps[2] < 17.94 && caps[2] > 17.5, "{}", caps[2]);
    let small = json(&ok(
        d.path(),
        &[
            "link",
            "capacity",
            "--nt",
            "2",
            "--nr",
            "4",
            "--snr-db",
            "-10,0,10,20",
            "--trials",
            "20000",
            "--seed",
            "1",
        ],
    ));
    for (s, b) in rows(&small).iter().zip(rows(&big)) {
        assert!(num(b, "ergodic_bps_hz") > num(s, "ergodic_bps_hz") + 1.0);
    }
    // Water-filling never loses to equal power, and wins at low SNR.
    let wf = json(&ok(
        d.path(),
        &[
            "link",
            "capacity",
            "--nt",
            "2",
            "--nr",
            "2",
            "--snr-db",
            "-10",
            "--trials",
            "20000",
            "--seed",
            "1",
            "--water-filling",
        ],
    ));
    let eq = json(&ok(
        d.path(),
        &[
            "link", "capacity", "--nt", "2", "--nr", "2", "--snr-db", "-10", "--trials", "20000",
            "--seed", "1",
        ],
    ));
    assert!(num(&rows(&wf)[0], "ergodic_bps_hz") > num(&rows(&eq)[0], "ergodic_bps_hz") + 0.01);
    // The geometric channel runs (URA at the receiver when --nr = 100).
    let g = json(&ok(
        d.path(),
        &[
            "link",
            "capacity",
            "--nt",
            "2",
            "--nr",
            "100",
            "--snr-db",
            "0",
            "--channel",
            "geometric",
            "--trials",
            "2000",
        ],
    ));
    assert!(num(&rows(&g)[0], "ergodic_bps_hz").is_finite());
}

#[test]
fn capacity_refuses_bad_arguments() {
    let d = tmp();
    for (args, needle) in [
        (vec!["--trials", "-5"], "--trials -5"),
        (vec!["--trials", "0"], "--trials 0"),
        (vec!["--outage", "1.5"], "--outage"),
        (vec!["--outage", "0"], "--outage"),
        (vec!["--snr-db", "nan"], "--snr-db"),
        (vec!["--snr-db", "1,,2"], "--snr-db"),
        (vec!["--snr-db", ""], "--snr-db"),
        (vec!["--channel", "ricean"], "--channel ricean"),
        (vec!["--nt", "0"], "--nt 0"),
    ] {
        let mut full = vec!["link", "capacity"];
        full.extend(args.iter());
        let err = fails(d.path(), &full);
        assert!(err.contains(needle), "{full:?}: {err}");
        assert_eq!(
            err.lines().filter(|l| l.starts_with("error")).count(),
            1,
            "{err}"
        );
    }
}

fn read(d: &std::path::Path, f: &str) -> String {
    std::fs::read_to_string(d.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))
}

/// The default Rapp amplifier only scales a constant-modulus QPSK input on an AWGN channel
/// without UAV noise (the relay gain removes the scale), so the closed form holds under it.
#[test]
fn ber_awgn_qpsk_matches_the_closed_form() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "link",
            "ber",
            "--channel",
            "awgn",
            "--nt",
            "1",
            "--nu",
            "1",
            "--ncu",
            "1",
            "--modulation",
            "qpsk",
            "--snr-db",
            "4,8",
            "--receiver",
            "zf,lmmse",
            "--no-uav-noise",
            "--symbols",
            "200000",
            "--frames",
            "2",
            "--out",
            "o",
        ],
    );
    let s: Value = serde_json::from_str(&read(&d.path().join("o"), "summary.json")).unwrap();
    // 2 Q(sqrt(snr)) - Q(sqrt(snr))^2 at Es/N0 = 4 and 8 dB (mpmath).
    for (p, want) in s["points"]
        .as_array()
        .unwrap()
        .iter()
        .zip([0.109_798_884, 0.011_972_720])
    {
        assert!((num(p, "awgn_closed_form_ser") - want).abs() < 1e-8);
        for r in p["receivers"].as_array().unwrap() {
            let ci = r["ser_ci95"].as_array().unwrap();
            let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
            assert!(
                lo <= want && want <= hi,
                "{}: {want} not in [{lo}, {hi}]",
                r["receiver"]
            );
        }
    }
}

#[test]
fn ber_writes_its_files_and_third_order_compression_has_no_fold_over_floor() {
    let d = tmp();
    let args = [
        "link",
        "ber",
        "--modulation",
        "qpsk",
        "--snr-db",
        "10,30",
        "--beta",
        "0,-0.1",
        "--nonlinearity",
        "third-order",
        "--receiver",
        "zf,lmmse,mlp",
        "--symbols",
        "6000",
        "--frames",
        "3",
        "--pilots",
        "512",
        "--seed",
        "2",
        "--out",
        "o",
    ];
    ok(d.path(), &args);
    let o = d.path().join("o");
    let csv = read(&o, "ber.csv");
    assert!(csv.starts_with("modulation,snr_db,beta,receiver,symbols,symbol_errors,ser,"));
    assert_eq!(csv.lines().count(), 1 + 2 * 2 * 3);
    let s: Value = serde_json::from_str(&read(&o, "summary.json")).unwrap();
    let pts = s["points"].as_array().unwrap();
    let ser = |snr: f64, beta: f64, rx: &str| -> f64 {
        let p = pts
            .iter()
            .find(|p| num(p, "snr_db") == snr && num(p, "beta") == beta)
            .unwrap();
        let r = p["receivers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["receiver"] == rx)
            .unwrap();
        num(r, "ser")
    };
    // The third-order amplifier folded over beyond its peak (1 - 0.15 |r|^2 < 0 for
    // |r|^2 > 6.7), which gave the linear receivers an SER floor of about 0.11 at 30 dB,
    // beta = -0.1 (seed 2). Held at its peak, what remains is the compression itself (the
    // clip at |r|^2 = 1 / (4.5 |beta|) = 2.2 sits at the mean input power of 2): measured 0.041.
    let l = ser(30.0, -0.1, "lmmse");
    assert!(l < 0.07, "lmmse {l}");
    // Without nonlinearity the known-channel LMMSE is the better receiver: the MLP, which
    // only sees pilots, does not beat it (allowing 20% statistical slack).
    let (l, m) = (ser(10.0, 0.0, "lmmse"), ser(10.0, 0.0, "mlp"));
    assert!(m > 0.8 * l, "mlp {m} lmmse {l}");
    // Reproducible: same seed, same bytes.
    let mut again = args.to_vec();
    let last = again.len() - 1;
    again[last] = "o2";
    ok(d.path(), &again);
    assert_eq!(csv, read(&d.path().join("o2"), "ber.csv"));
}

#[test]
fn ber_saves_and_loads_the_mlp() {
    let d = tmp();
    let base = [
        "link",
        "ber",
        "--snr-db",
        "25",
        "--backoff-db",
        "0",
        "--receiver",
        "mlp",
        "--symbols",
        "2000",
        "--frames",
        "1",
        "--pilots",
        "256",
        "--seed",
        "5",
    ];
    let mut a = base.to_vec();
    a.extend(["--out", "t", "--save-mlp", "w.bin"]);
    ok(d.path(), &a);
    let mut b = base.to_vec();
    b.extend(["--out", "l", "--load-mlp", "w.bin"]);
    ok(d.path(), &b);
    // Same channel and symbols (same seed, one frame), loaded weights: the same decisions.
    assert_eq!(
        read(&d.path().join("t"), "ber.csv"),
        read(&d.path().join("l"), "ber.csv")
    );
    std::fs::write(d.path().join("bad.bin"), b"not weights").unwrap();
    let mut c = base.to_vec();
    c.extend(["--out", "x", "--load-mlp", "bad.bin"]);
    assert!(fails(d.path(), &c).contains("--load-mlp bad.bin"));
}

#[test]
fn ber_refuses_bad_arguments() {
    let d = tmp();
    for (args, needle) in [
        (vec!["--modulation", "8psk"], "--modulation 8psk"),
        (vec!["--receiver", "zf,ml"], "entry 1: `ml` is not one of"),
        (vec!["--nt", "3", "--receiver", "zf"], "N_t <= N_r"),
        (vec!["--beta", "nan"], "--beta"),
        (vec!["--beta", ""], "--beta"),
        (vec!["--symbols", "-1"], "--symbols -1"),
        (vec!["--frames", "0"], "--frames 0"),
        (
            vec![
                "--nonlinearity",
                "paper-literal",
                "--nt",
                "1",
                "--receiver",
                "lmmse",
            ],
            "N_t = N_u",
        ),
        (vec!["--nonlinearity", "fifth"], "--nonlinearity"),
        (vec!["--backoff-db", "50"], "--backoff-db 50"),
        (vec!["--backoff-db", "50"], "[-30, 40] dB"),
        (vec!["--rapp-smoothness", "0"], "--rapp-smoothness 0"),
        // A flag the amplifier form does not use is refused, not ignored.
        (
            vec!["--beta", "-0.1"],
            "--beta: mimo.nonlinearity = \"rapp\" does not use it",
        ),
        (
            vec!["--nonlinearity", "third-order", "--backoff-db", "3"],
            "--backoff-db: mimo.nonlinearity = \"third-order\" does not use it",
        ),
        (
            vec!["--nonlinearity", "none", "--rapp-smoothness", "3"],
            "--rapp-smoothness: mimo.nonlinearity = \"none\"",
        ),
        (
            vec!["--channel", "awgn", "--nu", "3", "--receiver", "lmmse"],
            "identity",
        ),
    ] {
        let mut full = vec!["link", "ber", "--out", "o", "--snr-db", "10"];
        if !args.contains(&"--symbols") {
            full.extend(["--symbols", "10"]);
        }
        full.extend(args.iter());
        let err = fails(d.path(), &full);
        assert!(err.contains(needle), "{full:?}: {err}");
    }
    let err = fails(d.path(), &["--set", "mimo.outage=2", "link", "capacity"]);
    assert!(err.contains("mimo.outage"), "{err}");
}

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&read(dir, "summary.json")).expect("summary.json")
}

/// The figures of merit a radio engineer reads, per receiver, stream and point; the back-off
/// sweep; the MLP against LMMSE paired over frames, with its interval and its words.
#[test]
fn ber_sweeps_backoffs_and_reports_rates_order_exceptions_and_paired_verdicts() {
    let d = tmp();
    let out = aru_in(
        d.path(),
        &[
            "link",
            "ber",
            "--snr-db",
            "10,25",
            "--backoff-db",
            "0,6",
            "--receiver",
            "lmmse,lmmse-pilot,mlp",
            "--frames",
            "4",
            "--symbols",
            "4000",
            "--pilots",
            "256",
            "--out",
            "o",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let o = d.path().join("o");
    let s = summary(&o);
    assert_eq!(s["nonlinearity"], "rapp");
    assert_eq!(s["rapp_smoothness"], 2.0);
    assert_eq!(s["swept"], "mimo.input_backoff_db");
    assert_eq!(s["rate_ceiling_bps_hz"], 4.0);
    assert!(s.get("amplifier_note").is_none(), "rapp has no caveat");
    let pts = s["points"].as_array().unwrap();
    // Back-off major: 0 dB at 10 and 25 dB, then 6 dB.
    let drive: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| (num(p, "input_backoff_db"), num(p, "snr_db")))
        .collect();
    assert_eq!(drive, [(0.0, 10.0), (0.0, 25.0), (6.0, 10.0), (6.0, 25.0)]);
    let findings = s["mlp_findings"].as_array().unwrap();
    assert_eq!(findings.len(), 4);
    for (p, f) in pts.iter().zip(findings) {
        assert!(p["beta"].is_null(), "rapp does not use beta");
        assert!(p["order_exceptions"].is_array());
        for e in p["order_exceptions"].as_array().unwrap() {
            assert!(e["explanation"].as_str().unwrap().len() > 40, "{e}");
        }
        for r in p["receivers"].as_array().unwrap() {
            let (g, c) = (
                num(r, "rate_gaussian_bps_hz"),
                num(r, "rate_constellation_bps_hz"),
            );
            assert!(c <= 4.0 && c <= g + 1e-12, "{r}");
            assert!(num(r, "sinr_unbiased_db").is_finite());
            let streams = r["streams"].as_array().unwrap();
            assert_eq!(streams.len(), 2);
            let sum: f64 = streams
                .iter()
                .map(|x| num(x, "rate_constellation_bps_hz"))
                .sum();
            assert!((sum - c).abs() < 1e-9);
            assert_eq!(r["frame_ser"].as_array().unwrap().len(), 4);
        }
        // The verdict is what the paired interval over the 4 frames says.
        let m = &p["mlp_vs_lmmse"];
        assert_eq!(m["against"], "lmmse");
        assert_eq!(m["frames"], 4);
        let ci = m["ci95"].as_array().unwrap();
        let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        let mean = num(m, "ser_difference");
        assert!(lo <= mean && mean <= hi);
        let want = if hi < 0.0 {
            "better"
        } else if lo > 0.0 {
            "worse"
        } else {
            "not-resolved"
        };
        assert_eq!(m["verdict"], want, "{m}");
        let words = f.as_str().unwrap();
        assert_eq!(m["finding"].as_str().unwrap(), words);
        assert!(
            words.contains("paired over 4 frames") && words.contains("MLP"),
            "{words}"
        );
        // ... and the MLP-minus-LMMSE mean is the difference of their pooled SERs.
        let ser = |k: &str| {
            let r = p["receivers"].as_array().unwrap();
            num(r.iter().find(|r| r["receiver"] == k).unwrap(), "ser")
        };
        assert!((mean - (ser("mlp") - ser("lmmse"))).abs() < 1e-12);
        // Printed on stderr too.
        assert!(stderr.contains(words), "{stderr}");
    }
    // The back-off matters (same channels and symbols at every point): compressing harder
    // costs the known-channel LMMSE at 25 dB.
    let lmmse_ser = |p: &Value| {
        let r = p["receivers"].as_array().unwrap();
        num(r.iter().find(|r| r["receiver"] == "lmmse").unwrap(), "ser")
    };
    assert!(
        lmmse_ser(&pts[1]) > lmmse_ser(&pts[3]),
        "{} {}",
        lmmse_ser(&pts[1]),
        lmmse_ser(&pts[3])
    );
    // The files: per receiver (old columns first), per stream, both figures.
    let csv = read(&o, "ber.csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..4], ["modulation", "snr_db", "beta", "receiver"]);
    assert!(header.ends_with(&[
        "nonlinearity",
        "input_backoff_db",
        "ser_equivalent_snr_db",
        "frames"
    ]));
    assert_eq!(csv.lines().count(), 1 + 4 * 3);
    let streams = read(&o, "streams.csv");
    assert!(
        streams
            .starts_with("modulation,nonlinearity,snr_db,beta,input_backoff_db,receiver,stream,")
    );
    assert_eq!(streams.lines().count(), 1 + 4 * 3 * 2);
    for f in ["ber.png", "rates.png"] {
        let png = std::fs::read(o.join(f)).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{f}");
    }
    let svg = read(&o, "rates.svg");
    assert!(
        svg.contains("N_t log2 M = 4"),
        "the ceiling is drawn and labelled"
    );
}

/// The paper-literal form's caveat goes with its results: in summary.json (once and on every
/// point), in the figure's title, and once on stderr.
#[test]
fn ber_prints_the_paper_literal_note_where_results_are_shown() {
    let d = tmp();
    let out = aru_in(
        d.path(),
        &[
            "link",
            "ber",
            "--nonlinearity",
            "paper-literal",
            "--beta",
            "0,-0.1",
            "--snr-db",
            "20",
            "--receiver",
            "zf,lmmse",
            "--frames",
            "2",
            "--symbols",
            "2000",
            "--out",
            "o",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(
        stderr.matches("note: paper-literal nonlinearity").count(),
        1,
        "{stderr}"
    );
    let o = d.path().join("o");
    let s = summary(&o);
    assert_eq!(s["swept"], "mimo.beta");
    let note = s["amplifier_note"].as_str().unwrap();
    assert!(
        note.contains("constant") && note.contains("intercept"),
        "{note}"
    );
    for p in s["points"].as_array().unwrap() {
        assert_eq!(p["amplifier_note"].as_str(), Some(note));
        assert!(p["input_backoff_db"].is_null());
        assert!(p.get("mlp_vs_lmmse").is_none(), "no MLP ran");
    }
    assert!(read(&o, "ber.svg").contains("paper-literal (a constant offset"));
    // The offset biases every decision of the linear receivers: beta = -0.1 errs more.
    let ser = |i: usize| num(&s["points"][i]["receivers"][1], "ser");
    assert!(ser(1) > ser(0), "{} {}", ser(1), ser(0));
}

/// Points without a symbol error cannot sit on the log SER axis: the run says how many, and
/// says nothing when every point has errors.
#[test]
fn ber_says_which_zero_ser_points_the_figure_cannot_draw() {
    let d = tmp();
    let run = |snr: &str| {
        let out = aru_in(
            d.path(),
            &[
                "link",
                "ber",
                "--snr-db",
                snr,
                "--frames",
                "2",
                "--symbols",
                "2000",
                "--receiver",
                "zf,lmmse",
                "--out",
                "o",
            ],
        );
        assert!(out.status.success());
        let csv = read(&d.path().join("o"), "ber.csv");
        let zero = csv
            .lines()
            .skip(1)
            .filter(|l| l.split(',').nth(5) == Some("0"))
            .count();
        (String::from_utf8_lossy(&out.stderr).into_owned(), zero)
    };
    let (e, zero) = run("30");
    assert_eq!(
        zero, 2,
        "both receivers error-free at 30 dB with 2000 symbols"
    );
    assert!(
        e.contains("note: 2 receiver point(s) had no symbol error"),
        "{e}"
    );
    let (e, zero) = run("0");
    assert_eq!(zero, 0);
    assert!(!e.contains("no symbol error"), "{e}");
}
