//! An OpenSim model as the subject (`[model]`, docs/conventions.md §3.3): the pose source that
//! replaces the static calibration. The model's chain (its joints and axes) tracks each trial's
//! markers with the chain solver ([`crate::kinematics::chain`]), and its bodies give the
//! segment parameters. Every stage after posing (rates, the hand's load, Newton–Euler, load
//! axes, outputs) is the one every subject goes through; the model's generalized forces (the
//! moment on each joint axis, OpenSim's sign) are computed from the joint loads.
//!
//! Each mapped body's anatomical frame is its joint's child frame (origin at the joint
//! centre, the frame's axes), so that armdyn's joint centres are the model's. A body whose
//! child frame is turned from the body's axes carries its mass centre and inertia into that
//! frame.

use super::AnalyzeError;
use super::calibration::{StaticWindow, SubjectModel, WindowChoice};
use crate::kinematics::SegmentKind;
use crate::kinematics::calibration::{Calibration, SegmentCalibration};
use crate::kinematics::frames::AnatomicalFrame;
use crate::model::chain::{ModelChain, Step};
use crate::model::{ArmParameters, InertialParameters, Side};
use crate::subject::osim::OsimModel;
use crate::subject::{ConfigError, SubjectFile};
use crate::warning::{FrameSpan, Warning, WarningKind};
use nalgebra::{Isometry3, Point3, Vector3};
use std::path::Path;

/// The subject model of an OpenSim model: one right arm, its segments on the model's bodies.
pub fn model_subject(
    subject: &SubjectFile,
    subject_path: &Path,
) -> Result<SubjectModel, AnalyzeError> {
    let cfg = subject
        .model
        .as_ref()
        .expect("model_subject is called for a subject with [model]");
    let err = |key: &str, message: String| -> AnalyzeError {
        ConfigError::new(subject_path, key, message).into()
    };
    let file = subject_path
        .parent()
        .unwrap_or(Path::new(""))
        .join(&cfg.osim);
    let osim = OsimModel::read(&file).map_err(|e| err("model.osim", e.to_string()))?;
    let g = Vector3::from(subject.gravity);
    if (g - osim.gravity_m_s2).norm() > 1e-9 {
        let v = osim.gravity_m_s2;
        return Err(err(
            "gravity",
            format!(
                "the model's gravity is [{}, {}, {}] m/s² and the subject file's [{}, {}, {}]: state the model's (gravity = [{}, {}, {}]), the axes of the model's ground",
                v.x, v.y, v.z, g.x, g.y, g.z, v.x, v.y, v.z
            ),
        ));
    }
    let mut chain = osim.chain().map_err(|e| err("model.osim", e.to_string()))?;
    if cfg.filter == crate::config::ModelFilter::Opensim && !chain.balls.is_empty() {
        return Err(err(
            "model.filter",
            format!(
                "filter = \"opensim\" low-passes the model's coordinates, and its ball joints ({}) have none that armdyn filters: filter the markers (filter = \"markers\")",
                chain.balls.join(", ")
            ),
        ));
    }
    let state = osim
        .default_state()
        .map_err(|e| err("model.osim", e.to_string()))?;
    // The model's ground in the lab.
    let offset = Isometry3::translation(
        cfg.ground_offset_m[0],
        cfg.ground_offset_m[1],
        cfg.ground_offset_m[2],
    );
    for b in chain.bodies.iter_mut().filter(|b| b.parent.is_none()) {
        b.steps.insert(0, Step::Fixed(offset));
    }
    chain.markers.clear();
    let mut poses = vec![Isometry3::identity(); chain.bodies.len()];
    chain.body_poses(&state, &mut poses);

    let names = [
        (SegmentKind::Thorax, "model.thorax", cfg.thorax.as_deref()),
        (
            SegmentKind::UpperArm,
            "model.upper_arm",
            Some(cfg.upper_arm.as_str()),
        ),
        (
            SegmentKind::Forearm,
            "model.forearm",
            Some(cfg.forearm.as_str()),
        ),
        (SegmentKind::Hand, "model.hand", cfg.hand.as_deref()),
    ];
    let mut segments: [Option<(usize, Isometry3<f64>)>; 4] = [None; 4];
    let mut cals: [Option<SegmentCalibration>; 4] = [None, None, None, None];
    let mut inertial = [InertialParameters::massless(); 4];
    for (slot, (kind, key, name)) in names.iter().enumerate() {
        let Some(name) = name else { continue };
        let index = chain
            .bodies
            .iter()
            .position(|b| b.name == *name)
            .ok_or_else(|| {
                err(
                    key,
                    format!(
                        "the model {} has no body '{name}' (its bodies: {})",
                        file.display(),
                        osim.bodies
                            .iter()
                            .map(|b| b.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
        if segments.iter().flatten().any(|(b, _)| *b == index) {
            return Err(err(key, format!("body '{name}' is mapped to two segments")));
        }
        // The anatomical frame: the joint's child frame on this body.
        let frame = osim
            .joints
            .iter()
            .find(|j| j.child.body.as_deref() == Some(*name))
            .map_or(Isometry3::identity(), |j| j.child.in_body());
        let inv = frame.inverse();
        let (markers, local): (Vec<String>, Vec<Vector3<f64>>) = osim
            .markers
            .iter()
            .filter(|m| m.body.as_deref() == Some(*name))
            .map(|m| (m.name.clone(), (inv * Point3::from(m.location_m)).coords))
            .unzip();
        let pose = poses[index] * frame;
        cals[slot] = Some(SegmentCalibration {
            kind: *kind,
            markers,
            local,
            rigid: true,
            static_frame: AnatomicalFrame {
                rotation: pose.rotation.to_rotation_matrix().into_inner(),
                origin: pose.translation.vector,
            },
        });
        // The arm's segments' inertial parameters (the thorax carries none of the arm's).
        let body = osim
            .bodies
            .iter()
            .find(|b| b.name == *name)
            .filter(|_| *kind != SegmentKind::Thorax);
        if let Some(b) = body {
            let r = frame.rotation.to_rotation_matrix().into_inner();
            let p = armdyn_bsp::SegmentParameters::explicit(
                b.mass_kg,
                r.transpose() * (b.mass_center_m - frame.translation.vector),
                r.transpose() * b.inertia_kg_m2 * r,
            )
            .map_err(|e| err(key, format!("body '{name}': {e}")))?;
            inertial[slot] = InertialParameters::from(&p);
        }
        segments[slot] = Some((index, frame));
    }
    let [thorax, upper_arm, forearm, hand] = cals;
    let (upper_arm, forearm) = (upper_arm.expect("mapped"), forearm.expect("mapped"));
    let from_stature = armdyn_bsp::SegmentLengths::from_stature(subject.height_m, subject.sex)
        .map_err(|e| err("height_m", e.to_string()))?;
    let origin = |c: &SegmentCalibration| c.static_frame.origin;
    let upper_arm_m = (origin(&forearm) - origin(&upper_arm)).norm();
    // Without a hand body the forearm's body carries the hand: its length reaches its most
    // distal marker.
    let forearm_m = match &hand {
        Some(h) => (origin(h) - origin(&forearm)).norm(),
        None => forearm
            .local
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
            .max(1e-3),
    };
    let lengths = armdyn_bsp::SegmentLengths {
        upper_arm_m,
        forearm_m,
        hand_m: from_stature.hand_m,
        thorax_m: from_stature.thorax_m,
    };
    let described = names
        .iter()
        .filter_map(|(k, _, n)| n.map(|n| format!("{} '{n}'", k.name())))
        .collect::<Vec<_>>()
        .join(", ");
    let mut warnings = vec![Warning::new(
        WarningKind::Calibration,
        format!(
            "r segments from the OpenSim model {} ({described}): its joints ({}), markers and inertial parameters; joint centres at the joints' child frames, upper arm {upper_arm_m:.3} m{}",
            file.display(),
            chain
                .coordinates
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            if hand.is_none() {
                "; no hand body: the forearm's body carries the hand, and the wrist transmits only the external load".to_string()
            } else {
                String::new()
            }
        ),
    )
    .note()
    .file(&file)
    .side(Side::Right)];
    warnings.extend(osim.notes.iter().map(|n| {
        Warning::new(WarningKind::Calibration, n.clone())
            .note()
            .file(&file)
    }));
    warnings.extend(super::calibration::gravity_warning(subject, subject_path));
    let cal = Calibration {
        side: Side::Right,
        mirror: None,
        thorax,
        clavicle: None,
        upper_arm,
        forearm,
        hand,
        upper_arm_length_m: lengths.upper_arm_m,
        forearm_length_m: lengths.forearm_m,
        hand_length_m: None,
        warnings: Vec::new(),
        notes: Vec::new(),
        axis_warnings: Vec::new(),
        model_chain: Some(Box::new(ModelChain {
            chain,
            state,
            segments,
        })),
    };
    Ok(SubjectModel {
        subject: subject.clone(),
        subject_path: subject_path.to_path_buf(),
        static_window: StaticWindow {
            file: format!(
                "{} (the model's default pose, no static trial)",
                file.display()
            ),
            choice: WindowChoice::Whole,
            frames: FrameSpan {
                first: 0,
                last: 0,
                start_s: 0.0,
                end_s: 0.0,
            },
            movement: Vec::new(),
        },
        calibrations: vec![cal],
        parameters: vec![ArmParameters {
            upper_arm: inertial[1],
            forearm: inertial[2],
            hand: inertial[3],
        }],
        lengths: vec![lengths],
        residuals: Vec::new(),
        warnings,
        probed: Vec::new(),
    })
}

/// A model's coordinates and generalized forces over a trial (OpenSim's inverse dynamics
/// output): per coordinate, the load the parent body exerts on the child along or about the
/// coordinate's axis, `τ = −a·(M_j + (c_j − o) × F_j)` for a rotation about `a` through `o`
/// and `τ = −a·F_j` for a translation, where `F_j`, `M_j` are armdyn's joint load (by the
/// distal chain on the proximal segment, about the joint centre `c_j`): the columns of the
/// joint's Jacobian transposed (Featherstone 2008, §2.13).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralizedForces {
    /// Coordinate names (the model's).
    pub names: Vec<String>,
    /// Rotational (rad; moment, N·m) or translational (m; force, N).
    pub rotational: Vec<bool>,
    /// Values per coordinate and frame, rad or m.
    pub values: Vec<Vec<f64>>,
    /// Generalized forces per coordinate and frame, N·m or N (NaN where a joint load is
    /// missing; 0 for a coordinate of a joint armdyn computes no load at).
    pub forces: Vec<Vec<f64>>,
}

/// The generalized forces of `c`'s coordinates from the arm's joint loads.
pub(crate) fn generalized_forces(
    c: &crate::kinematics::tracking::CoordinateTrack,
    poses: &crate::kinematics::tracking::TrialPoses,
    loads: &crate::model::ArmLoads,
) -> GeneralizedForces {
    let n = poses.frame_count;
    let mut forces = vec![vec![0.0; n]; c.names.len()];
    for s in &c.steps {
        let (joint, centre) = match s.segment {
            SegmentKind::UpperArm => (&loads.shoulder, &poses.upper_arm.origin),
            SegmentKind::Forearm => (&loads.elbow, &poses.forearm.origin),
            SegmentKind::Hand => match &poses.hand {
                Some(h) => (&loads.wrist, &h.origin),
                None => continue,
            },
            _ => continue,
        };
        for k in 0..n {
            let (f, m) = (joint.lab.force[k], joint.lab.moment[k]);
            let tau = if s.rotation {
                -s.axis[k].dot(&(m + (centre[k] - s.point[k]).cross(&f)))
            } else {
                -s.axis[k].dot(&f)
            };
            forces[s.coordinate][k] += s.scale * tau;
        }
    }
    GeneralizedForces {
        names: c.names.clone(),
        rotational: c.rotational.clone(),
        values: c.values.clone(),
        forces,
    }
}
