//! `[reproduce]`, the study's own settings, and the files the study embeds.
//!
//! `[reproduce]` lives in the embedded defaults beside the run configuration but is not part
//! of it ([`aru_config::OUTSIDE_RUN`]): editing it changes no run's configuration, hash or
//! saved `config.toml`, so a policy trained before still flies with `aru eval`.

use aru_params::{Checks, FieldError, Section};
use serde::{Deserialize, Serialize};

/// The tuned settings shipped as `configs/tuned.toml` (decayed alpha and epsilon, gamma 0.99,
/// 10,000 episodes), which `aru reproduce` runs beside Table I's.
pub const TUNED_TOML: &str = include_str!("../../../configs/tuned.toml");

/// `examples/scenes/city.geojson`, embedded: the block city of `aru reproduce`'s city part.
pub const CITY_GEOJSON: &str = include_str!("../../../examples/scenes/city.geojson");

/// `[reproduce]`: episodes, seeds and grid sizes of the study, full and `--quick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReproduceParams {
    /// Episodes per run.
    pub episodes: usize,
    /// Seeds per method.
    pub seeds: usize,
    /// Grid sizes of the grid-size study.
    pub grid_sizes: Vec<usize>,
    /// Episodes with `--quick`.
    pub quick_episodes: usize,
    /// Seeds with `--quick`.
    pub quick_seeds: usize,
    /// Grid sizes with `--quick`.
    pub quick_grid_sizes: Vec<usize>,
    /// Grid sizes of the size study with Table I's settings.
    pub table_i_grid_sizes: Vec<usize>,
    /// The same with `--quick`.
    pub quick_table_i_grid_sizes: Vec<usize>,
    /// Episodes per run with the tuned settings (configs/tuned.toml).
    pub tuned_episodes: usize,
    /// The same with `--quick`.
    pub quick_tuned_episodes: usize,
}

impl Section for ReproduceParams {
    type Checked = ReproduceParams;
    fn check(&self) -> Result<ReproduceParams, Vec<FieldError>> {
        let mut c = Checks::new();
        c.count("episodes", self.episodes, 1, 100_000_000);
        c.count("seeds", self.seeds, 1, 10_000);
        c.count("quick_episodes", self.quick_episodes, 1, 100_000_000);
        c.count("quick_seeds", self.quick_seeds, 1, 10_000);
        c.count("tuned_episodes", self.tuned_episodes, 1, 100_000_000);
        c.count(
            "quick_tuned_episodes",
            self.quick_tuned_episodes,
            1,
            100_000_000,
        );
        let most = aru_uav::cells::MAX_CELLS_PER_SIDE;
        for (field, sizes) in [
            ("grid_sizes", &self.grid_sizes),
            ("quick_grid_sizes", &self.quick_grid_sizes),
            ("table_i_grid_sizes", &self.table_i_grid_sizes),
            ("quick_table_i_grid_sizes", &self.quick_table_i_grid_sizes),
        ] {
            c.list(field, sizes, 1, |n| {
                (!(2..=most).contains(&n))
                    .then(|| format!("{n} is out of range; allowed 2 to {most} cells per side"))
            });
        }
        c.finish(|| self.clone())
    }
}

/// What one study (full or `--quick`) runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale<'a> {
    /// `--quick`.
    pub quick: bool,
    /// Episodes per run with Table I's settings, and the key that sets them.
    pub episodes: (usize, &'static str),
    /// Episodes per run with the tuned settings, and the key.
    pub tuned_episodes: (usize, &'static str),
    /// Seeds per point.
    pub seeds: usize,
    /// Grid sizes of the tuned size study.
    pub sizes: &'a [usize],
    /// Grid sizes of the Table I size study.
    pub table_i_sizes: &'a [usize],
}

impl ReproduceParams {
    /// The full study's scale, or `--quick`'s.
    pub fn scale(&self, quick: bool) -> Scale<'_> {
        if quick {
            Scale {
                quick,
                episodes: (self.quick_episodes, "reproduce.quick_episodes"),
                tuned_episodes: (self.quick_tuned_episodes, "reproduce.quick_tuned_episodes"),
                seeds: self.quick_seeds,
                sizes: &self.quick_grid_sizes,
                table_i_sizes: &self.quick_table_i_grid_sizes,
            }
        } else {
            Scale {
                quick,
                episodes: (self.episodes, "reproduce.episodes"),
                tuned_episodes: (self.tuned_episodes, "reproduce.tuned_episodes"),
                seeds: self.seeds,
                sizes: &self.grid_sizes,
                table_i_sizes: &self.table_i_grid_sizes,
            }
        }
    }
}
