//! Integration tests: run the real `aru` binary in temporary directories.

mod common;

mod energy;
mod faults;
mod link;
mod map;
mod mdp;
mod multi;
mod pathloss;
mod published;
mod readme;
mod scene;
mod sweep;
mod tamper;
mod train;
