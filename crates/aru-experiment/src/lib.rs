//! The experiment library of aru: what the command line, the Python bindings and sweeps all
//! call. It turns a configuration into results and does no file or terminal I/O.
//!
//! The configuration it runs is `aru_config`'s checked [`aru_config::Valid`].
//!
//! * [`scene`]: the one scene builder; [`world`]: the scenarios behind one [`World`];
//! * [`method`] and [`policy`]: what trains ([`Method`]) and what it learns ([`Policy`]);
//! * [`run`]: one run with its random streams ([`rng`]), the greedy flight and the optimality
//!   gap; [`sweep`]: sweeps as data; [`sweep_spec`]: `aru sweep`'s specifications, run ids,
//!   records and table; [`sweep_report`]: its figures and claims; [`study`]: `aru reproduce`'s study;
//! * [`stats`], [`map`], [`link`]: statistics, maps over the area, the MIMO link studies.

pub mod energy;
pub mod error;
pub mod limits;
pub mod link;
pub mod map;
pub mod method;
pub mod policy;
pub mod rng;
pub mod run;
pub mod scene;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod sweep_report;
pub mod sweep_spec;
pub mod world;

pub use error::ExperimentError;
pub use method::{Method, Trained};
pub use policy::{Policy, PolicyFile, SavedPolicy};
pub use run::{RunOutput, Setup, Trajectory, run_one, run_seeds};
pub use world::World;
