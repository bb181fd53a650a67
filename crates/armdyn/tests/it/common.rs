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

/// RMS angle errors (degrees, [joint][fe, aa, rot]) and RMS moment errors (% of peak,
/// [shoulder, elbow]) of `r` against the lab's truth, the four frames at each end left out
/// (one-sided differences there).
pub fn truth_errors(lab: &VirtualLab, r: &TrialResult) -> ([[f64; 3]; 3], [f64; 2]) {
    let arm = &r.arms[0];
    let truth = &lab.trial.trajectory.angles;
    let n = truth.len();
    let mut angles = [[0.0; 3]; 3];
    for (j, ours) in [
        arm.shoulder.as_ref().unwrap(),
        &arm.elbow,
        arm.wrist.as_ref().unwrap(),
    ]
    .into_iter()
    .enumerate()
    {
        for (c, out) in angles[j].iter_mut().enumerate() {
            let sq: f64 = (4..n - 4)
                .map(|k| {
                    let t = [truth[k].shoulder, truth[k].elbow, truth[k].wrist][j][c].angle;
                    (ours.angles[k][c] - t).to_degrees().powi(2)
                })
                .sum();
            *out = (sq / (n - 8) as f64).sqrt();
        }
    }
    let mut loads = [0.0; 2];
    for (out, joint) in loads
        .iter_mut()
        .zip([armdyn::model::Joint::Shoulder, armdyn::model::Joint::Elbow])
    {
        let (o, t) = (
            arm.loads.joint(joint).unwrap(),
            lab.trial.loads.joint(joint).unwrap(),
        );
        let peak = t
            .anatomical
            .moment
            .iter()
            .fold(0.0f64, |m, v| m.max(v.norm()));
        let sq: f64 = (4..n - 4)
            .map(|k| {
                (o.anatomical.moment[k] - t.anatomical.moment[k])
                    .norm()
                    .powi(2)
            })
            .sum();
        *out = 100.0 * (sq / (n - 8) as f64).sqrt() / peak;
    }
    (angles, loads)
}
