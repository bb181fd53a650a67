//! Calibration stage: the static pose — the stillest window of the static trial (or the frames
//! given), refused when even that window moves — then per arm the joint centres, anatomical
//! frames and cluster markers in those frames ([`crate::kinematics::calibration`]), the
//! segment lengths and the body segment parameters, and each segment's calibration residual.

use super::AnalyzeError;
use crate::kinematics::SegmentKind;
use crate::kinematics::calibration::{
    Calibration, MAX_CLUSTER_MARKERS, ShoulderCentre, calibrate, calibrate_score, canonical,
};
use crate::kinematics::markers::MarkerData;
use crate::kinematics::tracking::{TrackingOptions, track};
use crate::model::{ArmParameters, Side};
use crate::subject::{ConfigError, SubjectFile};
use crate::warning::{FrameSpan, Warning, WarningKind};
use armdyn_bsp::SegmentLengths;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Where the static trial comes from, and which of its frames to use.
#[derive(Debug, Clone)]
pub struct StaticTrial<'a> {
    source: Source<'a>,
    functional: Option<Source<'a>>,
    frames: Option<[usize; 2]>,
}

#[derive(Debug, Clone)]
enum Source<'a> {
    File(PathBuf),
    Data(&'a MarkerData),
}

impl<'a> StaticTrial<'a> {
    /// The static trial in a file (C3D or TRC), read with the subject's units; a functional
    /// trial (`shoulder_centre = "score"`) comes from the subject file's `functional_trial`.
    pub fn file(path: &Path) -> Self {
        StaticTrial {
            source: Source::File(path.to_path_buf()),
            functional: None,
            frames: None,
        }
    }

    /// Static marker data in memory.
    pub fn data(markers: &'a MarkerData) -> Self {
        StaticTrial {
            source: Source::Data(markers),
            functional: None,
            frames: None,
        }
    }

    /// With the functional trial for SCoRE given as data.
    pub fn functional(mut self, markers: &'a MarkerData) -> Self {
        self.functional = Some(Source::Data(markers));
        self
    }

    /// Uses these frames (first and last, as the file counts them) instead of the subject
    /// file's `[static]` choice (`--static-frames`).
    pub fn frames(mut self, first: usize, last: usize) -> Self {
        self.frames = Some([first, last]);
        self
    }
}

/// How the static window was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WindowChoice {
    /// The stillest window of `[static] window_s`.
    Stillest,
    /// The frames given (`[static] frames` or `--static-frames`).
    Given,
    /// The whole trial (shorter than the window).
    Whole,
}

/// One marker's movement over the static window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarkerMovement {
    /// Canonical name.
    pub marker: String,
    /// RMS distance from its mean position over the window, mm.
    pub rms_mm: f64,
}

/// The static pose: the frames of the static trial it was taken from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticWindow {
    /// The static trial.
    pub file: String,
    /// How the window was chosen.
    pub choice: WindowChoice,
    /// Its frames as the file counts them, and times.
    pub frames: FrameSpan,
    /// Each calibration marker's movement over it (RMS about its mean, after removing the
    /// subject's common translation).
    pub movement: Vec<MarkerMovement>,
}

/// One segment's calibration residual: the RMS rigid-fit residual of its calibrated markers
/// over the static window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationResidual {
    /// Side and segment, e.g. `r upper arm`.
    pub segment: String,
    /// Mean RMS residual, mm.
    pub mean_residual_mm: f64,
    /// The markers (canonical names).
    pub markers: Vec<String>,
}

/// Everything calibrated from the static trial, per side.
#[derive(Debug, Clone)]
pub struct SubjectModel {
    /// The subject file.
    pub subject: SubjectFile,
    /// Its path (for messages).
    pub subject_path: PathBuf,
    /// The static window used.
    pub static_window: StaticWindow,
    /// Calibration per side.
    pub calibrations: Vec<Calibration>,
    /// Parameters per side.
    pub parameters: Vec<ArmParameters>,
    /// Segment lengths per side.
    pub lengths: Vec<SegmentLengths>,
    /// Calibration residual per segment.
    pub residuals: Vec<CalibrationResidual>,
    /// Warnings from calibration and BSP.
    pub warnings: Vec<Warning>,
    /// The landmarks taken from probing trials (`[probing]`), as they entered the
    /// calibration.
    pub probed: Vec<super::probing::ProbedLandmark>,
}

/// Calibrates the subject's arms from a static trial and computes their segment parameters
/// with the measured segment lengths.
pub fn calibrate_subject(
    subject: &SubjectFile,
    subject_path: &Path,
    static_trial: &StaticTrial<'_>,
) -> Result<SubjectModel, AnalyzeError> {
    let units = subject.processing.point_units.as_deref();
    fn read<'b>(
        s: &Source<'b>,
        units: Option<&str>,
    ) -> Result<std::borrow::Cow<'b, MarkerData>, AnalyzeError> {
        Ok(match s {
            Source::File(p) => std::borrow::Cow::Owned(MarkerData::read(p, units)?),
            Source::Data(d) => std::borrow::Cow::Borrowed(*d),
        })
    }
    let full = read(&static_trial.source, units)?;
    let functional = match (
        &static_trial.functional,
        &subject.processing.functional_trial,
    ) {
        (Some(f), _) => Some(read(f, units)?),
        (None, Some(f)) => {
            let p = subject_path.parent().unwrap_or(Path::new(".")).join(f);
            Some(std::borrow::Cow::Owned(MarkerData::read(&p, units)?))
        }
        (None, None) => None,
    };
    let mut label_warnings = check_labels(subject, subject_path, &full)?;
    let frames = static_trial.frames.or(subject.static_pose.frames);
    let (mut markers, static_window) = static_window(subject, subject_path, &full, frames)?;
    let probed = super::probing::add_probed_landmarks(
        subject,
        subject_path,
        &mut markers,
        &mut label_warnings,
    )?;
    super::probing::check_probed_places(subject, subject_path, &markers, &probed)?;
    let mut model = calibrate_model(
        subject,
        subject_path,
        &markers,
        functional.as_deref(),
        static_window,
    )?;
    model.probed = probed;
    label_warnings.extend(super::marker_positions::check(&model, &full.source)?);
    let frozen = super::marker_positions::frozen_markers(&full);
    label_warnings.extend(frozen_warnings(subject, &full, &frozen));
    check_gravity(&model, &markers, &frozen, &mut label_warnings)?;
    check_sides(&model)?;
    label_warnings.extend(gravity_warning(subject, subject_path));
    label_warnings.extend(unused_clusters(&model, &full));
    label_warnings.extend(super::external_load::no_sensor_warning(
        subject,
        subject_path,
    ));
    label_warnings.append(&mut model.warnings);
    model.warnings = label_warnings;
    Ok(model)
}

/// Names the mapped cluster markers of segments the static trial could not calibrate (a hand
/// cluster without MH2/MH5, a clavicle cluster without SC/AC, a thorax cluster without the
/// thorax landmarks): they are in the file and in `[labels]`, and are not used.
fn unused_clusters(model: &SubjectModel, full: &MarkerData) -> Vec<Warning> {
    let labels = &model.subject.labels;
    let mut out = Vec::new();
    for cal in &model.calibrations {
        let missing = [
            (
                SegmentKind::Thorax,
                cal.thorax.is_none(),
                "the thorax landmarks IJ, PX, C7, T8",
            ),
            (
                SegmentKind::Clavicle,
                cal.clavicle.is_none(),
                "SC and AC (and a thorax)",
            ),
            (SegmentKind::Hand, cal.hand.is_none(), "MH2 and MH5"),
        ];
        for (kind, absent, needs) in missing {
            if !absent || (kind == SegmentKind::Thorax && cal.side != model.subject.sides[0]) {
                continue;
            }
            let unused: Vec<String> = (1..=crate::kinematics::calibration::MAX_CLUSTER_MARKERS)
                .map(|k| {
                    crate::kinematics::calibration::canonical(
                        cal.side,
                        kind,
                        &format!("{}{k}", kind.cluster_prefix()),
                    )
                })
                .filter(|name| full.find(name, labels).is_some())
                .collect();
            if unused.is_empty() {
                continue;
            }
            let names: Vec<String> = unused
                .iter()
                .map(|n| match labels.get(n) {
                    Some(l) => format!("{n} ('{l}')"),
                    None => n.clone(),
                })
                .collect();
            out.push(
                Warning::new(
                    WarningKind::UnusedInput,
                    format!(
                        "{} {}: its cluster markers {} are in the static trial, but the segment is not calibrated (it needs {needs}): they are not used",
                        cal.side,
                        kind.name(),
                        names.join(", ")
                    ),
                )
                .file(&full.source)
                .side(cal.side)
                .segment(kind.name())
                .markers(&unused),
            );
        }
    }
    out
}

/// The largest angle between the static thorax's long axis and −gravity accepted for an
/// upright subject, degrees: a wrong `gravity` (a Y-up lab with the default −Z) is 90° off.
pub const MAX_THORAX_TILT_DEG: f64 = 45.0;

/// Refuses an arm whose shoulder centre lies on the other side of the static thorax's
/// sagittal plane (in the arm's right-equivalent space, where every arm is a right one: its
/// GH must lie along the thorax's +Z): the right and left markers are exchanged. The pose
/// sources make the same check ([`super::poses::check_poses`]).
fn check_sides(model: &SubjectModel) -> Result<(), AnalyzeError> {
    for cal in &model.calibrations {
        let Some(t) = cal.thorax.as_ref() else {
            continue;
        };
        let z = t.static_frame.rotation.column(2);
        let d = (cal.upper_arm.static_frame.origin - t.static_frame.origin).dot(&z);
        if d < 0.0 {
            let (here, there) = match cal.side {
                Side::Right => ("right", "left"),
                Side::Left => ("left", "right"),
            };
            return Err(ConfigError::new(
                &model.subject_path,
                "labels",
                format!(
                    "{}: the {} shoulder centre (GH) lies on the subject's {there}, {:.0} mm across the static thorax's sagittal plane: a {here} shoulder cannot lie there. Are the right and left markers exchanged (in the trial's labels or in [labels])?",
                    model.static_window.file,
                    cal.side,
                    -1000.0 * d
                ),
            )
            .into());
        }
    }
    Ok(())
}

/// The warning of a gravity deliberately not Earth's ([`SubjectFile::gravity_note`]).
pub(crate) fn gravity_warning(subject: &SubjectFile, subject_path: &Path) -> Option<Warning> {
    subject.gravity_note().map(|m| {
        Warning::new(WarningKind::Calibration, m)
            .note()
            .file(subject_path)
    })
}

/// The thorax's upward (long, ISB Y) axis in the lab that a `gravity` is checked against, and
/// what it is (for the message: "the static thorax", "the thorax poses 'torso_4X4' of
/// trial.c3d (their mean over 412 frames)").
#[derive(Debug, Clone)]
pub(crate) struct ThoraxUp {
    /// The axis in the lab (any length).
    pub up: nalgebra::Vector3<f64>,
    /// What it is.
    pub what: String,
}

/// The static trial's gravity check ([`check_gravity_against`] with the static thorax): the
/// `frozen` markers of the static trial ([`super::marker_positions::frozen_markers`]) are left
/// out of it — a thorax that rests on one of them is no evidence, and their heights are not
/// counted.
fn check_gravity(
    model: &SubjectModel,
    markers: &MarkerData,
    frozen: &[super::marker_positions::FrozenMarker],
    warnings: &mut Vec<Warning>,
) -> Result<(), AnalyzeError> {
    let labels = &model.subject.labels;
    let named = |n: &str| match labels.get(n) {
        Some(l) => format!("{n} '{l}'"),
        None => n.to_string(),
    };
    let is_frozen = |n: &str| {
        let label = labels.get(n).map_or(n, String::as_str);
        frozen
            .iter()
            .any(|f| f.label == label || f.label.rsplit(':').next() == Some(label))
    };
    let landmarks = SegmentKind::Thorax.landmarks();
    let thorax_frozen: Vec<String> = landmarks
        .iter()
        .filter(|n| is_frozen(n))
        .map(|n| named(n))
        .collect();
    // The long axis Y lies in the sagittal plane, which the left arm's reflection keeps.
    let thorax = model
        .calibrations
        .iter()
        .find_map(|c| c.thorax.as_ref())
        .filter(|_| thorax_frozen.is_empty())
        .map(|t| ThoraxUp {
            up: t.static_frame.rotation.column(1).into_owned(),
            what: "the static thorax".into(),
        });
    let left_out = LeftOut {
        thorax_rests_on: Some(
            landmarks
                .iter()
                .map(|n| named(n))
                .collect::<Vec<_>>()
                .join(", "),
        ),
        markers: frozen.iter().map(|f| f.label.clone()).collect(),
        no_thorax: (!thorax_frozen.is_empty()).then(|| {
            format!(
                "the static thorax rests on the frozen {} (left out)",
                thorax_frozen.join(", ")
            )
        }),
    };
    check_gravity_with(
        &model.subject,
        &model.subject_path,
        thorax,
        markers,
        "the static trial",
        &left_out,
        warnings,
    )
}

/// The `frozen-marker` warnings of the static trial's frozen markers
/// ([`super::marker_positions::frozen_markers`]) that the calibration uses, each named with
/// its canonical name and label; those it does not use are named together.
fn frozen_warnings(
    subject: &SubjectFile,
    full: &MarkerData,
    frozen: &[super::marker_positions::FrozenMarker],
) -> Vec<Warning> {
    use super::marker_positions::{FROZEN_RMS_MM, ORIGIN_RADIUS_MM};
    let moving: Vec<f64> = super::marker_positions::movement(full)
        .iter()
        .flatten()
        .map(|(r, _)| r * 1000.0)
        .collect();
    let mut sorted = moving.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let used = calibration_names(subject);
    let mut out = Vec::new();
    let mut unused = Vec::new();
    for f in frozen {
        let how = {
            let mut how = Vec::new();
            if f.rms_mm < FROZEN_RMS_MM {
                how.push(format!(
                    "does not move ({:.3} mm RMS over the static trial, while its markers move {median:.1} mm by their median)",
                    f.rms_mm
                ));
            }
            if f.mean.norm() * 1000.0 < ORIGIN_RADIUS_MM {
                how.push(format!(
                    "sits {:.0} mm from the lab's origin (within {ORIGIN_RADIUS_MM} mm), at ({:.1}, {:.1}, {:.1}) mm",
                    f.mean.norm() * 1000.0,
                    f.mean.x * 1000.0,
                    f.mean.y * 1000.0,
                    f.mean.z * 1000.0
                ));
            }
            how.join(" and ")
        };
        let names: Vec<&String> = used
            .iter()
            .filter(|n| full.find(n, &subject.labels) == Some(f.index))
            .collect();
        if names.is_empty() {
            unused.push(format!("'{}' ({how})", f.label));
            continue;
        }
        let canonical: Vec<String> = names.iter().map(|n| n.to_string()).collect();
        out.push(
            Warning::new(
                WarningKind::FrozenMarker,
                format!(
                    "{}{} {how}: a placeholder, not a marker on the subject; it is left out of the gravity check, and what it defines is suspect (check the static trial's marker)",
                    canonical.join(", "),
                    if canonical.contains(&f.label) {
                        String::new()
                    } else {
                        format!(" ('{}')", f.label)
                    }
                ),
            )
            .file(&full.source)
            .markers(&canonical),
        );
    }
    if !unused.is_empty() {
        out.push(
            Warning::new(
                WarningKind::FrozenMarker,
                format!(
                    "the static trial's markers {}, which the calibration does not use: placeholders, left out of the gravity check",
                    unused.join(", ")
                ),
            )
            .file(&full.source),
        );
    }
    out
}

/// What the static trial's gravity evidence leaves out: frozen markers (their labels), and
/// why the static thorax is no evidence.
#[derive(Debug, Clone, Default)]
pub(crate) struct LeftOut {
    /// Labels of the markers whose heights are not counted.
    pub markers: Vec<String>,
    /// Why there is no thorax to check against, when there is one in the model.
    pub no_thorax: Option<String>,
    /// The landmarks the thorax rests on, with their labels (`IJ 'MAN', PX 'XIP', …`).
    pub thorax_rests_on: Option<String>,
}

/// The gravity check of every pose source (the static calibration, ROTATION poses, Plug-in
/// Gait), once it has poses: `gravity`'s size first (Earth's, unless `gravity_not_earth`);
/// then, unless `[static] lying`, its direction — refused when `thorax`'s upward axis is more
/// than [`MAX_THORAX_TILT_DEG`] from −gravity; without a thorax, against the file's own
/// vertical (a C3D's POINT:Y_SCREEN) or the heights of `markers` (the data of `source`),
/// with a warning when neither tells.
pub(crate) fn check_gravity_against(
    subject: &SubjectFile,
    subject_path: &Path,
    thorax: Option<ThoraxUp>,
    markers: &MarkerData,
    source: &str,
    warnings: &mut Vec<Warning>,
) -> Result<(), AnalyzeError> {
    check_gravity_with(
        subject,
        subject_path,
        thorax,
        markers,
        source,
        &LeftOut::default(),
        warnings,
    )
}

/// [`check_gravity_against`], with the markers and the thorax the evidence leaves out.
fn check_gravity_with(
    subject: &SubjectFile,
    subject_path: &Path,
    thorax: Option<ThoraxUp>,
    markers: &MarkerData,
    source: &str,
    left_out: &LeftOut,
    warnings: &mut Vec<Warning>,
) -> Result<(), AnalyzeError> {
    if let Some(e) = subject.gravity_size_error(subject_path) {
        return Err(e.into());
    }
    // Its direction only (scaled so that a deliberate 1e300 does not overflow); zero gravity
    // (deliberate, `gravity_not_earth`) has none to check.
    let g = nalgebra::Vector3::from(subject.gravity);
    if subject.static_pose.lying || g.amax() == 0.0 {
        return Ok(());
    }
    let g = g / g.amax();
    let heights = Heights::new(markers, left_out);
    let Some(thorax) = thorax else {
        let no_thorax = left_out
            .no_thorax
            .as_deref()
            .unwrap_or("no thorax to check the posture with");
        // Without a thorax, the file's own word on the lab's vertical (a C3D's POINT:Y_SCREEN)
        // where it has one.
        if let Some(up) = markers.vertical_hint {
            let angle = up.angle(&(-g)).to_degrees();
            if angle.is_nan() || angle > MAX_THORAX_TILT_DEG {
                let axis = ["X", "Y", "Z"][up.iamax()];
                let sign = if up[up.iamax()] > 0.0 { "+" } else { "−" };
                return Err(ConfigError::new(
                    subject_path,
                    "gravity",
                    format!(
                        "{:?} m/s² is {angle:.0}° from the lab's upward axis {sign}{axis} that {} states (POINT:Y_SCREEN; {no_thorax}): set gravity accordingly, or set [static] lying = true",
                        subject.gravity,
                        markers.source.display()
                    ),
                )
                .into());
            }
            return Ok(());
        }
        // Else the markers' heights: a subject below the lab's floor along
        // −gravity, while another axis puts every marker at a human height, is a lab whose
        // vertical is that axis.
        if let Some(below_m) = heights.below_floor(&-g)
            && let axes = heights.human_axes()
            && !axes.is_empty()
        {
            let axis = axes.join(" or ");
            return Err(ConfigError::new(
                subject_path,
                "gravity",
                format!(
                    "{:?} m/s² puts {source}'s markers {:.2} m below the lab's floor (median height along −gravity of {}; {no_thorax}), while along {axis} every marker is at a human height: the lab's vertical looks like {axis} (set gravity accordingly), or set [static] lying = true",
                    subject.gravity,
                    -below_m,
                    heights.named()
                ),
            )
            .into());
        }
        warnings.push(
            Warning::new(
                WarningKind::Calibration,
                match &left_out.no_thorax {
                    None => format!(
                        "no thorax in {source}: gravity = {:?} cannot be checked against the subject's posture (only against the markers' heights)",
                        subject.gravity
                    ),
                    Some(why) => format!(
                        "{why}: gravity = {:?} cannot be checked against the subject's posture (only against the heights of {})",
                        subject.gravity,
                        heights.named()
                    ),
                },
            )
            .note()
            .file(&markers.source),
        );
        return Ok(());
    };
    let up = thorax.up;
    let angle = up.angle(&(-g)).to_degrees();
    if angle.is_nan() || angle > MAX_THORAX_TILT_DEG {
        let i = up.iamax();
        let axis = ["X", "Y", "Z"][i];
        let sign = if up[i] > 0.0 { "" } else { "−" };
        let refuse = |m: String| Err(ConfigError::new(subject_path, "gravity", m).into());
        let rests_on = left_out
            .thorax_rests_on
            .as_ref()
            .map_or(String::new(), |l| format!(" (from {l})"));
        // Never the advice that most markers contradict: a thorax whose upward axis puts them
        // below the lab's floor rests on wrong landmarks.
        if let Some(below_m) = heights.below_floor(&nalgebra::Vector3::ith(i, up[i].signum())) {
            let other = match markers.vertical_hint {
                Some(h) => format!(
                    "; {} states that the lab's vertical is {}{} (POINT:Y_SCREEN)",
                    markers.source.display(),
                    if h[h.iamax()] > 0.0 { "+" } else { "−" },
                    ["X", "Y", "Z"][h.iamax()]
                ),
                None => match heights.human_axes().as_slice() {
                    [] => String::new(),
                    axes => format!(
                        "; along {} every marker is at a human height",
                        axes.join(" or ")
                    ),
                },
            };
            return refuse(format!(
                "{:?} m/s² is {angle:.0}° from {}'s upward axis{rests_on} (limit {MAX_THORAX_TILT_DEG}°), which points along {sign}{axis}; but along {sign}{axis} {source}'s markers lie {:.2} m below the lab's floor (median height of {}): the thorax landmarks are not where their labels say (check them in [labels] and in the static trial){other}",
                subject.gravity,
                thorax.what,
                -below_m,
                heights.named()
            ));
        }
        return refuse(format!(
            "{:?} m/s² is {angle:.0}° from {}'s upward axis{rests_on} (limit {MAX_THORAX_TILT_DEG}°): the lab's vertical looks like {sign}{axis} (set gravity accordingly), or set [static] lying = true for a subject who is not upright",
            subject.gravity, thorax.what
        ));
    }
    Ok(())
}

/// Heights above the lab's floor that a marker on a seated or standing subject can have, m.
const HUMAN_HEIGHTS_M: std::ops::RangeInclusive<f64> = 0.05..=2.5;

/// The markers' mean positions that the gravity check's heights rest on (those of
/// [`LeftOut`] left out), with their labels.
struct Heights<'a> {
    means: Vec<(&'a str, nalgebra::Vector3<f64>)>,
    left_out: &'a [String],
}

impl<'a> Heights<'a> {
    fn new(markers: &'a MarkerData, left_out: &'a LeftOut) -> Self {
        let means = markers
            .labels
            .iter()
            .zip(&markers.positions)
            .filter(|(l, _)| !left_out.markers.contains(l))
            .filter_map(|(l, p)| {
                let finite: Vec<&nalgebra::Vector3<f64>> = p
                    .iter()
                    .filter(|v| v.iter().all(|c| c.is_finite()))
                    .collect();
                (!finite.is_empty()).then(|| {
                    (
                        l.as_str(),
                        finite.iter().copied().sum::<nalgebra::Vector3<f64>>()
                            / finite.len() as f64,
                    )
                })
            })
            .collect();
        Heights {
            means,
            left_out: &left_out.markers,
        }
    }

    /// The markers' median height along `up` (any length), when it is more than 5 cm below
    /// the lab's floor (most markers contradict `up`); `None` with fewer than 3 markers.
    fn below_floor(&self, up: &nalgebra::Vector3<f64>) -> Option<f64> {
        let up = up.try_normalize(0.0)?;
        if self.means.len() < 3 {
            return None;
        }
        let mut heights: Vec<f64> = self.means.iter().map(|(_, m)| m.dot(&up)).collect();
        let mid = heights.len() / 2;
        let median = *heights.select_nth_unstable_by(mid, f64::total_cmp).1;
        (median < -0.05).then_some(median)
    }

    /// The signed lab axes (`+Y`, …) along which every marker is at a human height.
    fn human_axes(&self) -> Vec<String> {
        (0..3)
            .flat_map(|axis| [(axis, 1.0), (axis, -1.0)])
            .filter(|&(axis, sign)| {
                self.means
                    .iter()
                    .all(|(_, m)| HUMAN_HEIGHTS_M.contains(&(sign * m[axis])))
            })
            .map(|(axis, sign)| {
                format!(
                    "{}{}",
                    if sign > 0.0 { "+" } else { "−" },
                    ["X", "Y", "Z"][axis]
                )
            })
            .collect()
    }

    /// "its 12 markers (MAN, XIP, …; left out, frozen: 'T3')", for a message.
    fn named(&self) -> String {
        const SHOWN: usize = 8;
        let mut names: Vec<&str> = self.means.iter().take(SHOWN).map(|(l, _)| *l).collect();
        if self.means.len() > SHOWN {
            names.push("…");
        }
        let left = if self.left_out.is_empty() {
            String::new()
        } else {
            format!(
                "; left out, frozen: {}",
                self.left_out
                    .iter()
                    .map(|l| format!("'{l}'"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        format!(
            "its {} markers ({}{left})",
            self.means.len(),
            names.join(", ")
        )
    }
}

/// Whether a canonical name is a cluster (tracking) marker (`RUA1`, `TH2`) rather than a
/// landmark (`RGH`, `MH2`).
fn is_cluster_name(name: &str) -> bool {
    let base = name.trim_end_matches(|c: char| c.is_ascii_digit());
    let bare = base.strip_prefix(['R', 'L']).unwrap_or(base);
    base.len() < name.len()
        && [
            SegmentKind::Thorax,
            SegmentKind::Clavicle,
            SegmentKind::UpperArm,
            SegmentKind::Forearm,
            SegmentKind::Hand,
        ]
        .iter()
        .any(|k| base == k.cluster_prefix() || bare == k.cluster_prefix())
}

/// Checks `[labels]` against the model and the static trial: an unknown canonical name is an
/// error (with the closest known name), as are two names on one label and a mapped landmark
/// missing from the static trial; a mapped cluster marker missing from it is a warning.
fn check_labels(
    subject: &SubjectFile,
    subject_path: &Path,
    full: &MarkerData,
) -> Result<Vec<Warning>, AnalyzeError> {
    let used = calibration_names(subject);
    let both = SubjectFile {
        sides: vec![Side::Right, Side::Left],
        ..subject.clone()
    };
    let mut known = calibration_names(&both);
    if let Some(m) = subject.sensor.as_ref().and_then(|s| s.markers.as_ref()) {
        known.extend(m.iter().cloned());
    }
    // A marker the calibration uses whose label names two markers of the static trial: which
    // one to take is a guess.
    let sensor_markers = subject.sensor.as_ref().and_then(|s| s.markers.as_ref());
    full.check_unambiguous(
        used.iter().chain(sensor_markers.into_iter().flatten()),
        &subject.labels,
    )?;
    let mut warnings = Vec::new();
    let mut by_label: std::collections::BTreeMap<&str, &str> = Default::default();
    for (name, label) in &subject.labels {
        let key = format!("labels.{name}");
        if !known.contains(name) {
            let suggestion = crate::subject::closest_name(name, known.iter().map(String::as_str));
            // A lab's own label written as the key: the marker sets say which marker it is.
            let lab = crate::subject::marker_sets::canonical_of(name);
            return Err(ConfigError::new(
                subject_path,
                key,
                match (lab, suggestion) {
                    (Some((k, set)), _) => format!(
                        "'{name}' is not a marker of the model but a label of the {set} marker set, where it is {k}: write {k} = \"{name}\""
                    ),
                    (None, Some(k)) => format!(
                        "'{name}' is not a marker of the model (did you mean '{k}'?)"
                    ),
                    (None, None) => format!(
                        "'{name}' is not a marker of the model (landmarks such as IJ, RGH, REL, REM, RRS, RUS; clusters such as RUA1, RFA1)"
                    ),
                },
            )
            .into());
        }
        if known.contains(label)
            && label != name
            && !subject.labels.contains_key(label)
            && full.find(label, &subject.labels).is_some()
        {
            // Deliberate at times (the acromion as both AC and the shoulder centre), so said,
            // not refused.
            warnings.push(
                Warning::new(
                    WarningKind::Labels,
                    format!(
                        "label '{label}' stands for both {name} (mapped) and {label} (its own name): one marker plays both parts"
                    ),
                )
                .file(&full.source)
                .markers(&[name.as_str(), label.as_str()]),
            );
        }
        // One label in two roles is allowed: a landmark and a tracking marker (Rancho's RTB,
        // the shoulder's landmark and an upper-arm cluster marker).
        if let Some(other) = by_label.insert(label.as_str(), name.as_str())
            && is_cluster_name(other) == is_cluster_name(name)
        {
            return Err(ConfigError::new(
                subject_path,
                key,
                format!("label '{label}' is also given to '{other}': one label names one marker (or one landmark and one tracking marker)"),
            )
            .into());
        }
        let sensor = subject
            .sensor
            .as_ref()
            .and_then(|s| s.markers.as_ref())
            .is_some_and(|m| m.contains(name));
        if (used.contains(name) || sensor) && full.find(name, &subject.labels).is_none() {
            let landmark = ![
                SegmentKind::Thorax,
                SegmentKind::Clavicle,
                SegmentKind::UpperArm,
                SegmentKind::Forearm,
                SegmentKind::Hand,
            ]
            .into_iter()
            .any(|kind| kind.is_cluster_marker(name));
            if landmark && !sensor {
                return Err(ConfigError::new(
                    subject_path,
                    key,
                    format!(
                        "landmark {name} is mapped to label '{label}', which is not in {}",
                        full.source.display()
                    ),
                )
                .into());
            }
            warnings.push(
                Warning::new(
                    WarningKind::Labels,
                    format!(
                        "{name} is mapped to label '{label}', which is not in the static trial: that marker is not used"
                    ),
                )
                .file(&full.source)
                .markers(std::slice::from_ref(name)),
            );
        }
    }
    Ok(warnings)
}

/// The canonical names of every marker the calibration may use.
fn calibration_names(subject: &SubjectFile) -> Vec<String> {
    let mut names: Vec<String> = SegmentKind::Thorax
        .landmarks()
        .iter()
        .map(|s| s.to_string())
        .collect();
    for &side in &subject.sides {
        for kind in [
            SegmentKind::Clavicle,
            SegmentKind::UpperArm,
            SegmentKind::Forearm,
            SegmentKind::Hand,
        ] {
            for l in kind.landmarks() {
                names.push(canonical(side, kind, l));
            }
            for k in 1..=MAX_CLUSTER_MARKERS {
                names.push(canonical(
                    side,
                    kind,
                    &format!("{}{k}", kind.cluster_prefix()),
                ));
            }
        }
        for l in ["GH", "SHA", "SHP"] {
            names.push(canonical(side, SegmentKind::UpperArm, l));
        }
    }
    for k in 1..=MAX_CLUSTER_MARKERS {
        names.push(format!("TH{k}"));
    }
    names.sort();
    names.dedup();
    names
}

/// Per marker, prefix sums over frames of the position, its square and the sample count.
struct Prefix {
    sum: Vec<[f64; 3]>,
    sq: Vec<f64>,
    count: Vec<usize>,
}

impl Prefix {
    fn new(p: &[nalgebra::Vector3<f64>]) -> Self {
        let n = p.len();
        let (mut sum, mut sq, mut count) = (
            Vec::with_capacity(n + 1),
            Vec::with_capacity(n + 1),
            Vec::with_capacity(n + 1),
        );
        let (mut s, mut q, mut c) = ([0.0; 3], 0.0, 0usize);
        sum.push(s);
        sq.push(q);
        count.push(c);
        for v in p {
            if v.iter().all(|x| x.is_finite()) {
                for i in 0..3 {
                    s[i] += v[i];
                }
                q += v.norm_squared();
                c += 1;
            }
            sum.push(s);
            sq.push(q);
            count.push(c);
        }
        Prefix { sum, sq, count }
    }

    /// Samples and RMS distance from the mean over frames `a..b`, m.
    fn window(&self, a: usize, b: usize) -> (usize, f64) {
        let c = self.count[b] - self.count[a];
        if c == 0 {
            return (0, f64::NAN);
        }
        let inv = 1.0 / c as f64;
        let mean2: f64 = (0..3)
            .map(|i| ((self.sum[b][i] - self.sum[a][i]) * inv).powi(2))
            .sum();
        let var = (self.sq[b] - self.sq[a]) * inv - mean2;
        (c, var.max(0.0).sqrt())
    }
}

/// Chooses the static window, refuses a moving one, and returns the static data cropped to it.
fn static_window(
    subject: &SubjectFile,
    subject_path: &Path,
    full: &MarkerData,
    frames: Option<[usize; 2]>,
) -> Result<(MarkerData, StaticWindow), AnalyzeError> {
    let cfg = &subject.static_pose;
    let tl = full.timeline();
    let n = full.frame_count();
    let file = full.source.clone();
    if n == 0 {
        return Err(AnalyzeError::Static {
            at: None,
            file,
            message: "the static trial holds no frames".into(),
        });
    }
    let used: Vec<(String, usize)> = calibration_names(subject)
        .into_iter()
        .filter_map(|name| full.find(&name, &subject.labels).map(|i| (name, i)))
        .collect();
    // The subject's common translation per frame (each marker's deviation from its own mean,
    // averaged over the markers seen): a static pose is a posture, so a subject on a rolling
    // chair or swaying as a whole is still; what must not change is the markers' configuration.
    let means: Vec<Option<nalgebra::Vector3<f64>>> =
        used.iter().map(|(_, i)| full.mean(*i)).collect();
    let translation: Vec<nalgebra::Vector3<f64>> = (0..n)
        .map(|k| {
            let (sum, c) = used.iter().zip(&means).fold(
                (nalgebra::Vector3::zeros(), 0usize),
                |(s, c), ((_, i), m)| match m {
                    Some(m) if full.positions[*i][k].iter().all(|x| x.is_finite()) => {
                        (s + (full.positions[*i][k] - m), c + 1)
                    }
                    _ => (s, c),
                },
            );
            if c > 0 {
                sum / c as f64
            } else {
                nalgebra::Vector3::zeros()
            }
        })
        .collect();
    let mut posture = full.clone();
    for p in &mut posture.positions {
        for (v, t) in p.iter_mut().zip(&translation) {
            *v -= t;
        }
    }
    let prefix: Vec<Prefix> = used
        .iter()
        .map(|(_, i)| Prefix::new(&posture.positions[*i]))
        .collect();
    let (start, len, choice) = match frames {
        Some([a, b]) => {
            let range = super::Crop::Frames { first: a, last: b }
                .range(&tl)
                .map_err(|e| {
                    AnalyzeError::Config(ConfigError::new(
                        subject_path,
                        "static.frames",
                        format!("{e} (in {})", full.source.display()),
                    ))
                })?;
            (range.start, range.len(), WindowChoice::Given)
        }
        None => {
            let w = (cfg.window_s * full.rate_hz).round().max(1.0) as usize;
            if w >= n {
                (0, n, WindowChoice::Whole)
            } else {
                // The window whose worst marker moves least; windows where a marker that is
                // seen elsewhere in the trial has fewer than half the frames are passed over
                // while any window has them all.
                let present: Vec<bool> = prefix.iter().map(|p| p.count[n] > 0).collect();
                let score = |s: usize, strict: bool| -> Option<f64> {
                    let mut worst = 0.0f64;
                    for (p, &seen) in prefix.iter().zip(&present) {
                        let (c, rms) = p.window(s, s + w);
                        if c * 2 < w {
                            if strict && seen {
                                return None;
                            }
                            continue;
                        }
                        worst = worst.max(rms);
                    }
                    Some(worst)
                };
                let best = |strict: bool| {
                    (0..=n - w)
                        .filter_map(|s| score(s, strict).map(|v| (s, v)))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                };
                let (s, _) = best(true).or_else(|| best(false)).unwrap_or((0, 0.0));
                (s, w, WindowChoice::Stillest)
            }
        }
    };
    let movement: Vec<MarkerMovement> = used
        .iter()
        .zip(&prefix)
        .filter_map(|((name, _), p)| {
            let (c, rms) = p.window(start, start + len);
            (c > 0).then(|| MarkerMovement {
                marker: name.clone(),
                rms_mm: rms * 1000.0,
            })
        })
        .collect();
    let span = tl.span(start, start + len - 1);
    if let Some(worst) = movement
        .iter()
        .max_by(|a, b| a.rms_mm.total_cmp(&b.rms_mm))
        .filter(|m| m.rms_mm > cfg.max_movement_mm)
    {
        let how = match choice {
            WindowChoice::Given => "the static frames given".to_string(),
            _ => format!("even the stillest {:.2} s of it", len as f64 / full.rate_hz),
        };
        return Err(AnalyzeError::Static {
            at: Some(Box::new((span, worst.marker.clone()))),
            file,
            message: format!(
                "the static trial is not still: in {how} ({span}) marker {} moves {:.1} mm RMS (limit {} mm, [static] max_movement_mm). Choose frames where the subject stands still with [static] frames = [FIRST, LAST] or --static-frames FIRST:LAST (as the file counts them), or record a static trial",
                worst.marker, worst.rms_mm, cfg.max_movement_mm
            ),
        });
    }
    // The static data: the window, with the common translation removed (its mean kept).
    let mean_t = translation[start..start + len]
        .iter()
        .sum::<nalgebra::Vector3<f64>>()
        / len as f64;
    let mut markers = posture;
    markers.crop(start..start + len);
    for p in &mut markers.positions {
        for v in p.iter_mut() {
            *v += mean_t;
        }
    }
    Ok((
        markers,
        StaticWindow {
            file: full.source.display().to_string(),
            choice,
            frames: span,
            movement,
        },
    ))
}

/// A measured segment length more than this factor off the one the stature predicts is an
/// error: the marker unit (`point_units`, `--units`) or the stature is wrong, or the landmarks
/// are not this subject's. (Within it, the body segment parameters warn beyond 0.6–1.6×.)
pub const LENGTH_ERROR_FACTOR: f64 = 3.0;

/// Refuses measured upper-arm, forearm and hand lengths far off the stature's prediction.
/// The body segment parameters of `side` for `lengths`, their notes added to `warnings`.
pub(crate) fn arm_parameters(
    subject: &SubjectFile,
    subject_path: &Path,
    side: Side,
    lengths: &SegmentLengths,
    warnings: &mut Vec<Warning>,
) -> Result<armdyn_bsp::BodySegmentParameters, AnalyzeError> {
    let bsp = subject.body_segment_parameters(side, lengths, subject_path)?;
    warnings.extend(
        bsp.warnings
            .iter()
            .map(|w| Warning::new(WarningKind::Bsp, w.clone()).side(side)),
    );
    Ok(bsp)
}

pub(crate) fn check_lengths(
    subject: &SubjectFile,
    subject_path: &Path,
    static_trial: &Path,
    side: Side,
    measured: &SegmentLengths,
    from_stature: &SegmentLengths,
) -> Result<(), AnalyzeError> {
    for (segment, m, s) in [
        ("upper arm", measured.upper_arm_m, from_stature.upper_arm_m),
        ("forearm", measured.forearm_m, from_stature.forearm_m),
        ("hand", measured.hand_m, from_stature.hand_m),
    ] {
        let factor = (m / s).max(s / m);
        if !factor.is_finite() || factor > LENGTH_ERROR_FACTOR {
            return Err(AnalyzeError::Static {
                at: None,
                file: static_trial.to_path_buf(),
                message: format!(
                    "{side} {segment}: the static trial's landmarks make it {:.1} mm long, {factor:.1}× off the {:.1} mm a stature of {} m predicts (limit {LENGTH_ERROR_FACTOR}×): check the marker unit (point_units, --units), height_m in {}, and that the static trial is this subject's",
                    m * 1000.0,
                    s * 1000.0,
                    subject.height_m,
                    subject_path.display()
                ),
            });
        }
    }
    Ok(())
}

fn calibrate_model(
    subject: &SubjectFile,
    subject_path: &Path,
    markers: &MarkerData,
    functional: Option<&MarkerData>,
    static_window: StaticWindow,
) -> Result<SubjectModel, AnalyzeError> {
    let static_trial = markers.source.as_path();
    let warnings: Vec<Warning> = markers
        .warnings
        .iter()
        .map(|w| Warning::new(WarningKind::Reader, w.clone()).file(static_trial))
        .collect();
    let mut model = SubjectModel {
        subject: subject.clone(),
        subject_path: subject_path.to_path_buf(),
        static_window,
        calibrations: Vec::new(),
        parameters: Vec::new(),
        lengths: Vec::new(),
        residuals: Vec::new(),
        warnings,
        probed: Vec::new(),
    };
    let note = |side: Side, w: &str| {
        Warning::new(WarningKind::Calibration, format!("{side} {w}"))
            .note()
            .file(static_trial)
            .side(side)
    };
    for &side in &subject.sides {
        let cal = if subject.processing.shoulder_centre == ShoulderCentre::Score {
            let functional = functional.ok_or_else(|| {
                ConfigError::new(
                    subject_path,
                    "processing.functional_trial",
                    "shoulder_centre = \"score\" needs a functional trial",
                )
            })?;
            calibrate_score(
                markers,
                functional,
                side,
                &subject.labels,
                &subject.processing.tracking(),
            )?
            .0
        } else {
            calibrate(
                markers,
                side,
                &subject.labels,
                subject.processing.shoulder_centre,
            )?
        };
        let from_stature = SegmentLengths::from_stature(subject.height_m, subject.sex)
            .map_err(|e| ConfigError::new(subject_path, "height_m", e.to_string()))?;
        let lengths = SegmentLengths {
            upper_arm_m: cal.upper_arm_length_m,
            forearm_m: cal.forearm_length_m,
            hand_m: cal.hand_length_m.unwrap_or(from_stature.hand_m),
            thorax_m: from_stature.thorax_m,
        };
        if cal.hand_length_m.is_none() {
            model.warnings.push(note(
                side,
                &format!(
                    "hand length from stature ({:.3} m): no hand landmarks",
                    lengths.hand_m
                ),
            ));
        }
        let bsp = arm_parameters(subject, subject_path, side, &lengths, &mut model.warnings)?;
        model.warnings.extend(cal.warnings.iter().map(|w| {
            Warning::new(WarningKind::Calibration, w.clone())
                .file(static_trial)
                .side(side)
        }));
        model.warnings.extend(cal.notes.iter().map(|w| {
            Warning::new(WarningKind::Calibration, w.clone())
                .note()
                .file(static_trial)
                .side(side)
        }));
        model.warnings.extend(cal.axis_warnings.iter().cloned());
        check_lengths(
            subject,
            subject_path,
            static_trial,
            side,
            &lengths,
            &from_stature,
        )?;
        // The calibration residual: the calibrated markers fitted, unfiltered, through the
        // static window.
        let raw = TrackingOptions {
            lowpass_hz: 0.0,
            max_gap_frames: 0,
            outlier_m: 0.0,
            warn_residual_m: 0.0,
            reject_residual_m: 0.0,
            chain: None,
            coordinate_lowpass_hz: 0.0,
        };
        if let Ok(poses) = track(&cal, markers, &subject.labels, &raw) {
            for t in poses.segments() {
                let v: Vec<f64> = t.rms_m.iter().copied().filter(|x| x.is_finite()).collect();
                if v.is_empty() {
                    continue;
                }
                let mean_mm = 1000.0 * v.iter().sum::<f64>() / v.len() as f64;
                let segment = format!("{side} {}", t.kind.name());
                if t.kind == SegmentKind::Thorax && side != subject.sides[0] {
                    continue;
                }
                if mean_mm > subject.static_pose.max_residual_mm {
                    model.warnings.push(
                        Warning::new(
                            WarningKind::CalibrationResidual,
                            format!(
                                "{segment}: the calibrated markers ({}) fit the static window with an RMS residual of {mean_mm:.1} mm (above [static] max_residual_mm = {} mm): the cluster is not rigid, or a marker moved or was mislabelled",
                                t.markers.join(", "),
                                subject.static_pose.max_residual_mm
                            ),
                        )
                        .file(static_trial)
                        .side(side)
                        .segment(t.kind.name())
                        .markers(&t.markers),
                    );
                }
                model.residuals.push(CalibrationResidual {
                    segment,
                    mean_residual_mm: mean_mm,
                    markers: t.markers.clone(),
                });
            }
        }
        model.parameters.push(ArmParameters::from(&bsp));
        model.lengths.push(lengths);
        model.calibrations.push(cal);
    }
    Ok(model)
}
