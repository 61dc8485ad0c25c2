//! `[mimo]`: the MIMO relay link of `aru link` and the fronthaul rate map of
//! `radio.fronthaul_model = "mimo-ergodic"`, as configured, with its section check.

use crate::{LargeScale, Modulation, Nonlinearity, ReceiverKind};
use aru_params::{Checks, FieldError, Section, in_range, num};
use serde::{Deserialize, Serialize};

/// The small-scale channel of `aru link`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChannelKind {
    /// i.i.d. CN(0, 1) entries.
    Rayleigh,
    /// The geometric channel with L paths.
    Geometric,
    /// No fading (identity channel): `aru link ber` with as many antennas at every hop.
    Awgn,
}

impl ChannelKind {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rayleigh => "rayleigh",
            Self::Geometric => "geometric",
            Self::Awgn => "awgn",
        }
    }
}

/// `[mimo]`: the MIMO relay link and the defaults of `aru link`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MimoParams {
    /// Paths L of the geometric channel.
    pub paths: usize,
    /// Rician K-factor of the LoS path, dB.
    pub rician_k_db: f64,
    /// LoS probability of `aru link`'s geometric links.
    pub p_los: f64,
    /// Fronthaul large-scale gain per draw.
    pub large_scale: LargeScale,
    /// Receiver nonlinearity at the UAV.
    pub nonlinearity: Nonlinearity,
    /// Rapp smoothness p.
    pub rapp_smoothness: f64,
    /// Input back-offs of the Rapp amplifier over the mean input power swept by `aru link
    /// ber`, dB.
    pub input_backoff_db: Vec<f64>,
    /// Nonlinearity coefficients swept by `aru link ber`.
    pub beta: Vec<f64>,
    /// Channel of `aru link`.
    pub channel: ChannelKind,
    /// Modulation of `aru link ber`.
    pub modulation: Modulation,
    /// Receivers scored by `aru link ber`.
    pub receivers: Vec<ReceiverKind>,
    /// SNRs swept, dB.
    pub snr_db: Vec<f64>,
    /// Data symbol vectors per point.
    pub symbols: usize,
    /// Block-fading frames per point.
    pub frames: usize,
    /// Pilot symbol vectors per frame (at least the streams: a rule with `[nodes]`).
    pub pilots: usize,
    /// Whether the UAV receiver adds noise.
    pub uav_noise: bool,
    /// CU SNR minus UAV SNR, dB.
    pub cu_snr_offset_db: f64,
    /// Channel draws of `aru link capacity`.
    pub trials: usize,
    /// Outage probability of `aru link capacity`.
    pub outage: f64,
    /// Channel draws per node of the fronthaul rate map.
    pub fronthaul_trials: usize,
    /// Largest horizontal spacing of the fronthaul rate map's nodes, m.
    pub fronthaul_spacing_m: f64,
    /// Altitude levels of the fronthaul rate map, m; empty: every altitude the configuration
    /// flies (within the UAV's range: a rule with `[uav]`).
    pub fronthaul_altitudes_m: Vec<f64>,
    /// MLP hidden layer widths.
    pub mlp_hidden: Vec<usize>,
    /// MLP passes over the pilots.
    pub mlp_epochs: usize,
    /// MLP minibatch size.
    pub mlp_batch: usize,
    /// Adam learning rate.
    pub mlp_learning_rate: f64,
    /// Seed of `aru link` and of the fronthaul rate map.
    pub seed: u64,
}

impl Section for MimoParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.count("paths", self.paths, 1, 1000);
        c.range("rician_k_db", self.rician_k_db, -100.0, 100.0, " dB");
        c.range("p_los", self.p_los, 0.0, 1.0, "");
        c.list("beta", &self.beta, 1, |b| in_range(b, -10.0, 10.0, ""));
        c.range("rapp_smoothness", self.rapp_smoothness, 0.1, 100.0, "");
        c.list("input_backoff_db", &self.input_backoff_db, 1, |b| {
            in_range(b, -30.0, 40.0, " dB")
        });
        let mut seen = Vec::new();
        c.list("receivers", &self.receivers, 1, |r| {
            let dup = seen.contains(&r);
            seen.push(r);
            dup.then(|| format!("`{}` is listed twice", r.name()))
        });
        c.list("snr_db", &self.snr_db, 1, |v| {
            in_range(v, -100.0, 100.0, " dB")
        });
        c.count("symbols", self.symbols, 1, 100_000_000);
        c.count("frames", self.frames, 1, 100_000);
        c.count("pilots", self.pilots, 1, 1_000_000);
        c.range(
            "cu_snr_offset_db",
            self.cu_snr_offset_db,
            -100.0,
            100.0,
            " dB",
        );
        c.count("trials", self.trials, 1, 1_000_000_000);
        if !(self.outage > 0.0 && self.outage < 1.0) {
            c.push(
                "outage",
                format!("{} must be strictly between 0 and 1", num(self.outage)),
            );
        }
        c.count("fronthaul_trials", self.fronthaul_trials, 1, 10_000_000);
        c.range(
            "fronthaul_spacing_m",
            self.fronthaul_spacing_m,
            1.0,
            1.0e6,
            " m",
        );
        if self.fronthaul_altitudes_m.windows(2).any(|w| w[1] <= w[0]) {
            c.push(
                "fronthaul_altitudes_m",
                "levels must be strictly increasing".into(),
            );
        }
        if self.mlp_hidden.len() > 8 {
            c.push(
                "mlp_hidden",
                format!("{} layers; allowed 1 to 8", self.mlp_hidden.len()),
            );
        }
        c.list("mlp_hidden", &self.mlp_hidden, 1, |w| {
            (!(1..=4096).contains(&w)).then(|| format!("{w} is out of range; allowed 1 to 4096"))
        });
        c.count("mlp_epochs", self.mlp_epochs, 1, 100_000);
        c.count("mlp_batch", self.mlp_batch, 1, 1_000_000);
        let lr = self.mlp_learning_rate;
        if !(lr.is_finite() && lr > 0.0 && lr <= 1.0) {
            c.push(
                "mlp_learning_rate",
                format!("{} is out of range; allowed (0, 1]", num(lr)),
            );
        }
        c.range("seed", self.seed as f64, 0.0, i64::MAX as f64, "");
        c.finish(|| ())
    }
}
