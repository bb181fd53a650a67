//! Static calibration (docs/conventions.md §2–§3): landmarks averaged over the static trial define the joint
//! centres and anatomical frames; every tracking marker is stored in its segment's anatomical
//! frame (the CAST approach, Cappozzo et al. 1995, Clin Biomech 10:171), so that in a dynamic
//! trial the least-squares fit of those local coordinates gives the anatomical pose directly.

use super::frames::{self, AnatomicalFrame, mid};
use super::markers::MarkerData;
use super::{KinematicsError, Mirror, SegmentKind};
use crate::model::Side;
use nalgebra::Vector3;
use std::collections::BTreeMap;

pub use crate::config::ShoulderCentre;

/// One segment's calibration: its tracking markers in its anatomical frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentCalibration {
    /// The segment.
    pub kind: SegmentKind,
    /// Canonical names of the tracking markers (cluster markers and the segment's landmarks).
    pub markers: Vec<String>,
    /// Their positions in the anatomical frame, m.
    pub local: Vec<Vector3<f64>>,
    /// Whether the markers are fixed to one rigid body: false where the segment borrows the
    /// landmarks of its proximal joint (they move with pronation or wrist motion), so that
    /// the outlier check, which assumes a rigid cluster, is not applied.
    pub rigid: bool,
    /// The anatomical frame in the static trial (right-equivalent space).
    pub static_frame: AnatomicalFrame,
}

/// The calibration of one arm from the static trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The arm.
    pub side: Side,
    /// The reflection applied to this side's data (left arms), fixed by the static trial.
    pub mirror: Option<Mirror>,
    /// Thorax (absent when the static trial has no thorax landmarks: then there are no
    /// shoulder or sternoclavicular angles, and only a right arm can be analysed).
    pub thorax: Option<SegmentCalibration>,
    /// Clavicle (when SC and AC were measured).
    pub clavicle: Option<SegmentCalibration>,
    /// Upper arm.
    pub upper_arm: SegmentCalibration,
    /// Forearm.
    pub forearm: SegmentCalibration,
    /// Hand (when MH2 and MH5 were measured).
    pub hand: Option<SegmentCalibration>,
    /// GH → EJC, m.
    pub upper_arm_length_m: f64,
    /// EJC → WJC, m.
    pub forearm_length_m: f64,
    /// WJC → mid(MH2, MH5), m (None without hand landmarks).
    pub hand_length_m: Option<f64>,
    /// What may make a result wrong (a segment tracked without a cluster, …).
    pub warnings: Vec<String>,
    /// How the calibration was made, informational (what the static trial does not give:
    /// no thorax, clavicle or hand landmarks; the SCoRE shoulder centre).
    pub notes: Vec<String>,
    /// Landmark pairs that define an axis poorly ([`axis_pair_check`]).
    pub axis_warnings: Vec<crate::warning::Warning>,
    /// The model's own chain when the subject is an OpenSim model (`[model]`): the chain
    /// solver then fits it instead of armdyn's joints.
    pub model_chain: Option<Box<crate::model::chain::ModelChain>>,
}

impl Calibration {
    /// The segments calibrated, proximal first: thorax, clavicle, upper arm, forearm, hand.
    pub fn segments(&self) -> impl Iterator<Item = &SegmentCalibration> {
        [
            self.thorax.as_ref(),
            self.clavicle.as_ref(),
            Some(&self.upper_arm),
            Some(&self.forearm),
            self.hand.as_ref(),
        ]
        .into_iter()
        .flatten()
    }
}

/// A landmark pair that sets a segment's rotation about its long axis (EL–EM, RS–US,
/// MH2–MH5) closer than this to the long axis, degrees, is ill-conditioned: anatomically the
/// pairs lie across the long axis (70–90°), and the axis they give is `Y × pair`, whose
/// length falls with the sine of this angle (half at 30°), so that noise and a mislabelled
/// landmark turn it the more.
pub const MIN_PAIR_ANGLE_DEG: f64 = 45.0;

/// A landmark pair shorter than this, mm, sets its axis poorly: 1 mm of error at each end
/// turns the axis by √2/20 rad ≈ 4° at 20 mm (the narrowest pairs, a child's styloids, are
/// about 35 mm apart).
pub const MIN_PAIR_LENGTH_MM: f64 = 20.0;

/// A landmark pair longer than this, mm, is not the pair it is labelled as (the widest, an
/// adult's epicondyles with markers, are about 110 mm apart).
pub const MAX_PAIR_LENGTH_MM: f64 = 150.0;

/// Checks a pair of landmarks `(a, b)` that sets a segment's axial rotation against the long
/// axis `long` (any length): a warning when the pair is nearly parallel to it
/// ([`MIN_PAIR_ANGLE_DEG`]), or implausibly short or long.
pub fn axis_pair_check(
    side: Side,
    kind: SegmentKind,
    names: [&str; 2],
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    long: &Vector3<f64>,
    file: &std::path::Path,
) -> Option<crate::warning::Warning> {
    let pair = a - b;
    let length_mm = pair.norm() * 1000.0;
    // The angle between the pair's line and the long axis, 0–90°.
    let angle = pair.angle(long).to_degrees();
    let angle = angle.min(180.0 - angle);
    let [na, nb] = names.map(|n| canonical(side, kind_of_pair(kind), n));
    let what = if angle < MIN_PAIR_ANGLE_DEG {
        format!(
            "lies {angle:.1}° from the {} long axis (under {MIN_PAIR_ANGLE_DEG}°; anatomically 70–90°)",
            kind.name()
        )
    } else if length_mm < MIN_PAIR_LENGTH_MM {
        format!("is {length_mm:.1} mm long (under {MIN_PAIR_LENGTH_MM} mm)")
    } else if length_mm > MAX_PAIR_LENGTH_MM {
        format!("is {length_mm:.1} mm long (over {MAX_PAIR_LENGTH_MM} mm)")
    } else {
        return None;
    };
    Some(
        crate::warning::Warning::new(
            crate::warning::WarningKind::IllConditionedAxis,
            format!(
                "{side} {}: the landmark pair {na}–{nb} {what}: the {} frame's rotation about its long axis is ill-defined (check the two labels and their placement)",
                kind.name(),
                kind.name()
            ),
        )
        .file(file)
        .side(side)
        .segment(kind.name())
        .markers(&[na, nb]),
    )
}

/// The segment whose landmarks a pair is named under (the epicondyles are the upper arm's).
fn kind_of_pair(kind: SegmentKind) -> SegmentKind {
    match kind {
        SegmentKind::Forearm => SegmentKind::Forearm,
        SegmentKind::Hand => SegmentKind::Hand,
        _ => SegmentKind::UpperArm,
    }
}

/// The canonical name of a landmark or cluster marker: thorax names unprefixed, others with the
/// side's capital letter (`RGH`, `LUA1`).
pub fn canonical(side: Side, kind: SegmentKind, name: &str) -> String {
    if kind == SegmentKind::Thorax {
        name.to_string()
    } else {
        format!("{}{name}", side_letter(side))
    }
}

/// `R` or `L`.
pub fn side_letter(side: Side) -> &'static str {
    match side {
        Side::Right => "R",
        Side::Left => "L",
    }
}

/// Largest cluster index looked for (`UA1` … `UA12`).
pub const MAX_CLUSTER_MARKERS: usize = 12;

struct Static<'a> {
    data: &'a MarkerData,
    labels: &'a BTreeMap<String, String>,
    mirror: Option<Mirror>,
}

impl Static<'_> {
    /// Mean position of a canonical marker, mirrored when needed.
    fn get(&self, name: &str) -> Option<Vector3<f64>> {
        let i = self.data.find(name, self.labels)?;
        let p = self.data.mean(i)?;
        Some(self.mirror.map_or(p, |m| m.apply(&p)))
    }

    fn require(&self, name: &str) -> Result<Vector3<f64>, KinematicsError> {
        self.get(name)
            .ok_or_else(|| KinematicsError::MissingLandmark {
                landmark: name.to_string(),
                label: self
                    .labels
                    .get(name)
                    .cloned()
                    .unwrap_or_else(|| name.to_string()),
                file: self.data.source.clone(),
            })
    }
}

/// The landmarks a thorax is defined from (docs/conventions.md §2).
#[derive(Debug, Clone, PartialEq)]
enum ThoraxDefinition {
    /// ISB: IJ, PX, C7, T8 (Plug-in Gait's CLAV, STRN, C7, T10 mapped to them).
    Isb,
    /// IJ, C7 and the two acromia (canonical names: `RAC`/`LAC`, else the shoulder centres
    /// `RGH`/`LGH`), right first.
    Acromia {
        /// The right acromion's canonical name.
        right: String,
        /// The left acromion's canonical name.
        left: String,
    },
}

impl ThoraxDefinition {
    /// The definition in the mirrored space of a left arm: the acromia change sides.
    fn mirrored(&self, mirrored: bool) -> ThoraxDefinition {
        match self {
            ThoraxDefinition::Acromia { right, left } if mirrored => ThoraxDefinition::Acromia {
                right: left.clone(),
                left: right.clone(),
            },
            d => d.clone(),
        }
    }

    /// The frame from the static trial's mean positions.
    fn frame(&self, st: &Static) -> Result<AnatomicalFrame, frames::FrameError> {
        let get = |n: &str| st.get(n).unwrap_or_else(|| unreachable!("{n} was found"));
        match self {
            ThoraxDefinition::Isb => frames::thorax(&get("IJ"), &get("PX"), &get("C7"), &get("T8")),
            ThoraxDefinition::Acromia { right, left } => {
                frames::thorax_from_acromia(&get("IJ"), &get("C7"), &get(right), &get(left))
            }
        }
    }
}

/// The thorax definition the static trial allows: ISB's when IJ, PX, C7 and T8 are there,
/// else IJ, C7 and both acromia; `Err` names exactly what is missing.
fn thorax_definition(st: &Static) -> Result<ThoraxDefinition, String> {
    let missing: Vec<&str> = ["IJ", "PX", "C7", "T8"]
        .into_iter()
        .filter(|n| st.get(n).is_none())
        .collect();
    if missing.is_empty() {
        return Ok(ThoraxDefinition::Isb);
    }
    let acromion = |side: Side| {
        ["AC", "GH"]
            .into_iter()
            .map(|n| canonical(side, SegmentKind::Clavicle, n))
            .find(|n| st.get(n).is_some())
    };
    if missing.iter().all(|n| ["PX", "T8"].contains(n)) {
        match (acromion(Side::Right), acromion(Side::Left)) {
            (Some(right), Some(left)) => return Ok(ThoraxDefinition::Acromia { right, left }),
            (r, l) => {
                let absent: Vec<&str> = [("RAC (or RGH)", r), ("LAC (or LGH)", l)]
                    .into_iter()
                    .filter(|(_, f)| f.is_none())
                    .map(|(n, _)| n)
                    .collect();
                return Err(format!(
                    "{} (or, with IJ and C7, both acromia: {} missing)",
                    missing.join(", "),
                    absent.join(" and ")
                ));
            }
        }
    }
    Err(missing.join(", "))
}

/// A degenerate-landmark error naming the static trial.
fn degenerate(source: frames::FrameError, data: &MarkerData) -> KinematicsError {
    KinematicsError::Frame {
        source,
        file: data.source.clone(),
    }
}

/// Calibrates one arm from a static trial.
pub fn calibrate(
    data: &MarkerData,
    side: Side,
    labels: &BTreeMap<String, String>,
    shoulder: ShoulderCentre,
) -> Result<Calibration, KinematicsError> {
    calibrate_inner(data, side, labels, shoulder, None)
}

/// Calibrates one arm with the shoulder centre found functionally (SCoRE, Ehrig et al. 2006,
/// J Biomech 39:2798) over `functional`, a trial that moves the shoulder through several
/// planes. A provisional upper-arm frame tracks the humerus; the point fixed in both the
/// thorax and that frame that moves least is the glenohumeral centre.
pub fn calibrate_score(
    data: &MarkerData,
    functional: &MarkerData,
    side: Side,
    labels: &BTreeMap<String, String>,
    opts: &super::tracking::TrackingOptions,
) -> Result<(Calibration, super::score::ScoreFit), KinematicsError> {
    let provisional = calibrate_inner(data, side, labels, ShoulderCentre::Score, None)?;
    let poses = super::tracking::track(&provisional, functional, labels, opts)?;
    let thorax = poses
        .thorax
        .as_ref()
        .ok_or_else(|| KinematicsError::TooFewMarkers {
            message: "SCoRE needs the thorax tracked in the functional trial".into(),
            file: functional.source.clone(),
        })?;
    let fit =
        super::score::score(thorax, &poses.upper_arm).map_err(|e| KinematicsError::Processing {
            message: format!("SCoRE: {e}"),
            file: functional.source.clone(),
        })?;
    let f = &provisional.upper_arm.static_frame;
    let gh = f.rotation * fit.centre_distal + f.origin;
    let mut cal = calibrate_inner(data, side, labels, ShoulderCentre::Score, Some(gh))?;
    cal.notes.push(format!(
        "{side} shoulder centre by SCoRE over {} ({} frames, RMS {:.2} mm)",
        functional.source.display(),
        fit.frames,
        fit.rms_m * 1000.0
    ));
    Ok((cal, fit))
}

fn calibrate_inner(
    data: &MarkerData,
    side: Side,
    labels: &BTreeMap<String, String>,
    shoulder: ShoulderCentre,
    gh_override: Option<Vector3<f64>>,
) -> Result<Calibration, KinematicsError> {
    let mut warnings = Vec::new();
    let mut notes = Vec::new();
    let plain = Static {
        data,
        labels,
        mirror: None,
    };
    let definition = thorax_definition(&plain);
    let physical_thorax = match &definition {
        Ok(d) => Some(d.frame(&plain).map_err(|e| degenerate(e, data))?),
        Err(missing) if side == Side::Left => {
            // The left arm is reflected through the thorax sagittal plane: it needs the thorax.
            return Err(KinematicsError::NoThoraxToMirror {
                missing: missing.clone(),
                file: data.source.clone(),
            });
        }
        Err(missing) => {
            notes.push(format!(
                "{side}: no thorax landmarks: {missing} missing from the static trial (a thorax needs IJ, PX, C7 and T8, or IJ, C7 and both acromia): no shoulder or sternoclavicular angles"
            ));
            None
        }
    };
    if let Ok(ThoraxDefinition::Acromia { right, left }) = &definition {
        warnings.push(format!(
            "{side} thorax: no PX/T8: defined from IJ, C7 and the acromia {right} and {left} (docs/conventions.md §2): its axial rotation and lateral bending are the acromia's, which move with the shoulder girdle, and its flexion differs from ISB's by the slope of the C7–IJ line"
        ));
    }
    let mirror = match (side, &physical_thorax) {
        (Side::Left, Some(f)) => Some(Mirror {
            point: f.origin,
            normal: f.rotation.column(2).into_owned(),
        }),
        _ => None,
    };
    let st = Static {
        data,
        labels,
        mirror,
    };
    let name = |kind: SegmentKind, n: &str| canonical(side, kind, n);
    // In the (mirrored) right-equivalent space; a left arm's acromia change sides.
    let thorax_frame = match (&definition, physical_thorax) {
        (Ok(d), Some(_)) => Some(
            d.mirrored(mirror.is_some())
                .frame(&st)
                .map_err(|e| degenerate(e, data))?,
        ),
        _ => None,
    };
    let thorax_extra: Vec<String> = match &definition {
        Ok(ThoraxDefinition::Acromia { right, left }) => vec![right.clone(), left.clone()],
        _ => Vec::new(),
    };

    let gh = match shoulder {
        ShoulderCentre::Score => match gh_override {
            Some(gh) => gh,
            None => {
                // Provisional: a point above the elbow along the thorax's long axis; SCoRE
                // finds the centre in whatever frame this defines.
                let el = st.require(&name(SegmentKind::UpperArm, "EL"))?;
                let em = st.require(&name(SegmentKind::UpperArm, "EM"))?;
                let up = thorax_frame.map_or(Vector3::z(), |f| f.rotation.column(1).into_owned());
                mid(&el, &em) + up * 0.25
            }
        },
        ShoulderCentre::Marker => st.require(&name(SegmentKind::UpperArm, "GH"))?,
        ShoulderCentre::Midpoint => mid(
            &st.require(&name(SegmentKind::UpperArm, "SHA"))?,
            &st.require(&name(SegmentKind::UpperArm, "SHP"))?,
        ),
        ShoulderCentre::Auto => match st.get(&name(SegmentKind::UpperArm, "GH")) {
            Some(p) => p,
            None => match (
                st.get(&name(SegmentKind::UpperArm, "SHA")),
                st.get(&name(SegmentKind::UpperArm, "SHP")),
            ) {
                (Some(a), Some(p)) => mid(&a, &p),
                _ => {
                    return Err(KinematicsError::MissingLandmark {
                        landmark: format!(
                            "{} (or {} and {})",
                            name(SegmentKind::UpperArm, "GH"),
                            name(SegmentKind::UpperArm, "SHA"),
                            name(SegmentKind::UpperArm, "SHP")
                        ),
                        label: name(SegmentKind::UpperArm, "GH"),
                        file: data.source.clone(),
                    });
                }
            },
        },
    };
    let el = st.require(&name(SegmentKind::UpperArm, "EL"))?;
    let em = st.require(&name(SegmentKind::UpperArm, "EM"))?;
    let rs = st.require(&name(SegmentKind::Forearm, "RS"))?;
    let us = st.require(&name(SegmentKind::Forearm, "US"))?;
    let upper_arm_frame = frames::upper_arm(&gh, &el, &em).map_err(|e| degenerate(e, data))?;
    let forearm_frame = frames::forearm(&el, &em, &rs, &us).map_err(|e| degenerate(e, data))?;
    let (ejc, wjc) = (mid(&el, &em), mid(&rs, &us));
    let mut axis_warnings: Vec<crate::warning::Warning> = [
        axis_pair_check(
            side,
            SegmentKind::UpperArm,
            ["EL", "EM"],
            &el,
            &em,
            &(gh - ejc),
            &data.source,
        ),
        axis_pair_check(
            side,
            SegmentKind::Forearm,
            ["RS", "US"],
            &rs,
            &us,
            &(ejc - wjc),
            &data.source,
        ),
    ]
    .into_iter()
    .flatten()
    .collect();

    let segment = |kind: SegmentKind,
                   frame: AnatomicalFrame,
                   required: bool,
                   warnings: &mut Vec<String>|
     -> Result<Option<SegmentCalibration>, KinematicsError> {
        let mut names: Vec<String> = kind.landmarks().iter().map(|n| name(kind, n)).collect();
        if kind == SegmentKind::Thorax {
            // A thorax defined from the acromia is tracked with them too.
            names.extend(thorax_extra.iter().cloned());
        }
        names.extend(
            (1..=MAX_CLUSTER_MARKERS).map(|k| name(kind, &format!("{}{k}", kind.cluster_prefix()))),
        );
        let (mut markers, mut local) = (Vec::new(), Vec::new());
        for n in names {
            if let Some(p) = st.get(&n) {
                local.push(frame.to_local(&p));
                markers.push(n);
            }
        }
        // Without a cluster, a forearm (hand) may borrow the landmarks of its proximal joint,
        // the epicondyles (styloids), which lie near the joint axis: flexion is then tracked
        // well, but axial rotation (pronation) is underestimated.
        let borrow: &[&str] = match kind {
            SegmentKind::Forearm => &["EL", "EM"],
            SegmentKind::Hand => &["RS", "US"],
            _ => &[],
        };
        let mut borrowed = false;
        if markers.len() < 3 && markers.len() + borrow.len() >= 3 {
            let joint = if kind == SegmentKind::Forearm {
                SegmentKind::UpperArm
            } else {
                SegmentKind::Forearm
            };
            let extra: Vec<String> = borrow
                .iter()
                .map(|n| name(joint, n))
                .filter(|n| st.get(n).is_some())
                .collect();
            if markers.len() + extra.len() >= 3 {
                borrowed = true;
                for n in extra {
                    if let Some(p) = st.get(&n) {
                        local.push(frame.to_local(&p));
                        markers.push(n);
                    }
                }
                warnings.push(format!(
                    "{side} {}: no cluster; tracked with {} (axial rotation is underestimated)",
                    kind.name(),
                    markers.join(", ")
                ));
            }
        }
        if markers.len() < 3 {
            let msg = format!(
                "{} {}: only {} tracking markers in the static trial ({}); at least 3 are needed",
                side,
                kind.name(),
                markers.len(),
                markers.join(", ")
            );
            if required {
                return Err(KinematicsError::TooFewMarkers {
                    message: msg,
                    file: data.source.clone(),
                });
            }
            warnings.push(msg);
            return Ok(None);
        }
        Ok(Some(SegmentCalibration {
            kind,
            rigid: !borrowed,
            markers,
            local,
            static_frame: frame,
        }))
    };
    let thorax = match thorax_frame {
        Some(f) => segment(SegmentKind::Thorax, f, true, &mut warnings)?,
        None => None,
    };
    let upper_arm =
        segment(SegmentKind::UpperArm, upper_arm_frame, true, &mut warnings)?.expect("required");
    let forearm =
        segment(SegmentKind::Forearm, forearm_frame, true, &mut warnings)?.expect("required");
    let clavicle = match (
        st.get(&name(SegmentKind::Clavicle, "SC")),
        st.get(&name(SegmentKind::Clavicle, "AC")),
        thorax_frame,
    ) {
        (Some(sc), Some(ac), Some(thorax_frame)) => {
            let y = thorax_frame.rotation.column(1).into_owned();
            segment(
                SegmentKind::Clavicle,
                frames::clavicle(&sc, &ac, &y).map_err(|e| degenerate(e, data))?,
                false,
                &mut warnings,
            )?
        }
        _ => {
            notes.push(format!(
                "{side} clavicle: no SC/AC landmarks, no sternoclavicular angles"
            ));
            None
        }
    };
    let (hand, hand_length_m) = match (
        st.get(&name(SegmentKind::Hand, "MH2")),
        st.get(&name(SegmentKind::Hand, "MH5")),
    ) {
        (Some(mh2), Some(mh5)) => {
            let f = frames::hand(&rs, &us, &mh2, &mh5).map_err(|e| degenerate(e, data))?;
            axis_warnings.extend(axis_pair_check(
                side,
                SegmentKind::Hand,
                ["MH2", "MH5"],
                &mh2,
                &mh5,
                &(wjc - mid(&mh2, &mh5)),
                &data.source,
            ));
            (
                segment(SegmentKind::Hand, f, false, &mut warnings)?,
                Some((wjc - mid(&mh2, &mh5)).norm()),
            )
        }
        _ => {
            notes.push(format!("{side} hand: no MH2/MH5 landmarks; the hand moves with the forearm (no wrist angles)"));
            (None, None)
        }
    };
    Ok(Calibration {
        model_chain: None,
        side,
        mirror,
        thorax,
        clavicle,
        upper_arm,
        forearm,
        hand,
        upper_arm_length_m: (gh - ejc).norm(),
        forearm_length_m: (ejc - wjc).norm(),
        hand_length_m,
        warnings,
        notes,
        axis_warnings,
    })
}
