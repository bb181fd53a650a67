//! The integration tests of `signal`, one binary (one link, one process) with a module per
//! file, as ripgrep lays them out.

mod filter_props;
mod golden;
mod tools;
