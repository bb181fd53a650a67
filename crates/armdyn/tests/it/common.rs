//! The helpers of `armdyn`'s integration tests that take or return `armdyn` types: the
//! virtual lab calibrated, then analysed in memory (as `armdyn analyze` runs a trial). Those
//! that need no `armdyn` type are the workspace's, in `armdyn-testkit` (its crate docs say
//! why these stay here).
#![allow(dead_code)]

use armdyn::analyze::{
    AnalyzeError, StaticTrial, SubjectModel, TrialOptions, TrialResult, analyze_data,
    calibrate_subject,
};
use armdyn::kinematics::markers::MarkerData;
use armdyn::subject::SubjectFile;
use armdyn::synth::VirtualLab;
use std::path::Path;

/// `subject` (named `subject.toml`) calibrated on the static markers `stat`.
pub fn calibrated(subject: &SubjectFile, stat: &MarkerData) -> Result<SubjectModel, AnalyzeError> {
    calibrate_subject(subject, Path::new("subject.toml"), &StaticTrial::data(stat))
}

/// The markers `dynamic` analysed in memory with `opts` and the lab's analog channels,
/// `subject` calibrated on `stat`.
pub fn analysed_on(
    lab: &VirtualLab,
    subject: &SubjectFile,
    stat: &MarkerData,
    dynamic: &MarkerData,
    opts: &TrialOptions,
) -> TrialResult {
    let model = calibrated(subject, stat).unwrap();
    analyze_data(&model, dynamic, &lab.analogs, opts).unwrap()
}

/// The lab's dynamic trial analysed in memory with `subject` and `opts`, calibrated on the
/// lab's static trial.
pub fn analysed(lab: &VirtualLab, subject: &SubjectFile, opts: &TrialOptions) -> TrialResult {
    analysed_on(
        lab,
        subject,
        &lab.static_markers,
        &lab.dynamic_markers,
        opts,
    )
}

/// The markers `dynamic` analysed in memory with the lab's subject, calibrated on the lab's
/// static trial, the default options.
pub fn analysed_trial(lab: &VirtualLab, dynamic: &MarkerData) -> TrialResult {
    analysed_on(
        lab,
        &lab.subject,
        &lab.static_markers,
        dynamic,
        &TrialOptions::default(),
    )
}
