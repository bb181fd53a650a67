//! The integration tests of `report`, one binary (one link, one process) with a module per
//! file, as ripgrep lays them out.

mod batch;
mod demo;
mod outputs;
mod uncertainty;
