//! The integration tests of `stats`, one binary (one link, one process) with a module per
//! file, as ripgrep lays them out.

mod effect;
mod errors;
mod golden;
mod permutation;
mod properties;
mod serialize;
