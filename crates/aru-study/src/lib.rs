//! `aru reproduce`'s study, a one-way pipeline, and the figures every front end draws:
//!
//! * [`parts`]: the built-in parts, each a sweep specification (`reproduce:PART`), and the
//!   two dynamic-programming studies; nothing built;
//! * [`run`]: the parts planned (expanded, checked, their setups built) and run in one
//!   parallel pass;
//! * [`analyse`]: numbers only, each part's statistics a fold of its runs' summaries;
//! * [`claims`]: the paper's claims by one rule set, decided on groups of run records (the
//!   study's parts, or a sweep: `aru sweep report` uses the same rules);
//! * [`present`]: results into the report and its figures, as bytes, which the front end
//!   writes; [`sweep_report`]: the same for one sweep; [`render`]: numbers into words;
//! * [`published`]: published scenarios from their authors' definitions, held against the
//!   exact optimum (`aru scenario`, and a section of `aru reproduce`);
//! * [`figures`]: the figures the commands and the Python `render()` share;
//! * [`params`]: `[reproduce]`, the study's settings (outside the run configuration).
//! * [`multi`]: several UAVs on a shipped scene against their exact joint optimum, or a
//!   labelled lower bound beyond the limit (`aru multi`, and a section of `aru reproduce`).
//!
//! This crate does no file or terminal I/O.

pub mod analyse;
pub mod claims;
pub mod error;
pub mod figures;
pub mod link_figures;
pub mod multi;
pub mod params;
pub mod parts;
pub mod present;
pub mod published;
pub mod render;
pub mod run;
pub mod sweep_report;

pub use error::StudyError;
