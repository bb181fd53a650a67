//! One module per command; each is a thin loop over the library.

pub(crate) mod analyze;
pub(crate) mod bsp;
pub(crate) mod c3d;
pub(crate) mod help;
pub(crate) mod init;
pub(crate) mod simulate;
pub(crate) mod study;
pub(crate) mod synth;

pub(crate) use analyze::{analyze, analyze_study};
pub(crate) use bsp::bsp;
pub(crate) use c3d::c3d;
pub(crate) use help::help;
pub(crate) use init::init;
pub(crate) use simulate::simulate;
pub(crate) use study::{demo, study};
pub(crate) use synth::synth;
