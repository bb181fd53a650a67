//! The integration tests of `study`, one binary (one link, one process) with a module per
//! file, as ripgrep lays them out.

mod demo;
mod outputs;
mod uncertainty;
