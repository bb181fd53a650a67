//! The chain of bodies that the global inverse kinematics solves
//! ([`crate::kinematics::chain`]): bodies hanging from their parents by joints written as steps
//! (fixed transforms, rotations and translations along constant axes by a coordinate or a
//! linear function of one, balls), markers fixed to bodies, and the chain's state. This is the
//! body model's vocabulary, below the algorithms: the OpenSim reader
//! ([`crate::subject::osim`]) builds it, the solver fits it, the calibration carries a
//! model's.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// What sets the value of a rotation or translation step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// `scale · q[index] + offset` (rad or m): a coordinate, or OpenSim's `LinearFunction`.
    Coordinate {
        /// The coordinate.
        index: usize,
        /// Slope.
        scale: f64,
        /// Intercept, rad or m.
        offset: f64,
    },
    /// A fixed value, rad or m (OpenSim's `Constant`; a degree of freedom switched off).
    Constant(f64),
}

impl Drive {
    /// The driven coordinate `index` with slope 1 and no offset.
    pub fn coordinate(index: usize) -> Self {
        Drive::Coordinate {
            index,
            scale: 1.0,
            offset: 0.0,
        }
    }

    fn value(&self, q: &[f64]) -> f64 {
        match *self {
            Drive::Coordinate {
                index,
                scale,
                offset,
            } => scale * q[index] + offset,
            Drive::Constant(v) => v,
        }
    }
}

/// One step of a joint's transform from the parent body's frame to the child's, applied in
/// order, each in the frame the previous steps reached (body-fixed composition).
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// A constant transform (a joint's offset frames).
    Fixed(Isometry3<f64>),
    /// A rotation about `axis` (current frame) by the drive's value, rad.
    Rotation {
        /// Unit axis in the current frame.
        axis: Unit<Vector3<f64>>,
        /// The angle.
        drive: Drive,
    },
    /// A translation along `axis` (current frame) by the drive's value, m.
    Translation {
        /// Unit axis in the current frame.
        axis: Unit<Vector3<f64>>,
        /// The distance.
        drive: Drive,
    },
    /// Three rotational degrees of freedom held as a rotation (`ChainState::balls[index]`).
    Ball {
        /// The ball's index in [`ChainModel::balls`].
        index: usize,
    },
}

/// A scalar coordinate of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Coordinate {
    /// Name (a model's coordinate name, or `<joint>_<angle>`).
    pub name: String,
    /// Rotational (rad) or translational (m).
    pub rotational: bool,
    /// Solved for (`true`) or held at its value in the state (`false`, OpenSim's `locked`).
    pub free: bool,
}

/// A body: its joint to the parent and its name.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name.
    pub name: String,
    /// The parent body (an earlier index), or `None` for a body hanging from the lab.
    pub parent: Option<usize>,
    /// The joint's name.
    pub joint: String,
    /// Parent frame → this body's frame.
    pub steps: Vec<Step>,
}

/// A marker fixed to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainMarker {
    /// Name (the label looked up in the trial).
    pub name: String,
    /// Its body.
    pub body: usize,
    /// Position in the body's frame, m.
    pub local: Vector3<f64>,
    /// Weight in the cost (OpenSim's marker weight).
    pub weight: f64,
}

/// A tree of bodies with joints and markers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChainModel {
    /// Bodies, every parent before its children.
    pub bodies: Vec<Body>,
    /// Scalar coordinates.
    pub coordinates: Vec<Coordinate>,
    /// Names of the ball joints' rotations.
    pub balls: Vec<String>,
    /// Markers.
    pub markers: Vec<ChainMarker>,
}

/// The chain's configuration: one value per coordinate (rad or m) and one rotation per ball.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChainState {
    /// Coordinates, rad or m.
    pub q: Vec<f64>,
    /// Ball rotations (child frame → frame before the ball).
    pub balls: Vec<UnitQuaternion<f64>>,
}

impl ChainModel {
    /// The state with every coordinate at 0 and every ball at the identity.
    pub fn zero_state(&self) -> ChainState {
        ChainState {
            q: vec![0.0; self.coordinates.len()],
            balls: vec![UnitQuaternion::identity(); self.balls.len()],
        }
    }

    /// Checks the tree's indices (parents before children, markers on bodies, drives on
    /// coordinates).
    pub fn check(&self) -> Result<(), ChainError> {
        for (i, b) in self.bodies.iter().enumerate() {
            if b.parent.is_some_and(|p| p >= i) {
                return Err(ChainError::Model(format!(
                    "body {} comes before its parent",
                    b.name
                )));
            }
            for s in &b.steps {
                let bad = match s {
                    Step::Rotation {
                        drive: Drive::Coordinate { index, .. },
                        ..
                    }
                    | Step::Translation {
                        drive: Drive::Coordinate { index, .. },
                        ..
                    } => *index >= self.coordinates.len(),
                    Step::Ball { index } => *index >= self.balls.len(),
                    _ => false,
                };
                if bad {
                    return Err(ChainError::Model(format!(
                        "joint {} drives a coordinate the model does not have",
                        b.joint
                    )));
                }
            }
        }
        if let Some(m) = self.markers.iter().find(|m| m.body >= self.bodies.len()) {
            return Err(ChainError::Model(format!(
                "marker {} is on a body the model does not have",
                m.name
            )));
        }
        Ok(())
    }

    /// The bodies' frames in the lab (body → lab) at `state`, into `out` (one per body).
    pub fn body_poses(&self, state: &ChainState, out: &mut [Isometry3<f64>]) {
        for (i, b) in self.bodies.iter().enumerate() {
            let mut t = b.parent.map_or(Isometry3::identity(), |p| out[p]);
            for s in &b.steps {
                apply_step(&mut t, s, state, |_, _| {});
            }
            out[i] = t;
        }
    }
}

impl ChainModel {
    /// The model as JSON (for exporting it, e.g. to build the same model in OpenSim): bodies
    /// with their parent, joint and steps (`fixed` with `translation` and `rotation` rows,
    /// `rotation`/`translation` with `axis` and `coordinate`/`scale`/`offset` or `constant`,
    /// `ball`), coordinates, balls and markers (body index, `local` in m, weight). Lengths in
    /// m, angles in rad.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        let v3 = |v: &Vector3<f64>| json!([v.x, v.y, v.z]);
        let drive = |d: &Drive| match *d {
            Drive::Coordinate {
                index,
                scale,
                offset,
            } => json!({"coordinate": index, "scale": scale, "offset": offset}),
            Drive::Constant(c) => json!({"constant": c}),
        };
        let steps = |b: &Body| -> Vec<serde_json::Value> {
            b.steps
                .iter()
                .map(|s| match s {
                    Step::Fixed(f) => {
                        let r = f.rotation.to_rotation_matrix().into_inner();
                        json!({"fixed": {
                            "translation": v3(&f.translation.vector),
                            "rotation": (0..3).map(|i| json!([r[(i, 0)], r[(i, 1)], r[(i, 2)]])).collect::<Vec<_>>(),
                        }})
                    }
                    Step::Rotation { axis, drive: d } => {
                        json!({"rotation": {"axis": v3(axis), "drive": drive(d)}})
                    }
                    Step::Translation { axis, drive: d } => {
                        json!({"translation": {"axis": v3(axis), "drive": drive(d)}})
                    }
                    Step::Ball { index } => json!({"ball": index}),
                })
                .collect()
        };
        json!({
            "bodies": self.bodies.iter().map(|b| json!({
                "name": b.name, "parent": b.parent, "joint": b.joint, "steps": steps(b),
            })).collect::<Vec<_>>(),
            "coordinates": self.coordinates.iter().map(|c| json!({
                "name": c.name, "rotational": c.rotational, "free": c.free,
            })).collect::<Vec<_>>(),
            "balls": self.balls,
            "markers": self.markers.iter().map(|m| json!({
                "name": m.name, "body": m.body, "local": v3(&m.local), "weight": m.weight,
            })).collect::<Vec<_>>(),
        })
    }
}

/// Applies one step to `t`, calling `column(axis_lab, point_lab)` for each degree of freedom
/// the step has (in the order of the solver's columns) before it moves the frame.
pub(crate) fn apply_step(
    t: &mut Isometry3<f64>,
    s: &Step,
    state: &ChainState,
    mut column: impl FnMut(Vector3<f64>, Vector3<f64>),
) {
    match s {
        Step::Fixed(f) => *t *= f,
        Step::Rotation { axis, drive } => {
            column(t.rotation * axis.into_inner(), t.translation.vector);
            *t *= UnitQuaternion::from_axis_angle(axis, drive.value(&state.q));
        }
        Step::Translation { axis, drive } => {
            column(t.rotation * axis.into_inner(), t.translation.vector);
            *t *= Translation3::from(axis.into_inner() * drive.value(&state.q));
        }
        Step::Ball { index } => {
            t.rotation *= state.balls[*index];
            for k in 0..3 {
                column(t.rotation * Vector3::ith(k, 1.0), t.translation.vector);
            }
        }
    }
}

/// A model's chain whose bodies carry armdyn's segments (an OpenSim model as the subject):
/// the chain with its markers left out (the trial's are attached per segment), its reference
/// state, and per segment (thorax, upper arm, forearm, hand) its body and its anatomical frame
/// in that body (the joint's child frame: origin at the joint centre).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelChain {
    /// The chain, without markers.
    pub chain: ChainModel,
    /// The model's default state (the first guess).
    pub state: ChainState,
    /// Per segment, thorax, upper arm, forearm, hand: its body and anatomical frame in it.
    pub segments: [Option<(usize, Isometry3<f64>)>; 4],
}

/// Why a chain could not be built or solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// The model's structure is inconsistent.
    #[error("chain model: {0}")]
    Model(String),
    /// Some degrees of freedom have no equation in a frame (too few markers where they act).
    #[error("{0}")]
    Unobservable(String),
}
