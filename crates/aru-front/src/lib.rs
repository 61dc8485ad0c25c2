//! What the front ends share, and only they: the command line (`aru-cli`) and the Python
//! bindings (`aru-py`) read the files a user names through [`files`] (every read bounded in
//! size, every failure one line naming the file, with a hint), and write the CSV tables of
//! [`tables`]. The libraries never touch a file.

pub mod files;
pub mod memory;
pub mod tables;

pub use files::{FrontError, Limits};
