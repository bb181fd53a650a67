//! Typed warnings: what may be wrong with a result, and where (file, side, segment, markers,
//! frames as the file counts them, and times).
//!
//! Every stage of the analysis reports through [`Warning`]; the command line prints
//! [`Warning::message`] once, and the JSON summary carries the whole record, so a script can
//! filter by [`WarningKind`] or frame range instead of parsing text.

use crate::vocabulary::Side;
use serde::Serialize;
use std::fmt;

/// The kinds of warning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WarningKind {
    /// Something the file reader had to say (C3D or TRC).
    Reader,
    /// A stated unit that was not used because the file states its own.
    Units,
    /// A marker gap filled from the other markers of its cluster (rigid-body fill).
    GapRigidFilled,
    /// A marker gap filled by a cubic through the neighbouring samples.
    GapCubicFilled,
    /// A marker gap (or part of it) left empty: fewer than 3 other cluster markers, and longer
    /// than `max_gap_frames`.
    GapLeftEmpty,
    /// A marker that disagreed with its cluster (a reconstruction glitch, a swap, a ghost) and
    /// was left out of those frames.
    MarkerOutlier,
    /// Frames where a segment has no pose (fewer than 3 usable markers).
    Untracked,
    /// Frames where a segment's markers fit its rigid body poorly (`max_residual_mm`), or
    /// not at all (`reject_residual_mm`: those frames have no pose).
    TrackingResidual,
    /// A segment that could not be tracked at all in a trial, or a calibrated cluster marker
    /// of it that is not in the trial.
    SegmentMissing,
    /// A joint-angle sequence at or near gimbal lock.
    GimbalLock,
    /// A joint angle that changes implausibly fast between frames.
    AngleJump,
    /// A joint load that spikes over a few frames.
    LoadSpike,
    /// The static calibration's residual is large.
    CalibrationResidual,
    /// A `[labels]` entry that cannot be used.
    Labels,
    /// A calibration assumption (lengths from stature, borrowed landmarks, SCoRE).
    Calibration,
    /// A landmark pair that defines a segment's axis poorly (nearly along the long axis,
    /// too short or too long).
    IllConditionedAxis,
    /// Body segment parameters.
    Bsp,
    /// The force/torque sensor or its markers.
    Sensor,
    /// Results missing where the inputs were present (loads not finite in tracked frames).
    MissingResult,
    /// A mapped marker that the model cannot use.
    UnusedInput,
    /// A probed landmark whose probe tip moved relative to the segment's cluster over the
    /// still part of its probing trial (`[probing] max_tip_motion_mm`).
    ProbeTipMotion,
    /// A probing trial whose probe or cluster markers fit their rigid geometry poorly
    /// (`[probing] max_fit_residual_mm`).
    ProbeFitResidual,
    /// A joint angle outside the range the joint can reach (the elbow's carrying angle).
    AngleRange,
    /// A 3-marker cluster that is not rigid in some frames, where the distances cannot tell
    /// which marker moved: its pose is left out of those frames (a gap).
    ClusterAmbiguous,
    /// A static cluster marker that lies on none of the calibrated segments (off its own
    /// segment's axis or beyond its joint centres, and on no other).
    OffSegment,
    /// A static marker that does not move while the others do, or that sits at the lab's
    /// origin: a placeholder, left out of the gravity check.
    FrozenMarker,
}

impl WarningKind {
    /// Every kind, in the order of the guide's table (`docs/guide.md`).
    pub const ALL: [WarningKind; 26] = [
        WarningKind::Reader,
        WarningKind::Units,
        WarningKind::GapRigidFilled,
        WarningKind::GapCubicFilled,
        WarningKind::GapLeftEmpty,
        WarningKind::MarkerOutlier,
        WarningKind::Untracked,
        WarningKind::TrackingResidual,
        WarningKind::SegmentMissing,
        WarningKind::GimbalLock,
        WarningKind::AngleJump,
        WarningKind::LoadSpike,
        WarningKind::CalibrationResidual,
        WarningKind::Labels,
        WarningKind::Calibration,
        WarningKind::IllConditionedAxis,
        WarningKind::Bsp,
        WarningKind::Sensor,
        WarningKind::MissingResult,
        WarningKind::UnusedInput,
        WarningKind::ProbeTipMotion,
        WarningKind::ProbeFitResidual,
        WarningKind::AngleRange,
        WarningKind::ClusterAmbiguous,
        WarningKind::OffSegment,
        WarningKind::FrozenMarker,
    ];

    /// The kind's place in [`WarningKind::ALL`]: a new kind must be added there (this match
    /// is exhaustive), and then to the guide, whose test lists them all.
    pub fn index(self) -> usize {
        match self {
            WarningKind::Reader => 0,
            WarningKind::Units => 1,
            WarningKind::GapRigidFilled => 2,
            WarningKind::GapCubicFilled => 3,
            WarningKind::GapLeftEmpty => 4,
            WarningKind::MarkerOutlier => 5,
            WarningKind::Untracked => 6,
            WarningKind::TrackingResidual => 7,
            WarningKind::SegmentMissing => 8,
            WarningKind::GimbalLock => 9,
            WarningKind::AngleJump => 10,
            WarningKind::LoadSpike => 11,
            WarningKind::CalibrationResidual => 12,
            WarningKind::Labels => 13,
            WarningKind::Calibration => 14,
            WarningKind::IllConditionedAxis => 15,
            WarningKind::Bsp => 16,
            WarningKind::Sensor => 17,
            WarningKind::MissingResult => 18,
            WarningKind::UnusedInput => 19,
            WarningKind::ProbeTipMotion => 20,
            WarningKind::ProbeFitResidual => 21,
            WarningKind::AngleRange => 22,
            WarningKind::ClusterAmbiguous => 23,
            WarningKind::OffSegment => 24,
            WarningKind::FrozenMarker => 25,
        }
    }

    /// Its name in the JSON (`gap-rigid-filled`, …).
    pub fn name(self) -> String {
        serde_json::to_value(self)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    }
}

/// How much a record matters to the numbers: a warning says a result may be wrong (or
/// missing) and where; a note says how a result was made (a method, an assumption, what the
/// recording does not give) without doubting it. The command line prints `warning:` or
/// `note:`; the JSON carries it as `severity`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Severity {
    /// A result that may be wrong or is missing.
    #[default]
    Warning,
    /// Informational: how the result was made.
    Note,
}

/// What a warning is about: the subject (its model: the static calibration, the segment
/// parameters, the subject file), shared by every trial, or one trial. A trial's summary
/// lists the subject's first; front-ends print those once and each trial's own after it
/// (`scope` in the JSON).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scope {
    /// The subject's model, shared by its trials.
    Subject,
    /// One trial.
    #[default]
    Trial,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Warning => "warning",
            Severity::Note => "note",
        })
    }
}

/// A frame range, counted as the file counts its frames (a C3D file's first frame number is
/// in its header, a TRC file's in its `Frame#` column), with the times of its first and last
/// frame on the file's clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameSpan {
    /// First frame, as the file counts it.
    pub first: usize,
    /// Last frame (inclusive), as the file counts it.
    pub last: usize,
    /// Time of the first frame, s.
    pub start_s: f64,
    /// Time of the last frame, s.
    pub end_s: f64,
}

impl fmt::Display for FrameSpan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.first == self.last {
            write!(f, "frame {} ({:.3} s)", self.first, self.start_s)
        } else {
            write!(
                f,
                "frames {}–{} ({:.3}–{:.3} s)",
                self.first, self.last, self.start_s, self.end_s
            )
        }
    }
}

/// One warning: a kind, a one-line message that says what and where, and the same facts as
/// fields.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// What kind of problem.
    pub kind: WarningKind,
    /// A warning, or an informational note ([`Severity`]).
    pub severity: Severity,
    /// The subject's (shared by its trials) or one trial's ([`Scope`]).
    pub scope: Scope,
    /// The one-line message (it names the side, segment, markers and frames where they apply).
    pub message: String,
    /// The file concerned.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The arm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side: Option<Side>,
    /// The segment (`upper arm`, …).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segment: Option<String>,
    /// The markers concerned (canonical names).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub markers: Vec<String>,
    /// The frames concerned.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<FrameSpan>,
    /// Each episode's frames, when the warning gathers several ([`Warning::from_episodes`]):
    /// `frames` spans them all, these say which frames between them are concerned.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub episodes: Vec<FrameSpan>,
    /// A posed trial's missing pose, kept so that [`merge_pose_gaps`] can merge the segments
    /// missing over the same frames into one warning.
    #[serde(skip)]
    pub(crate) pose_gap: Option<Box<PoseGap>>,
}

/// A segment's pose missing over a run of frames of a posed trial (what a gap warning says,
/// as parts).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PoseGap {
    /// The arm.
    pub side: Side,
    /// The segment (`upper arm`).
    pub segment: String,
    /// The pose's name (a ROTATION label, a Plug-in Gait construction).
    pub pose: String,
    /// Frames in the run.
    pub frames: usize,
    /// Why it is missing (`marker RSHO missing`).
    pub why: String,
    /// What was done (`filled by a cubic …`).
    pub how: String,
}

impl PoseGap {
    /// The one-line message of one segment's gap.
    pub fn message(&self, span: &FrameSpan) -> String {
        format!(
            "{} {}: pose '{}' missing in {span} ({}), {}",
            self.side,
            self.segment,
            self.pose,
            self.frames_why(),
            self.how
        )
    }

    fn frames_why(&self) -> String {
        format!(
            "{} frame{}: {}",
            self.frames,
            if self.frames == 1 { "" } else { "s" },
            self.why
        )
    }
}

/// Merges a posed trial's gap warnings that say the same of the same frames (same kind, file,
/// frames, cause and treatment) for several segments, of one arm or both, into one warning
/// naming every segment and pose (its `side` and `segment` set only when they are one); the
/// others are kept as they are, in order. One missing frame of every pose is then one line,
/// not one per segment.
pub(crate) fn merge_pose_gaps(warnings: Vec<Warning>) -> Vec<Warning> {
    type Key = (
        WarningKind,
        Option<String>,
        Option<(usize, usize)>,
        String,
        String,
    );
    let key = |w: &Warning| -> Option<Key> {
        let g = w.pose_gap.as_ref()?;
        Some((
            w.kind,
            w.file.clone(),
            w.frames.map(|f| (f.first, f.last)),
            g.why.clone(),
            g.how.clone(),
        ))
    };
    // Each output slot: a group of mergeable warnings (by key), or one warning kept as is.
    let mut slots: Vec<(Option<Key>, Vec<Warning>)> = Vec::new();
    for w in warnings {
        match key(&w) {
            Some(k) => match slots.iter_mut().find(|(g, _)| g.as_ref() == Some(&k)) {
                Some((_, group)) => group.push(w),
                None => slots.push((Some(k), vec![w])),
            },
            None => slots.push((None, vec![w])),
        }
    }
    slots.into_iter().map(|(_, group)| merged(group)).collect()
}

/// One warning for gap warnings that differ only in their side, segment and pose.
fn merged(mut group: Vec<Warning>) -> Warning {
    if group.len() == 1 {
        return group.remove(0);
    }
    let gaps: Vec<PoseGap> = group
        .iter()
        .filter_map(|w| w.pose_gap.as_deref().cloned())
        .collect();
    let first = &group[0];
    let span = first.frames.expect("a gap warning has its frames");
    // Per side, in order: `r thorax, upper arm, forearm`.
    let mut sides: Vec<(Side, Vec<&str>)> = Vec::new();
    for g in &gaps {
        match sides.iter_mut().find(|(s, _)| *s == g.side) {
            Some((_, segs)) => segs.push(&g.segment),
            None => sides.push((g.side, vec![&g.segment])),
        }
    }
    let who = sides
        .iter()
        .map(|(s, segs)| format!("{s} {}", segs.join(", ")))
        .collect::<Vec<_>>()
        .join("; ");
    let poses = gaps
        .iter()
        .map(|g| format!("'{}'", g.pose))
        .collect::<Vec<_>>()
        .join(", ");
    let mut markers: Vec<String> = Vec::new();
    for w in &group {
        for m in &w.markers {
            if !markers.contains(m) {
                markers.push(m.clone());
            }
        }
    }
    let g = &gaps[0];
    let mut w = Warning::new(
        first.kind,
        format!(
            "{who}: poses {poses} missing in {span} ({}), {}",
            g.frames_why(),
            g.how.replace(
                "the segment is not tracked there and its cells are empty",
                "the segments are not tracked there and their cells are empty"
            )
        ),
    )
    .frames(span)
    .markers(&markers);
    w.severity = first.severity;
    w.file = first.file.clone();
    if sides.len() == 1 {
        w.side = Some(sides[0].0);
        if sides[0].1.len() == 1 {
            w.segment = Some(sides[0].1[0].to_string());
        }
    }
    w
}

impl Warning {
    /// A warning of `kind` saying `message`.
    pub fn new(kind: WarningKind, message: impl Into<String>) -> Self {
        Warning {
            kind,
            severity: Severity::Warning,
            scope: Scope::Trial,
            message: message.into(),
            file: None,
            side: None,
            segment: None,
            markers: Vec::new(),
            frames: None,
            episodes: Vec::new(),
            pose_gap: None,
        }
    }

    /// The subject's rather than one trial's ([`Scope::Subject`]).
    pub fn subject(mut self) -> Self {
        self.scope = Scope::Subject;
        self
    }

    /// An informational note rather than a warning ([`Severity::Note`]).
    pub fn note(mut self) -> Self {
        self.severity = Severity::Note;
        self
    }

    /// With the file concerned.
    pub fn file(mut self, file: &std::path::Path) -> Self {
        self.file = Some(file.display().to_string());
        self
    }

    /// With the arm.
    pub fn side(mut self, side: Side) -> Self {
        self.side = Some(side);
        self
    }

    /// With the segment.
    pub fn segment(mut self, segment: &str) -> Self {
        self.segment = Some(segment.to_string());
        self
    }

    /// With the markers concerned.
    pub fn markers<S: AsRef<str>>(mut self, markers: &[S]) -> Self {
        self.markers = markers.iter().map(|m| m.as_ref().to_string()).collect();
        self
    }

    /// With the frames concerned.
    pub fn frames(mut self, span: FrameSpan) -> Self {
        self.frames = Some(span);
        self
    }
}

/// The episodes shown in full in one warning; the rest are counted.
pub const EPISODES_SHOWN: usize = 4;

impl Warning {
    /// One warning for all the episodes of one problem at one place (a marker, a joint):
    /// `what`, how many times, each episode's frames and detail (the first
    /// [`EPISODES_SHOWN`], then a count), and `advice`; its frames span them all. `None`
    /// without episodes.
    pub fn from_episodes(
        kind: WarningKind,
        what: String,
        advice: &str,
        episodes: &[(FrameSpan, String)],
    ) -> Option<Warning> {
        let (first, last) = (episodes.first()?, episodes.last()?);
        let mut list: Vec<String> = episodes
            .iter()
            .take(EPISODES_SHOWN)
            .map(|(span, detail)| {
                if detail.is_empty() {
                    span.to_string()
                } else {
                    format!("{span}: {detail}")
                }
            })
            .collect();
        if episodes.len() > EPISODES_SHOWN {
            list.push(format!("and {} more", episodes.len() - EPISODES_SHOWN));
        }
        let count = match episodes.len() {
            1 => String::new(),
            n => format!(" {n} times"),
        };
        let span = FrameSpan {
            first: first.0.first,
            last: last.0.last,
            start_s: first.0.start_s,
            end_s: last.0.end_s,
        };
        let mut w = Warning::new(
            kind,
            format!("{what}{count} — {}; {advice}", list.join("; ")),
        )
        .frames(span);
        if episodes.len() > 1 {
            w.episodes = episodes.iter().map(|(span, _)| *span).collect();
        }
        Some(w)
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}
