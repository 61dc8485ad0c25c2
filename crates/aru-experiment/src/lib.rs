//! The experiment library of aru: what the command line, the Python bindings and sweeps all
//! call. It turns a configuration into results and does no file or terminal I/O.
//!
//! The configuration it runs is `aru_config`'s checked [`aru_config::Valid`].
//!
//! * [`scene`]: the one scene builder; [`world`]: the scenarios behind one [`World`];
//! * [`method`] and [`policy`]: what trains ([`Method`]) and what it learns ([`Policy`]);
//! * [`setup`]: what the runs on one configuration share ([`Setup`]: the scenario, its known
//!   model and exact optimum); [`run`]: one run with its random streams ([`rng`]), the greedy
//!   flight and the optimality gap; [`summary`]: its numbers, computed once
//!   ([`summary::RunSummary`]); [`eval`]: a saved policy flown again;
//! * [`sweep`]: sweeps (specifications, one expansion with stable run ids and shards, plans
//!   with shared setups, records and the merged table);
//! * [`limits`]: memory estimates before any work; [`stats`]: statistics over runs;
//! * [`map`], [`link`], [`energy`], [`pathloss`]: maps over the area, the MIMO link studies,
//!   the power model at one speed, one path-loss evaluation;
//! * [`mdp_file`]: a finite MDP given as data, solved or learned;
//! * [`multi`]: several UAVs, their exact joint optimum and learners (docs/model.md §12).

pub mod energy;
pub mod error;
pub mod eval;
pub mod import;
pub mod limits;
pub mod link;
pub mod map;
pub mod mdp_file;
pub mod method;
pub mod multi;
pub mod pathloss;
pub mod policy;
pub mod rng;
pub mod run;
pub mod scene;
pub mod setup;
pub mod stats;
pub mod summary;
pub mod sweep;
pub mod world;

pub use error::ExperimentError;
pub use method::{Method, Trained};
pub use policy::{Policy, PolicyFile, SavedPolicy};
pub use run::{RunOutput, Trajectory, run_one, run_seeds};
pub use setup::Setup;
pub use world::World;
