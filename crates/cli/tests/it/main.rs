//! The integration tests of `cli`, one binary (one link, one process) with a module per
//! file, as ripgrep lays them out.

mod cli;
#[allow(dead_code)]
mod common;
mod errors;
mod files;
mod guide;
mod init;
mod init_golden;
mod opensim_model;
mod plug_in_gait;
mod posed_study;
mod poses;
mod readers;
mod real_data;
mod trial_page;
mod uncertainty;
