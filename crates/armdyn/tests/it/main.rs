//! The integration tests of `armdyn`, one binary (one link, one process) with a module per
//! file, as ripgrep lays them out.

mod arm_chain_reference;
mod chain;
mod checks;
mod common;
mod jcs_projection;
mod joint_power;
mod marker_defects;
mod marker_sets;
mod opensim_sto;
mod osim;
mod plug_in_gait;
mod poses;
mod probing;
mod readers;
mod real_data;
mod stages;
mod uncertainty;
mod virtual_lab;
