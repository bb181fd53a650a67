//! `armdyn demo`: the whole method with no input files.
//!
//! A built-in synthetic cohort is recorded in the virtual lab (`armdyn::synth`): four healthy
//! children whose shoulder is held at 0–10° internal rotation and four affected children
//! (obstetric brachial plexus palsy, internal rotation position) at 20–40°, with varied
//! anthropometry (22–37 kg, 1.16–1.44 m), 0.3 mm marker noise, two marker gaps, and the
//! force/torque sensor at the hand (bias, noise, a 1 s load-free rest). Each performs three
//! robot-guided shoulder flexion/extension repetitions 0° → 150° → 0° of 4 s each (elbow
//! extended). The trials are written as C3D files with their subject files and a study file,
//! and the study is run on them like on measured data (`armdyn_report::demo` runs it and
//! writes its report).

use crate::StudyError;
use armdyn::model::Side;
use armdyn::profile::Profile;
use armdyn::simulate::{ExternalForceConfig, JointProfiles};
use armdyn::subject::{ProcessingConfig, SubjectFile};
use armdyn::synth::{GapSpec, SynthConfig, SynthSensor};
use armdyn_bsp::Sex;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// One virtual child of the demo cohort.
#[derive(Debug, Clone, PartialEq)]
pub struct CohortMember {
    /// Subject id.
    pub id: &'static str,
    /// Group: 0 healthy, 1 affected.
    pub group: usize,
    /// Internal rotation of the shoulder held during the movement, degrees.
    pub iro_deg: f64,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
    /// Sex.
    pub sex: Sex,
    /// Marker gaps in the dynamic trials.
    pub gaps: Vec<GapSpec>,
}

/// The demo's group names.
pub const GROUPS: [&str; 2] = ["healthy", "affected"];

/// Load-free rest before the movement, s (the sensor's bias window is the first 1 s).
pub const REST_S: f64 = 1.5;
/// Duration of one repetition, s.
pub const REPETITION_S: f64 = 4.0;
/// Repetitions per trial.
pub const REPETITIONS: usize = 3;
/// The robot's force on the hand after the rest (lab, N): it guides the hand forward and
/// slightly resists the child's lift.
pub const ROBOT_FORCE_N: [f64; 3] = [1.5, 0.0, -2.0];
/// Low-pass cutoff of the analysis, Hz: the robot-guided cycles last 4 s, so 3 Hz keeps
/// every harmonic of the movement that matters and removes more marker noise than the 6 Hz
/// default.
pub const LOWPASS_HZ: f64 = 3.0;
/// Marker frame rate, Hz.
pub const RATE_HZ: f64 = 100.0;

/// The cohort: four healthy children (internal rotation 0–10°) and four affected (20–40°),
/// anthropometry interleaved so that the groups do not differ in size.
pub fn cohort() -> Vec<CohortMember> {
    let gap = |marker: &str, start_frame: usize, frames: usize| GapSpec {
        marker: marker.into(),
        start_frame,
        frames,
    };
    let m = |id, group, iro_deg, mass_kg, height_m, sex, gaps| CohortMember {
        id,
        group,
        iro_deg,
        mass_kg,
        height_m,
        sex,
        gaps,
    };
    vec![
        m("H01", 0, 2.0, 25.0, 1.21, Sex::Male, vec![]),
        m(
            "H02",
            0,
            5.0,
            33.0,
            1.39,
            Sex::Female,
            vec![gap("RUA2", 420, 7)],
        ),
        m("H03", 0, 8.0, 29.0, 1.30, Sex::Male, vec![]),
        m("H04", 0, 10.0, 36.0, 1.44, Sex::Female, vec![]),
        m("A01", 1, 22.0, 27.0, 1.24, Sex::Female, vec![]),
        m("A02", 1, 28.0, 35.0, 1.41, Sex::Male, vec![]),
        m(
            "A03",
            1,
            33.0,
            23.0,
            1.17,
            Sex::Male,
            vec![gap("RFA1", 830, 8)],
        ),
        m("A04", 1, 38.0, 31.0, 1.34, Sex::Female, vec![]),
    ]
}

/// The shoulder flexion profile: rest, then [`REPETITIONS`] cosine cycles 0° → 150° → 0°
/// (a table sampled every 20 ms, interpolated by a natural cubic spline).
pub fn flexion_profile() -> Profile {
    let end = REST_S + REPETITION_S * REPETITIONS as f64;
    let n = (end / 0.02).round() as usize;
    let time_s: Vec<f64> = (0..=n).map(|k| k as f64 * 0.02).collect();
    let value_deg = time_s
        .iter()
        .map(|&t| {
            if t <= REST_S {
                0.0
            } else {
                75.0 * (1.0 - (std::f64::consts::TAU * (t - REST_S) / REPETITION_S).cos())
            }
        })
        .collect();
    Profile::Table { time_s, value_deg }
}

/// The virtual-lab configuration of one member's trial number `trial` (1-based).
pub fn synth_config(member: &CohortMember, trial: usize) -> SynthConfig {
    let subject = SubjectFile {
        id: member.id.into(),
        mass_kg: member.mass_kg,
        height_m: member.height_m,
        sex: member.sex,
        processing: ProcessingConfig {
            lowpass_hz: LOWPASS_HZ,
            ..ProcessingConfig::default()
        },
        ..SubjectFile::default_child()
    };
    let index = cohort().iter().position(|c| c.id == member.id).unwrap_or(0) as u64;
    SynthConfig {
        subject,
        side: Side::Right,
        point_rate_hz: RATE_HZ,
        duration_s: REST_S + REPETITION_S * REPETITIONS as f64 + 0.5,
        iro_deg: member.iro_deg,
        shoulder: JointProfiles {
            fe: flexion_profile(),
            ..JointProfiles::default()
        },
        marker_noise_mm: 0.3,
        seed: 1000 + 17 * index + trial as u64,
        gaps: member.gaps.clone(),
        sensor: Some(SynthSensor {
            force: ExternalForceConfig::Constant {
                force_n: ROBOT_FORCE_N,
                moment_nm: [0.0; 3],
            },
            rest_s: 1.0,
            force_noise_n: 0.05,
            moment_noise_nm: 0.005,
            ..SynthSensor::default()
        }),
        ..SynthConfig::default()
    }
}

/// The demo study's Monte Carlo draws: how robust the group difference is to the BSP table
/// (each of the three tables alone, for the whole cohort) and to all four sources together
/// (a modest number of draws, so that the demo stays quick).
pub const DEMO_UNCERTAINTY: &str = "\n# How robust the comparison is to the inputs (see the report's Robustness section).\n\
    [uncertainty]\ndraws = 10\nsource_draws = 0\n";

/// Records the cohort into `dir` (`dir/<group>/<id>/static.c3d`, `flexion<k>.c3d`,
/// `subject.toml`, `truth<k>.csv`) and writes `dir/study.toml`, whose results go to
/// `results` (relative to the study file) unless `out` is given. Returns the study file.
pub fn write_cohort(
    dir: &Path,
    trials_per_subject: usize,
    out: Option<&str>,
) -> Result<PathBuf, StudyError> {
    let members = cohort();
    let trials = trials_per_subject.max(1);
    let jobs: Vec<(usize, usize)> = (0..members.len())
        .flat_map(|m| (1..=trials).map(move |t| (m, t)))
        .collect();
    jobs.par_iter().try_for_each(|&(m, t)| {
        let member = &members[m];
        let sdir = dir.join(GROUPS[member.group]).join(member.id);
        // A fresh temporary folder (removed on every error, recognised and cleaned after a
        // kill), from which the files the cohort keeps are moved.
        let stage = armdyn::output::StagingDir::new(&sdir)?;
        let tmp = stage.path().to_path_buf();
        let cfg = synth_config(member, t);
        let outs = armdyn::synth::run(&cfg, Path::new("<demo cohort>"), &tmp)?;
        let mv = |from: &Path, to: PathBuf| {
            std::fs::rename(from, &to).map_err(|source| StudyError::Io { path: to, source })
        };
        mv(&outs.dynamic_c3d, sdir.join(format!("flexion{t}.c3d")))?;
        mv(&outs.truth_csv, sdir.join(format!("truth{t}.csv")))?;
        if t == 1 {
            mv(&outs.static_c3d, sdir.join("static.c3d"))?;
            mv(&outs.subject_toml, sdir.join("subject.toml"))?;
        }
        drop(stage);
        Ok::<(), StudyError>(())
    })?;
    let mut s = String::from(
        "# The demo cohort of `armdyn demo`: virtual children recorded in armdyn's virtual lab.\n\
         title = \"armdyn demo: healthy vs affected (internal rotation position), shoulder flexion\"\n",
    );
    s += &format!("out = {:?}\n", out.unwrap_or("results"));
    s += DEMO_UNCERTAINTY;
    for (g, name) in GROUPS.iter().enumerate() {
        s += &format!("\n[[groups]]\nname = \"{name}\"\n");
        for m in members.iter().filter(|m| m.group == g) {
            let base = format!("{name}/{}", m.id);
            let list: Vec<String> = (1..=trials)
                .map(|t| format!("\"{base}/flexion{t}.c3d\""))
                .collect();
            s += &format!(
                "\n[[groups.subjects]]   # internal rotation {}°\nsubject = \"{base}/subject.toml\"\n\
                 static = \"{base}/static.c3d\"\ntrials = [{}]\n",
                m.iro_deg,
                list.join(", ")
            );
        }
    }
    let path = dir.join("study.toml");
    let mut files = Vec::new();
    crate::study::write_file(&mut files, &path, s.as_bytes())?;
    Ok(path)
}
