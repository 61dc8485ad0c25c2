//! The aerial radio unit's scenarios (docs/model.md §1, §4, §6-9).
//!
//! * [`layout`]: area, sub-regions, node clusters placed from a layout seed, CU/DU towers.
//! * [`scene`]: a layout plus its radio parameters; link metrics at any UAV position,
//!   tower association, the problem's objective with its feasibility.
//! * [`convexity`]: search for a non-convexity witness of a function sampled on a grid.
//! * [`uav`], [`layout`], [`scene`], [`grid`], [`updown`], [`mission`], [`energy`]: each owns
//!   the parameter section of the configuration it reads (`[uav]`, `[area]`/`[nodes]`/
//!   `[towers]`, `[radio]`, `[grid]`, `[updown]`, `[mission]`, `[energy]`) as a serde struct whose
//!   [`aru_params::Section::check`] reports every field out of range by its own name.
//!
//! This crate does no file or terminal I/O; every random draw takes an explicit RNG.

pub mod cells;
pub mod convexity;
pub mod energy;
pub mod features;
pub mod grid;
pub mod layout;
pub mod mission;
pub mod multi;
pub mod reward;
pub mod scenario;
pub mod scene;
pub mod uav;
pub mod updown;

// The tests name this crate `aru_uav`, as the integration tests do (one support module).
#[cfg(test)]
extern crate self as aru_uav;
#[cfg(test)]
#[path = "../tests/support/mod.rs"]
pub(crate) mod test_support;
