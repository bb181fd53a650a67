//! The integration tests of `c3d`, one binary (one link, one process) with a module per
//! file, as ripgrep lays them out.

mod common;
mod named;
mod readers;
mod reference;
mod robustness;
mod rotations;
mod writer;
