//! aru's configuration: what the command line, the Python bindings and sweeps all load.
//!
//! * [`layers`]: the embedded defaults ([`DEFAULT_TOML`], the single source of every
//!   default), then TOML texts, then single keys (`--set`, a command's flags, a sweep's
//!   axes), each key remembering where it was set; [`Builder::build`] reports every problem
//!   at once;
//! * [`spec`]: the run configuration as typed data ([`Spec`]): one struct per section, each
//!   owned by the library that reads it (`aru_uav::grid::GridParams` is `[grid]`, ...), and
//!   the two no library owns (`[rl]`, `[map]`);
//! * [`rules`]: [`Spec::check`], each section's own check (its fields prefixed with the
//!   section) and the rules across sections, into a [`Valid`] ([`valid`]);
//! * [`fronthaul`]: the fronthaul rate map the configuration implies, and its size rule;
//! * [`hash`]: the configuration's keys and fingerprint.
//!
//! This crate does no file or terminal I/O: the caller passes the texts (and a scene file's
//! bytes) with the names to show for them.

pub mod fronthaul;
pub mod hash;
pub mod layers;
pub mod rules;
pub mod spec;
pub mod valid;

pub use layers::{
    Builder, ConfigError, DEFAULT_TOML, OUTSIDE_RUN, Origin, Problem, load, parse_name, parse_value,
};
pub use rules::Violation;
pub use spec::{MapParams, MethodKind, RlParams, Spec};
pub use valid::{City, Valid};
