//! OpenSim models (`.osim`) as the subject: the subset of the format an upper-limb model uses,
//! read into an [`OsimModel`], turned into armdyn's [`ChainModel`] (its joints, its axes) with
//! the segments' inertial parameters, and written back ([`OsimModel::to_xml`]).
//!
//! # What is read
//!
//! OpenSim 4.x documents (`Version` 40000 and later) and, for the kinematic part, 3.x ones
//! (30000 and later: joints inside their child bodies, `location_in_parent`, markers with
//! `<body>`), as OpenSim itself converts them:
//!
//! - the model's name and `gravity` (m/s², ground frame); `length_units` must be metres;
//! - bodies: `mass` (kg), `mass_center` (m, body frame) and the inertia about the mass centre
//!   in the body's axes (4.x `[Ixx Iyy Izz Ixy Ixz Iyz]`, 3.x `inertia_xx` …), kg·m²;
//! - joints `WeldJoint` (no degree of freedom), `PinJoint` (about the joint frames' Z),
//!   `UniversalJoint` (about X, then the new Y), `BallJoint` (three rotations), `FreeJoint`
//!   (three translations in the parent frame, then a ball) and `CustomJoint`, whose
//!   `SpatialTransform` has `rotation1..3` and `translation1..3`, each with an `axis`, zero or
//!   one coordinate and a `Constant`, a `LinearFunction` or a `MultiplierFunction` of one of
//!   those (a missing function is OpenSim's default: linear of slope 1 with a coordinate, 0
//!   without);
//! - a joint's parent and child frames: a `PhysicalOffsetFrame` of the joint's `<frames>`
//!   (its `socket_parent` `/ground` or `/bodyset/<body>`, `translation`, `orientation`), or
//!   the body or ground itself;
//! - coordinates: name, `default_value`, `range`, `clamped`, `locked`; their motion type
//!   (rotational or translational) follows from the joint, as in OpenSim 4;
//! - markers: name, body (`/bodyset/<body>`, `/ground`; 3.x `<body>`) and `location` (m,
//!   body frame).
//!
//! Display geometry, wrap objects, forces (muscles), controllers, contact geometry, probes and
//! other components do not change the kinematics or the inertial parameters: they are skipped
//! and listed in [`OsimModel::notes`].
//!
//! # What is refused
//!
//! An [`OsimError::Unsupported`] names the file, the element, its line and what armdyn reads
//! instead, for: any other function in a `TransformAxis` (`SimmSpline`, `NaturalCubicSpline`,
//! `PiecewiseLinearFunction`, `PolynomialFunction`, … — couplings such as a knee's), a
//! transform axis of more than one coordinate, a coordinate that is both rotational and
//! translational, any other joint type, a reversed (3.x) joint, an enforced constraint of
//! any kind in `<ConstraintSet>` (disabled ones are noted), frames attached to anything but
//! ground or a body, references to bodies or frames the model does not have, bodies that do
//! not form one tree hanging from ground, and documents older than 3.0.
//!
//! # Conventions (checked against OpenSim 4.6)
//!
//! - An offset frame's `orientation` is body-fixed X-Y-Z Euler angles (rad): its axes in its
//!   base are `R = Rx(o₀)·Ry(o₁)·Rz(o₂)`; its origin is `translation` in the base's frame.
//! - A `CustomJoint` places its child frame C in its parent frame P at
//!   `X_PC = Translation(f₄·a₄ + f₅·a₅ + f₆·a₆) · R(a₁, f₁) · R(a₂, f₂) · R(a₃, f₃)`: the
//!   translation axes in the parent frame, each rotation about its (normalised) axis in the
//!   frame the previous rotations reached (body-fixed), `fᵢ` the axis's function of its
//!   coordinate (Simbody's `FunctionBased` mobilizer).
//! - A body's frame in ground: `X_G,child = X_G,parent · X_parent,P · X_PC · X_child,C⁻¹`.
//! - A `BallJoint`'s (and a `FreeJoint`'s) three rotational coordinates are body-fixed X-Y-Z
//!   angles of the ball's rotation ([`ball_rotation`], [`ball_coordinates`]).
//!
//! How they were checked: `crates/armdyn/dev/opensim_ik/opensim_ik.py` recorded OpenSim's body
//! and marker positions for arm26 and for a conventions model (non-zero offset orientations,
//! three rotations about non-orthogonal axes, driven and constant translations) at 20
//! coordinate sets each, and `crates/armdyn/dev/osim_joints/osim_joints.py` those of a model
//! with a ball, a free and a universal joint at 8; the integration tests (`tests/it/osim.rs`)
//! compare [`ChainModel::body_poses`] with them (within 1.4·10⁻¹⁵ m and 1.4·10⁻¹⁵ in rotation
//! entries: rounding). `dev/osim_joints/load_written.py` loaded the three models as
//! [`OsimModel::to_xml`] writes them in OpenSim 4.6, whose forward kinematics of them was the
//! goldens' exactly.
//!
//! # As written
//!
//! [`OsimModel::to_xml`] writes an OpenSim 4 document of what the model holds (no geometry,
//! no muscles): a 3.x model's joints come out as 4.x joints with their offset frames
//! (`<body>_offset`), as OpenSim converts them. Numbers are printed to round-trip exactly.
//!
//! # As a chain
//!
//! [`OsimModel::chain`] keeps every body (ground is not one: a body hanging from ground has
//! no parent, its ground offset a [`Step::Fixed`]), parents before children; the scalar
//! coordinates in the model's order (`free` unless `locked`), ball and free joints' rotations
//! as [`Step::Ball`]s named after their joints; the markers with weight 1. A marker fixed in
//! ground is kept on a massless body named after ground (no parent, no steps), added first when
//! a marker needs it.
//!
//! ```
//! use armdyn::subject::osim::OsimModel;
//! use std::path::Path;
//!
//! let xml = r#"<OpenSimDocument Version="40000"><Model name="m">
//!   <gravity>0 -9.81 0</gravity>
//!   <BodySet><objects><Body name="arm"><mass>2</mass><mass_center>0 -0.1 0</mass_center>
//!     <inertia>0.01 0.002 0.01 0 0 0</inertia></Body></objects></BodySet>
//!   <JointSet><objects><PinJoint name="shoulder">
//!     <socket_parent_frame>/ground</socket_parent_frame>
//!     <socket_child_frame>/bodyset/arm</socket_child_frame>
//!     <coordinates><Coordinate name="elev"><default_value>0.5</default_value></Coordinate></coordinates>
//!   </PinJoint></objects></JointSet>
//!   <MarkerSet><objects><Marker name="EL"><socket_parent_frame>/bodyset/arm</socket_parent_frame>
//!     <location>0 -0.3 0</location></Marker></objects></MarkerSet>
//! </Model></OpenSimDocument>"#;
//! let model = OsimModel::parse(xml, Path::new("m.osim"))?;
//! let chain = model.chain()?;
//! let state = model.default_state()?;
//! let mut poses = vec![nalgebra::Isometry3::identity(); chain.bodies.len()];
//! chain.body_poses(&state, &mut poses);
//! let el = poses[0] * nalgebra::Point3::from(chain.markers[0].local);
//! assert!((el.x - 0.3 * 0.5_f64.sin()).abs() < 1e-15);
//!
//! // A spline coupling is refused by element and line.
//! let spline = xml.replace(
//!     "<PinJoint name=\"shoulder\">",
//!     "<CustomJoint name=\"shoulder\"><SpatialTransform><TransformAxis name=\"rotation1\">\
//!      <coordinates>elev</coordinates><axis>0 0 1</axis><SimmSpline name=\"function\"/>\
//!      </TransformAxis></SpatialTransform>",
//! ).replace("</PinJoint>", "</CustomJoint>");
//! let e = OsimModel::parse(&spline, Path::new("m.osim")).unwrap_err().to_string();
//! assert!(e.contains("line 5") && e.contains("<SimmSpline>"), "{e}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::model::chain::{Body, ChainMarker, ChainModel, ChainState, Coordinate, Drive, Step};
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use roxmltree::{Document, Node};
use std::path::{Path, PathBuf};

/// The size limit of an `.osim` file: 64 MiB (a full-body model with muscles is a few MB).
pub const OSIM_LIMIT: u64 = 64 << 20;

/// Why an `.osim` file could not be read or turned into a chain.
#[derive(Debug, thiserror::Error)]
pub enum OsimError {
    /// The file could not be read.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// Not well-formed XML.
    #[error("{}: line {line}: not well-formed XML: {message}", file.display())]
    Xml {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: u32,
        /// The parser's message.
        message: String,
    },
    /// An element armdyn does not read (or a value it cannot use).
    #[error("{}: line {line}: <{element}>: {message}", file.display())]
    Unsupported {
        /// The file.
        file: PathBuf,
        /// The element's name.
        element: String,
        /// 1-based line of the element's start.
        line: u32,
        /// What is wrong and what armdyn reads instead.
        message: String,
    },
    /// A model armdyn's chain cannot express (found after reading).
    #[error("OpenSim model {model}: {message}")]
    Chain {
        /// The model's name.
        model: String,
        /// What is wrong.
        message: String,
    },
}

/// A body's inertial parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct OsimBody {
    /// Name.
    pub name: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Mass centre in the body frame, m.
    pub mass_center_m: Vector3<f64>,
    /// Inertia about the mass centre in the body's axes, kg·m² (from OpenSim's
    /// `[Ixx Iyy Izz Ixy Ixz Iyz]`, products as the tensor's off-diagonal entries).
    pub inertia_kg_m2: Matrix3<f64>,
}

/// Rotational (rad) or translational (m).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionType {
    /// An angle, rad.
    Rotational,
    /// A distance, m.
    Translational,
}

/// A generalized coordinate of a joint.
#[derive(Debug, Clone, PartialEq)]
pub struct OsimCoordinate {
    /// Name.
    pub name: String,
    /// Rotational or translational.
    pub motion: MotionType,
    /// `default_value`, rad or m.
    pub default_value: f64,
    /// `range` `[min, max]`, rad or m.
    pub range: [f64; 2],
    /// Whether the value is held within `range`.
    pub clamped: bool,
    /// Held at its value (not solved for).
    pub locked: bool,
}

/// A joint's parent or child frame: an offset frame fixed to a body (or ground), or the body
/// itself (`offset_name: None`, zero offset).
#[derive(Debug, Clone, PartialEq)]
pub struct JointFrame {
    /// The `PhysicalOffsetFrame`'s name, `None` when the joint's socket names the body.
    pub offset_name: Option<String>,
    /// The body it is fixed to, `None` for ground.
    pub body: Option<String>,
    /// The frame's origin in the body's frame, m.
    pub translation_m: Vector3<f64>,
    /// The frame's orientation in the body: body-fixed X-Y-Z Euler angles, rad.
    pub orientation_xyz_rad: Vector3<f64>,
}

impl JointFrame {
    /// The frame in its body (frame → body).
    pub fn in_body(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation_m),
            ball_rotation(self.orientation_xyz_rad.into()),
        )
    }
}

/// The function of a transform axis, of its coordinate `q` (rad or m).
#[derive(Debug, Clone, PartialEq)]
pub enum AxisFunction {
    /// `value`, whatever `q`.
    Constant(f64),
    /// `slope·q + intercept`.
    Linear {
        /// Slope.
        slope: f64,
        /// Intercept, rad or m.
        intercept: f64,
    },
    /// `scale·f(q)` (what OpenSim's scaling wraps translations in).
    Multiplier {
        /// The factor.
        scale: f64,
        /// The function scaled.
        function: Box<AxisFunction>,
    },
}

impl AxisFunction {
    /// `(slope, intercept)` of the function as a linear one.
    pub fn linear(&self) -> (f64, f64) {
        match self {
            AxisFunction::Constant(v) => (0.0, *v),
            AxisFunction::Linear { slope, intercept } => (*slope, *intercept),
            AxisFunction::Multiplier { scale, function } => {
                let (a, b) = function.linear();
                (scale * a, scale * b)
            }
        }
    }

    fn is_constant(&self) -> bool {
        match self {
            AxisFunction::Constant(_) => true,
            AxisFunction::Linear { .. } => false,
            AxisFunction::Multiplier { function, .. } => function.is_constant(),
        }
    }
}

/// One of a `CustomJoint`'s six transform axes.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformAxis {
    /// The axis as written (OpenSim normalises it), parent-offset frame for translations, the
    /// frame the previous rotations reached for rotations.
    pub axis: Vector3<f64>,
    /// The coordinate it is a function of (`None`: a constant).
    pub coordinate: Option<String>,
    /// The function.
    pub function: AxisFunction,
}

/// What a joint allows.
#[derive(Debug, Clone, PartialEq)]
pub enum JointKind {
    /// No degree of freedom.
    Weld,
    /// A rotation about the joint frames' common Z axis.
    Pin,
    /// A rotation about X, then about the new Y.
    Universal,
    /// Three rotations (coordinates: body-fixed X-Y-Z angles).
    Ball,
    /// Three translations along the parent frame's axes and a ball (coordinates: the three
    /// angles, then the three translations).
    Free,
    /// `rotation1..3` then `translation1..3`.
    Custom(Box<[TransformAxis; 6]>),
}

impl JointKind {
    /// OpenSim's element name.
    pub fn element(&self) -> &'static str {
        match self {
            JointKind::Weld => "WeldJoint",
            JointKind::Pin => "PinJoint",
            JointKind::Universal => "UniversalJoint",
            JointKind::Ball => "BallJoint",
            JointKind::Free => "FreeJoint",
            JointKind::Custom(_) => "CustomJoint",
        }
    }
}

/// A joint: child body in parent body (or ground).
#[derive(Debug, Clone, PartialEq)]
pub struct OsimJoint {
    /// Name.
    pub name: String,
    /// Its type and transform.
    pub kind: JointKind,
    /// The parent frame.
    pub parent: JointFrame,
    /// The child frame (its `body` is always a body).
    pub child: JointFrame,
    /// Its coordinates, in order.
    pub coordinates: Vec<OsimCoordinate>,
}

/// A marker fixed to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct OsimMarker {
    /// Name.
    pub name: String,
    /// Its body, `None` for ground.
    pub body: Option<String>,
    /// Position in the body's frame, m.
    pub location_m: Vector3<f64>,
}

/// The kinematic and inertial content of an OpenSim model.
///
/// Two models are equal when that content is: [`OsimModel::notes`] (what a reader skipped) is
/// not compared.
#[derive(Debug, Clone)]
pub struct OsimModel {
    /// The model's name.
    pub name: String,
    /// Ground's name (`ground`).
    pub ground: String,
    /// Gravity in the ground frame, m/s².
    pub gravity_m_s2: Vector3<f64>,
    /// Bodies, in the file's order.
    pub bodies: Vec<OsimBody>,
    /// Joints, in the file's order (the model's coordinates are theirs, in this order).
    pub joints: Vec<OsimJoint>,
    /// Markers.
    pub markers: Vec<OsimMarker>,
    /// What was read but skipped (geometry, wrap objects, forces, …), one line each.
    pub notes: Vec<String>,
}

impl PartialEq for OsimModel {
    fn eq(&self, o: &Self) -> bool {
        self.name == o.name
            && self.ground == o.ground
            && self.gravity_m_s2 == o.gravity_m_s2
            && self.bodies == o.bodies
            && self.joints == o.joints
            && self.markers == o.markers
    }
}

/// The rotation of body-fixed X-Y-Z angles `[a, b, c]` (rad): `Rx(a)·Ry(b)·Rz(c)`, OpenSim's
/// offset-frame `orientation` and a `BallJoint`'s coordinates.
pub fn ball_rotation(xyz_rad: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), xyz_rad[0])
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), xyz_rad[1])
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), xyz_rad[2])
}

/// The body-fixed X-Y-Z angles `[a, b, c]` (rad, `b` in `[−π/2, π/2]`) of a rotation: the
/// inverse of [`ball_rotation`], a `BallJoint`'s three coordinate values.
pub fn ball_coordinates(r: &UnitQuaternion<f64>) -> [f64; 3] {
    let m = r.to_rotation_matrix();
    let m = m.matrix();
    // R = Rx(a)Ry(b)Rz(c): R02 = sin b, R12 = −sin a cos b, R22 = cos a cos b,
    // R01 = −cos b sin c, R00 = cos b cos c.
    let b = m[(0, 2)].atan2((m[(0, 0)].powi(2) + m[(0, 1)].powi(2)).sqrt());
    let a = (-m[(1, 2)]).atan2(m[(2, 2)]);
    let c = (-m[(0, 1)]).atan2(m[(0, 0)]);
    [a, b, c]
}

/// Where a model coordinate goes in a [`ChainState`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    /// `q[index]`.
    Scalar(usize),
    /// Angle `k` of ball `index`.
    Ball(usize, usize),
}

/// How the model maps onto the chain.
struct Layout {
    /// Joints (indices into `OsimModel::joints`), each parent body placed before its children.
    order: Vec<usize>,
    /// Where each model coordinate goes, in the model's order.
    slots: Vec<Slot>,
    /// The balls' names (their joints').
    balls: Vec<String>,
}

impl OsimModel {
    /// Reads an `.osim` file (within [`OSIM_LIMIT`]).
    pub fn read(path: &Path) -> Result<Self, OsimError> {
        let text = crate::input::read_text(path, OSIM_LIMIT, "OpenSim model")?;
        Self::parse(&text, path)
    }

    /// Parses the text of an `.osim` file; `file` names it in messages.
    pub fn parse(text: &str, file: &Path) -> Result<Self, OsimError> {
        let doc = Document::parse(text).map_err(|e| OsimError::Xml {
            file: file.to_path_buf(),
            line: e.pos().row,
            message: e.to_string(),
        })?;
        let cx = Cx { doc: &doc, file };
        read::model(&cx)
    }

    /// Body `name`'s inertial parameters as armdyn's segment parameters: mass, the mass
    /// centre from the joint centre (the origin of the body's joint frame, its child offset)
    /// in the body's axes, the inertia about the mass centre in the body's axes; validated as
    /// any explicit segment (a massless body such as arm26's `base` is refused).
    pub fn segment_parameters(
        &self,
        name: &str,
    ) -> Result<armdyn_bsp::SegmentParameters, OsimError> {
        let err = |message: String| OsimError::Chain {
            model: self.name.clone(),
            message,
        };
        let b = self
            .bodies
            .iter()
            .find(|b| b.name == name)
            .ok_or_else(|| err(format!("no body {name}")))?;
        let centre = self
            .joints
            .iter()
            .find(|j| j.child.body.as_deref() == Some(name))
            .map_or(Vector3::zeros(), |j| j.child.translation_m);
        armdyn_bsp::SegmentParameters::explicit(
            b.mass_kg,
            b.mass_center_m - centre,
            b.inertia_kg_m2,
        )
        .map_err(|e| err(format!("body {name}: {e}")))
    }

    /// The model's coordinates, in its order (the joints' in the file's order).
    pub fn coordinates(&self) -> impl Iterator<Item = &OsimCoordinate> + '_ {
        self.joints.iter().flat_map(|j| j.coordinates.iter())
    }

    /// Joints in parent-before-child order and where each model coordinate goes.
    fn layout(&self) -> Result<Layout, OsimError> {
        let err = |message: String| OsimError::Chain {
            model: self.name.clone(),
            message,
        };
        // Joints ordered so that each parent body comes before its children.
        let mut placed: Vec<&str> = Vec::new();
        let mut order = Vec::new();
        while order.len() < self.joints.len() {
            let before = order.len();
            for (i, j) in self.joints.iter().enumerate() {
                if order.contains(&i) {
                    continue;
                }
                if j.parent.body.as_deref().is_none_or(|p| placed.contains(&p)) {
                    order.push(i);
                    placed.push(j.child.body.as_deref().unwrap_or_default());
                }
            }
            if order.len() == before {
                return Err(err(
                    "its joints do not form a tree hanging from ground (a loop of bodies)".into(),
                ));
            }
        }
        let mut slots = Vec::new();
        let mut balls = Vec::new();
        let mut scalar = 0;
        for j in &self.joints {
            let ball_coords = match j.kind {
                JointKind::Ball | JointKind::Free => 3,
                _ => 0,
            };
            for k in 0..j.coordinates.len() {
                if k < ball_coords {
                    if k == 0 {
                        balls.push(j.name.clone());
                    }
                    slots.push(Slot::Ball(balls.len() - 1, k));
                } else {
                    slots.push(Slot::Scalar(scalar));
                    scalar += 1;
                }
            }
        }
        Ok(Layout {
            order,
            slots,
            balls,
        })
    }

    /// The model as armdyn's chain: bodies parents first (ground is not a body), scalar
    /// coordinates in the model's order, ball and free joints' rotations as balls named after
    /// their joints, markers with weight 1 (see the module's docs for a marker on ground).
    pub fn chain(&self) -> Result<ChainModel, OsimError> {
        let Layout {
            order,
            slots,
            balls,
        } = self.layout()?;
        for j in &self.joints {
            if matches!(j.kind, JointKind::Ball | JointKind::Free)
                && let Some(c) = j.coordinates[..3].iter().find(|c| c.locked)
            {
                return Err(OsimError::Chain {
                    model: self.name.clone(),
                    message: format!(
                        "coordinate {} of {} {} is locked: armdyn's ball joints turn freely (unlock it, or model the joint as a CustomJoint)",
                        c.name,
                        j.kind.element(),
                        j.name
                    ),
                });
            }
        }
        let mut chain = ChainModel {
            balls,
            ..Default::default()
        };
        let coords: Vec<&OsimCoordinate> = self.coordinates().collect();
        for (c, s) in coords.iter().zip(&slots) {
            if let Slot::Scalar(_) = s {
                chain.coordinates.push(Coordinate {
                    name: c.name.clone(),
                    rotational: c.motion == MotionType::Rotational,
                    free: !c.locked,
                });
            }
        }
        let slot_of = |name: &str| coords.iter().position(|c| c.name == name).map(|i| slots[i]);
        let ground_body = self.markers.iter().any(|m| m.body.is_none());
        if ground_body {
            chain.bodies.push(Body {
                name: self.ground.clone(),
                parent: None,
                joint: self.ground.clone(),
                steps: vec![],
            });
        }
        // Chain index of each model body, as placed.
        let mut index: Vec<(&str, usize)> = Vec::new();
        let err = |message: String| OsimError::Chain {
            model: self.name.clone(),
            message,
        };
        for &ji in &order {
            let j = &self.joints[ji];
            let parent = match &j.parent.body {
                None => None,
                Some(p) => Some(
                    index
                        .iter()
                        .find(|(n, _)| n == p)
                        .map(|(_, i)| *i)
                        .ok_or_else(|| {
                            err(format!("joint {}'s parent body {p} is not placed", j.name))
                        })?,
                ),
            };
            let steps = joint_steps(j, &slot_of)?;
            let child = j.child.body.as_deref().unwrap_or_default();
            index.push((child, chain.bodies.len()));
            chain.bodies.push(Body {
                name: child.to_string(),
                parent,
                joint: j.name.clone(),
                steps,
            });
        }
        for m in &self.markers {
            let body = match &m.body {
                None => 0,
                Some(b) => index
                    .iter()
                    .find(|(n, _)| n == b)
                    .map(|(_, i)| *i)
                    .ok_or_else(|| {
                        err(format!(
                            "marker {} is on body {b}, which no joint holds",
                            m.name
                        ))
                    })?,
            };
            chain.markers.push(ChainMarker {
                name: m.name.clone(),
                body,
                local: m.location_m,
                weight: 1.0,
            });
        }
        chain.check().map_err(|e| OsimError::Chain {
            model: self.name.clone(),
            message: e.to_string(),
        })?;
        Ok(chain)
    }

    /// The chain's state for the model's coordinate values (rad or m, in the model's order,
    /// [`OsimModel::coordinates`]): scalar coordinates into `q`, each ball or free joint's
    /// three angles into its ball rotation.
    pub fn coordinate_state(&self, values: &[f64]) -> Result<ChainState, OsimError> {
        let Layout { slots, balls, .. } = self.layout()?;
        if values.len() != slots.len() {
            return Err(OsimError::Chain {
                model: self.name.clone(),
                message: format!(
                    "{} coordinate values given for {} coordinates",
                    values.len(),
                    slots.len()
                ),
            });
        }
        let scalars = slots
            .iter()
            .filter(|s| matches!(s, Slot::Scalar(_)))
            .count();
        let mut q = vec![0.0; scalars];
        let mut angles = vec![[0.0; 3]; balls.len()];
        for (v, s) in values.iter().zip(&slots) {
            match *s {
                Slot::Scalar(i) => q[i] = *v,
                Slot::Ball(b, k) => angles[b][k] = *v,
            }
        }
        Ok(ChainState {
            q,
            balls: angles.into_iter().map(ball_rotation).collect(),
        })
    }

    /// The model's coordinate values (rad or m, in its order) of a chain state: the inverse of
    /// [`OsimModel::coordinate_state`] (ball angles by [`ball_coordinates`]).
    pub fn coordinate_values(&self, state: &ChainState) -> Result<Vec<f64>, OsimError> {
        let Layout { slots, .. } = self.layout()?;
        Ok(slots
            .iter()
            .map(|s| match *s {
                Slot::Scalar(i) => state.q[i],
                Slot::Ball(b, k) => ball_coordinates(&state.balls[b])[k],
            })
            .collect())
    }

    /// The state at the coordinates' `default_value`s.
    pub fn default_state(&self) -> Result<ChainState, OsimError> {
        let v: Vec<f64> = self.coordinates().map(|c| c.default_value).collect();
        self.coordinate_state(&v)
    }

    /// The model as an OpenSim 4 document (`Version` 40000) of the subset this module reads:
    /// ground, gravity, bodies, joints with their offset frames and coordinates, markers.
    pub fn to_xml(&self) -> String {
        write::model(self)
    }
}

/// The steps of a joint: parent offset, the joint's own motion, child offset inverted.
fn joint_steps(
    j: &OsimJoint,
    slot_of: &dyn Fn(&str) -> Option<Slot>,
) -> Result<Vec<Step>, OsimError> {
    let mut steps = vec![];
    let p = j.parent.in_body();
    if p != Isometry3::identity() {
        steps.push(Step::Fixed(p));
    }
    let scalar = |name: &str| match slot_of(name) {
        Some(Slot::Scalar(i)) => i,
        // The reader checked that a joint's axes name its own scalar coordinates.
        _ => unreachable!("coordinate {name} is not scalar"),
    };
    let rot = |axis: Unit<Vector3<f64>>, name: &str| Step::Rotation {
        axis,
        drive: Drive::coordinate(scalar(name)),
    };
    let c = &j.coordinates;
    match &j.kind {
        JointKind::Weld => {}
        JointKind::Pin => steps.push(rot(Vector3::z_axis(), &c[0].name)),
        JointKind::Universal => {
            steps.push(rot(Vector3::x_axis(), &c[0].name));
            steps.push(rot(Vector3::y_axis(), &c[1].name));
        }
        JointKind::Ball => {
            let Some(Slot::Ball(index, _)) = slot_of(&c[0].name) else {
                unreachable!("a ball's first coordinate is a ball slot")
            };
            steps.push(Step::Ball { index });
        }
        JointKind::Free => {
            for (k, axis) in [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()]
                .into_iter()
                .enumerate()
            {
                steps.push(Step::Translation {
                    axis,
                    drive: Drive::coordinate(scalar(&c[3 + k].name)),
                });
            }
            let Some(Slot::Ball(index, _)) = slot_of(&c[0].name) else {
                unreachable!("a free joint's first coordinate is a ball slot")
            };
            steps.push(Step::Ball { index });
        }
        JointKind::Custom(axes) => {
            let drive = |t: &TransformAxis| {
                let (slope, intercept) = t.function.linear();
                match (&t.coordinate, t.function.is_constant()) {
                    (Some(name), false) => Drive::Coordinate {
                        index: scalar(name),
                        scale: slope,
                        offset: intercept,
                    },
                    _ => Drive::Constant(intercept),
                }
            };
            // Translations first (parent-frame axes), then the body-fixed rotations.
            for t in &axes[3..] {
                let d = drive(t);
                if d != Drive::Constant(0.0) {
                    steps.push(Step::Translation {
                        axis: Unit::new_normalize(t.axis),
                        drive: d,
                    });
                }
            }
            for t in &axes[..3] {
                let d = drive(t);
                if d != Drive::Constant(0.0) {
                    steps.push(Step::Rotation {
                        axis: Unit::new_normalize(t.axis),
                        drive: d,
                    });
                }
            }
        }
    }
    let ci = j.child.in_body().inverse();
    if ci != Isometry3::identity() {
        steps.push(Step::Fixed(ci));
    }
    Ok(steps)
}

/// The document being read and its file, for messages.
struct Cx<'a, 'i> {
    doc: &'a Document<'i>,
    file: &'a Path,
}

impl Cx<'_, '_> {
    fn line(&self, n: Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }

    fn refuse(&self, n: Node, message: impl Into<String>) -> OsimError {
        OsimError::Unsupported {
            file: self.file.to_path_buf(),
            element: n.tag_name().name().to_string(),
            line: self.line(n),
            message: message.into(),
        }
    }
}

mod read {
    //! The reader, in the document's order, so that the first offending element is the one
    //! reported.
    use super::*;

    const FUNCTIONS: &str = "armdyn reads Constant, LinearFunction and MultiplierFunction (of one of those) in a TransformAxis: a joint whose motion is a spline or another function of its coordinates (a coupling, e.g. a knee's) is not a chain of constant axes";

    fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
        n.children().filter(|c| c.is_element())
    }

    fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
        elements(n).find(|c| c.tag_name().name() == tag)
    }

    fn objects<'a, 'i>(set: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
        child(set, "objects").into_iter().flat_map(elements)
    }

    fn text<'a>(n: Node<'a, '_>) -> &'a str {
        n.text().unwrap_or("").trim()
    }

    fn name(cx: &Cx, n: Node) -> Result<String, OsimError> {
        match n.attribute("name") {
            Some(s) if !s.trim().is_empty() => Ok(s.trim().to_string()),
            _ => Err(cx.refuse(n, "has no name attribute")),
        }
    }

    fn numbers(cx: &Cx, n: Node, count: usize) -> Result<Vec<f64>, OsimError> {
        let v: Result<Vec<f64>, _> = text(n).split_whitespace().map(str::parse).collect();
        match v {
            Ok(v) if v.len() == count && v.iter().all(|x| x.is_finite()) => Ok(v),
            _ => Err(cx.refuse(
                n,
                format!("expected {count} finite numbers, found '{}'", text(n)),
            )),
        }
    }

    fn number(cx: &Cx, n: Node) -> Result<f64, OsimError> {
        Ok(numbers(cx, n, 1)?[0])
    }

    fn vec3(cx: &Cx, n: Node) -> Result<Vector3<f64>, OsimError> {
        let v = numbers(cx, n, 3)?;
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    fn opt_vec3(cx: &Cx, parent: Node, tag: &str) -> Result<Vector3<f64>, OsimError> {
        child(parent, tag).map_or(Ok(Vector3::zeros()), |n| vec3(cx, n))
    }

    fn boolean(cx: &Cx, n: Node) -> Result<bool, OsimError> {
        match text(n) {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            t => Err(cx.refuse(n, format!("expected true or false, found '{t}'"))),
        }
    }

    fn opt_bool(cx: &Cx, parent: Node, tag: &str, default: bool) -> Result<bool, OsimError> {
        child(parent, tag).map_or(Ok(default), |n| boolean(cx, n))
    }

    /// A set's contents for a note: `ForceSet: 6 (Thelen2003Muscle ×6)`.
    fn note_set(set: Node, notes: &mut Vec<String>) {
        let mut kinds: Vec<(String, usize)> = Vec::new();
        for o in objects(set) {
            let k = o.tag_name().name().to_string();
            match kinds.iter_mut().find(|(n, _)| *n == k) {
                Some(e) => e.1 += 1,
                None => kinds.push((k, 1)),
            }
        }
        if !kinds.is_empty() {
            let list: Vec<String> = kinds.iter().map(|(k, n)| format!("{k} ×{n}")).collect();
            notes.push(format!(
                "ignored <{}>: {} (no effect on kinematics or inertial parameters)",
                set.tag_name().name(),
                list.join(", ")
            ));
        }
    }

    /// A joint as read, before its references are checked.
    struct Read {
        joint: OsimJoint,
        node_line: (String, u32),
    }

    pub(super) fn model(cx: &Cx) -> Result<OsimModel, OsimError> {
        let root = cx.doc.root_element();
        if root.tag_name().name() != "OpenSimDocument" {
            return Err(cx.refuse(root, "not an OpenSim document (expected <OpenSimDocument>)"));
        }
        let version: u32 = root
            .attribute("Version")
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| cx.refuse(root, "no Version attribute"))?;
        if version < 30000 {
            return Err(cx.refuse(
                root,
                format!("Version {version}: armdyn reads OpenSim 3.0 (30000) and later; open and save the model with OpenSim 4 first"),
            ));
        }
        let m = child(root, "Model").ok_or_else(|| cx.refuse(root, "has no <Model>"))?;
        let mut model = OsimModel {
            name: m.attribute("name").unwrap_or("").to_string(),
            ground: "ground".into(),
            gravity_m_s2: Vector3::new(0.0, -9.80665, 0.0),
            bodies: vec![],
            joints: vec![],
            markers: vec![],
            notes: vec![],
        };
        let mut joints: Vec<Read> = Vec::new();
        // Lines of the bodies' and markers' elements, for messages.
        let mut body_lines: Vec<u32> = Vec::new();
        let mut marker_lines: Vec<u32> = Vec::new();
        for e in elements(m) {
            match e.tag_name().name() {
                "gravity" => model.gravity_m_s2 = vec3(cx, e)?,
                "length_units" => {
                    if !matches!(text(e), "meters" | "m" | "metres") {
                        return Err(
                            cx.refuse(e, format!("'{}': armdyn reads models in meters", text(e)))
                        );
                    }
                }
                "force_units" | "credits" | "publications" | "defaults" | "validate"
                | "assembly_accuracy" => {}
                "Ground" => {
                    model.ground = name(cx, e)?;
                    note_geometry(e, &model.ground, &mut model.notes);
                }
                "BodySet" => bodies(cx, e, &mut model, &mut joints, &mut body_lines)?,
                "JointSet" => {
                    for j in objects(e) {
                        joints.push(joint(cx, j, None)?);
                    }
                }
                "ConstraintSet" => constraints(cx, e, &mut model.notes)?,
                "MarkerSet" => {
                    for k in objects(e) {
                        model.markers.push(marker(cx, k, &model.ground)?);
                        marker_lines.push(cx.line(k));
                    }
                }
                "ForceSet" | "ControllerSet" | "ContactGeometrySet" | "ProbeSet"
                | "ComponentSet" => note_set(e, &mut model.notes),
                other => {
                    if elements(e).next().is_some() {
                        model
                            .notes
                            .push(format!("ignored <{other}> (line {})", cx.line(e)));
                    }
                }
            }
        }
        // References: every frame on ground or a body the model has, every body held by
        // exactly one joint, every marker on a body or ground.
        let ground = model.ground.clone();
        let has = |b: &Option<String>| {
            b.as_ref()
                .is_none_or(|b| model.bodies.iter().any(|x| &x.name == b))
        };
        let no_body = |(element, line): &(String, u32), what: &str, b: &Option<String>| {
            OsimError::Unsupported {
                file: cx.file.to_path_buf(),
                element: element.clone(),
                line: *line,
                message: format!(
                    "its {what} is on body {}, which the model's BodySet does not have",
                    b.as_deref().unwrap_or(&ground)
                ),
            }
        };
        for r in &joints {
            if !has(&r.joint.parent.body) {
                return Err(no_body(&r.node_line, "parent frame", &r.joint.parent.body));
            }
            if !has(&r.joint.child.body) {
                return Err(no_body(&r.node_line, "child frame", &r.joint.child.body));
            }
            if r.joint.child.body.is_none() {
                return Err(OsimError::Unsupported {
                    file: cx.file.to_path_buf(),
                    element: r.node_line.0.clone(),
                    line: r.node_line.1,
                    message: "its child frame is on ground: armdyn reads joints whose child is a body (ground is the root)".into(),
                });
            }
        }
        for (b, &line) in model.bodies.iter().zip(&body_lines) {
            let held: Vec<&Read> = joints
                .iter()
                .filter(|r| r.joint.child.body.as_deref() == Some(b.name.as_str()))
                .collect();
            if held.len() > 1 {
                let r = held[1];
                return Err(OsimError::Unsupported {
                    file: cx.file.to_path_buf(),
                    element: r.node_line.0.clone(),
                    line: r.node_line.1,
                    message: format!(
                        "body {} is already the child of joint {}: armdyn reads a tree (no closed loops)",
                        b.name, held[0].joint.name
                    ),
                });
            }
            if held.is_empty() {
                return Err(OsimError::Unsupported {
                    file: cx.file.to_path_buf(),
                    element: "Body".into(),
                    line,
                    message: format!(
                        "body {} is the child of no joint: armdyn reads models whose bodies all hang from ground through joints",
                        b.name
                    ),
                });
            }
        }
        model.joints = joints.into_iter().map(|r| r.joint).collect();
        let mut seen: Vec<&str> = Vec::new();
        for c in model.coordinates() {
            if seen.contains(&c.name.as_str()) {
                return Err(OsimError::Chain {
                    model: model.name.clone(),
                    message: format!("two coordinates are named {}", c.name),
                });
            }
            seen.push(&c.name);
        }
        if let Some((k, &line)) = model
            .markers
            .iter()
            .zip(&marker_lines)
            .find(|(k, _)| !has(&k.body))
        {
            return Err(OsimError::Unsupported {
                file: cx.file.to_path_buf(),
                element: "Marker".into(),
                line,
                message: format!(
                    "marker {} is on body {}, which the model's BodySet does not have",
                    k.name,
                    k.body.as_deref().unwrap_or_default()
                ),
            });
        }
        // The bodies form a tree hanging from ground (no loop).
        model.layout()?;
        Ok(model)
    }

    fn note_geometry(body: Node, name: &str, notes: &mut Vec<String>) {
        for e in elements(body) {
            let tag = e.tag_name().name();
            let nonempty = match tag {
                "attached_geometry" | "VisibleObject" | "components" => {
                    elements(e).next().is_some()
                }
                "WrapObjectSet" => objects(e).next().is_some(),
                _ => false,
            };
            if nonempty {
                notes.push(format!("{name}: ignored <{tag}>"));
            }
        }
    }

    fn bodies(
        cx: &Cx,
        set: Node,
        model: &mut OsimModel,
        joints: &mut Vec<Read>,
        lines: &mut Vec<u32>,
    ) -> Result<(), OsimError> {
        for b in objects(set) {
            if b.tag_name().name() != "Body" {
                return Err(cx.refuse(b, "armdyn reads <Body> elements in a BodySet"));
            }
            let name = name(cx, b)?;
            // OpenSim 3.x: ground is a body of the BodySet, with an empty <Joint/>.
            let three_ground =
                name == "ground" && child(b, "Joint").is_some_and(|j| elements(j).next().is_none());
            if three_ground {
                model.ground = name;
                continue;
            }
            let mass_kg = child(b, "mass").map_or(Ok(0.0), |n| number(cx, n))?;
            let mass_center_m = opt_vec3(cx, b, "mass_center")?;
            let inertia = match child(b, "inertia") {
                Some(n) => numbers(cx, n, 6)?,
                None => {
                    let mut v = vec![0.0; 6];
                    for (k, tag) in [
                        "inertia_xx",
                        "inertia_yy",
                        "inertia_zz",
                        "inertia_xy",
                        "inertia_xz",
                        "inertia_yz",
                    ]
                    .iter()
                    .enumerate()
                    {
                        if let Some(n) = child(b, tag) {
                            v[k] = number(cx, n)?;
                        }
                    }
                    v
                }
            };
            let (xx, yy, zz, xy, xz, yz) = (
                inertia[0], inertia[1], inertia[2], inertia[3], inertia[4], inertia[5],
            );
            note_geometry(b, &name, &mut model.notes);
            lines.push(cx.line(b));
            model.bodies.push(OsimBody {
                name: name.clone(),
                mass_kg,
                mass_center_m,
                inertia_kg_m2: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
            });
            // OpenSim 3.x: the body's joint to its parent.
            if let Some(j) = child(b, "Joint") {
                for e in elements(j) {
                    joints.push(joint(cx, e, Some(&name))?);
                }
            }
        }
        Ok(())
    }

    /// A joint; `owner` is the child body of a 3.x joint (inside its body).
    fn joint(cx: &Cx, j: Node, owner: Option<&str>) -> Result<Read, OsimError> {
        let tag = j.tag_name().name();
        let dofs = match tag {
            "WeldJoint" => 0,
            "PinJoint" => 1,
            "UniversalJoint" => 2,
            "BallJoint" => 3,
            "FreeJoint" => 6,
            "CustomJoint" => usize::MAX,
            _ => {
                return Err(cx.refuse(
                    j,
                    "unknown joint type: armdyn reads WeldJoint, PinJoint, UniversalJoint, BallJoint, FreeJoint and CustomJoint (rotations about constant axes)",
                ));
            }
        };
        let jname = name(cx, j)?;
        let (parent, child_frame) = match owner {
            None => frames4(cx, j)?,
            Some(body) => frames3(cx, j, body)?,
        };
        // Coordinates: 4.x <coordinates>, 3.x <CoordinateSet><objects>.
        let list: Vec<Node> = match (child(j, "coordinates"), child(j, "CoordinateSet")) {
            (Some(c), _) => elements(c).collect(),
            (None, Some(s)) => objects(s).collect(),
            _ => vec![],
        };
        let mut coords = Vec::new();
        for c in &list {
            coords.push(coordinate(cx, *c)?);
        }
        if dofs != usize::MAX && coords.len() != dofs {
            return Err(cx.refuse(
                j,
                format!(
                    "joint {jname} has {} coordinates; a {tag} has {dofs}",
                    coords.len()
                ),
            ));
        }
        let kind = match tag {
            "WeldJoint" => JointKind::Weld,
            "PinJoint" => JointKind::Pin,
            "UniversalJoint" => JointKind::Universal,
            "BallJoint" => JointKind::Ball,
            "FreeJoint" => JointKind::Free,
            _ => JointKind::Custom(Box::new(spatial_transform(cx, j, &jname, &coords)?)),
        };
        // Motion types follow from the joint (OpenSim 4 does the same).
        match &kind {
            JointKind::Free => {
                for c in &mut coords[3..] {
                    c.motion = MotionType::Translational;
                }
            }
            JointKind::Custom(axes) => {
                for (c, node) in coords.iter_mut().zip(&list) {
                    let uses = |r: std::ops::Range<usize>| {
                        axes[r].iter().any(|t| {
                            t.coordinate.as_deref() == Some(c.name.as_str())
                                && !t.function.is_constant()
                        })
                    };
                    match (uses(0..3), uses(3..6)) {
                        (true, true) => {
                            return Err(cx.refuse(
                                *node,
                                format!("coordinate {} both turns and translates joint {jname}: armdyn's coordinates are rotational or translational", c.name),
                            ));
                        }
                        (false, true) => c.motion = MotionType::Translational,
                        _ => c.motion = MotionType::Rotational,
                    }
                }
            }
            _ => {}
        }
        if let Some(r) = child(j, "reverse")
            && boolean(cx, r)?
        {
            return Err(cx.refuse(
                r,
                "a reversed joint (child to parent): armdyn reads joints from parent to child",
            ));
        }
        Ok(Read {
            joint: OsimJoint {
                name: jname,
                kind,
                parent,
                child: child_frame,
                coordinates: coords,
            },
            node_line: (tag.to_string(), cx.line(j)),
        })
    }

    fn coordinate(cx: &Cx, c: Node) -> Result<OsimCoordinate, OsimError> {
        if c.tag_name().name() != "Coordinate" {
            return Err(cx.refuse(
                c,
                "armdyn reads <Coordinate> elements in a joint's coordinates",
            ));
        }
        let range = match child(c, "range") {
            Some(n) => {
                let v = numbers(cx, n, 2)?;
                [v[0], v[1]]
            }
            // OpenSim's default.
            None => [-10.0, 10.0],
        };
        let motion = match child(c, "motion_type").map(text) {
            Some("translational") => MotionType::Translational,
            _ => MotionType::Rotational,
        };
        Ok(OsimCoordinate {
            name: name(cx, c)?,
            motion,
            default_value: child(c, "default_value").map_or(Ok(0.0), |n| number(cx, n))?,
            range,
            clamped: opt_bool(cx, c, "clamped", false)?,
            locked: opt_bool(cx, c, "locked", false)?,
        })
    }

    /// 4.x: the joint's sockets, resolved through its `<frames>`.
    fn frames4(cx: &Cx, j: Node) -> Result<(JointFrame, JointFrame), OsimError> {
        let mut out = Vec::new();
        for tag in ["socket_parent_frame", "socket_child_frame"] {
            let s = child(j, tag).ok_or_else(|| cx.refuse(j, format!("has no <{tag}>")))?;
            out.push(resolve_frame(cx, j, s)?);
        }
        let c = out.pop().expect("two frames");
        Ok((out.pop().expect("two frames"), c))
    }

    /// A body path: `/ground` → `Some(None)`, `/bodyset/<b>` → `Some(Some(b))`.
    fn body_path(path: &str) -> Option<Option<String>> {
        let p = path.trim();
        let p = p.strip_prefix("../").unwrap_or(p);
        if p == "/ground" || p == "ground" || p == "../ground" {
            return Some(None);
        }
        p.strip_prefix("/bodyset/")
            .or_else(|| p.strip_prefix("bodyset/"))
            .filter(|b| !b.is_empty() && !b.contains('/'))
            .map(|b| Some(b.to_string()))
    }

    fn resolve_frame(cx: &Cx, j: Node, socket: Node) -> Result<JointFrame, OsimError> {
        let path = text(socket);
        if let Some(body) = body_path(path) {
            return Ok(JointFrame {
                offset_name: None,
                body,
                translation_m: Vector3::zeros(),
                orientation_xyz_rad: Vector3::zeros(),
            });
        }
        // A frame of the joint's <frames>: its name, or a path ending in it.
        let fname = path.rsplit('/').next().unwrap_or(path);
        let frame = child(j, "frames")
            .into_iter()
            .flat_map(elements)
            .find(|f| f.attribute("name").map(str::trim) == Some(fname))
            .ok_or_else(|| {
                cx.refuse(
                    socket,
                    format!("'{path}' is not ground, a body (/bodyset/<name>) nor a frame in the joint's <frames>"),
                )
            })?;
        if frame.tag_name().name() != "PhysicalOffsetFrame" {
            return Err(cx.refuse(frame, "armdyn reads PhysicalOffsetFrames as joint frames"));
        }
        let sp = child(frame, "socket_parent")
            .ok_or_else(|| cx.refuse(frame, "has no <socket_parent>"))?;
        let body = body_path(text(sp)).ok_or_else(|| {
            cx.refuse(
                sp,
                format!(
                    "'{}': armdyn reads offset frames attached to /ground or /bodyset/<name>",
                    text(sp)
                ),
            )
        })?;
        Ok(JointFrame {
            offset_name: Some(fname.to_string()),
            body,
            translation_m: opt_vec3(cx, frame, "translation")?,
            orientation_xyz_rad: opt_vec3(cx, frame, "orientation")?,
        })
    }

    /// 3.x: `parent_body`, `location_in_parent`, `orientation_in_parent`, `location`,
    /// `orientation`; frames named `<body>_offset` as OpenSim 4 converts them.
    fn frames3(cx: &Cx, j: Node, owner: &str) -> Result<(JointFrame, JointFrame), OsimError> {
        let pb = child(j, "parent_body").ok_or_else(|| cx.refuse(j, "has no <parent_body>"))?;
        let pname = text(pb).to_string();
        let parent = JointFrame {
            offset_name: Some(format!("{pname}_offset")),
            body: (pname != "ground").then_some(pname),
            translation_m: opt_vec3(cx, j, "location_in_parent")?,
            orientation_xyz_rad: opt_vec3(cx, j, "orientation_in_parent")?,
        };
        let child_frame = JointFrame {
            offset_name: Some(format!("{owner}_offset")),
            body: Some(owner.to_string()),
            translation_m: opt_vec3(cx, j, "location")?,
            orientation_xyz_rad: opt_vec3(cx, j, "orientation")?,
        };
        Ok((parent, child_frame))
    }

    fn spatial_transform(
        cx: &Cx,
        j: Node,
        jname: &str,
        coords: &[OsimCoordinate],
    ) -> Result<[TransformAxis; 6], OsimError> {
        const NAMES: [&str; 6] = [
            "rotation1",
            "rotation2",
            "rotation3",
            "translation1",
            "translation2",
            "translation3",
        ];
        let mut axes: [TransformAxis; 6] = std::array::from_fn(|i| TransformAxis {
            axis: Vector3::ith(i % 3, 1.0),
            coordinate: None,
            function: AxisFunction::Constant(0.0),
        });
        let Some(st) = child(j, "SpatialTransform") else {
            return Ok(axes);
        };
        for t in elements(st) {
            if t.tag_name().name() != "TransformAxis" {
                return Err(cx.refuse(
                    t,
                    "armdyn reads TransformAxis elements in a SpatialTransform",
                ));
            }
            let tname = name(cx, t)?;
            let k = NAMES.iter().position(|n| *n == tname).ok_or_else(|| {
                cx.refuse(
                    t,
                    format!(
                        "'{tname}': a SpatialTransform's axes are rotation1..3 and translation1..3"
                    ),
                )
            })?;
            let names: Vec<&str> = child(t, "coordinates")
                .map(|c| text(c).split_whitespace().collect())
                .unwrap_or_default();
            if names.len() > 1 {
                return Err(cx.refuse(
                    t,
                    format!("{tname} of joint {jname} is a function of {} coordinates: armdyn reads one coordinate per transform axis", names.len()),
                ));
            }
            let coordinate = names.first().map(|s| s.to_string());
            if let Some(c) = &coordinate
                && !coords.iter().any(|x| &x.name == c)
            {
                return Err(cx.refuse(
                    t,
                    format!("{tname} of joint {jname} names coordinate {c}, which the joint does not have"),
                ));
            }
            let axis = child(t, "axis").map_or(Ok(Vector3::ith(k % 3, 1.0)), |n| vec3(cx, n))?;
            if axis.norm() < 1e-12 {
                return Err(cx.refuse(t, format!("{tname} of joint {jname} has a zero axis")));
            }
            let function = match function_node(t) {
                Some(f) => function(cx, f)?,
                None if coordinate.is_some() => AxisFunction::Linear {
                    slope: 1.0,
                    intercept: 0.0,
                },
                None => AxisFunction::Constant(0.0),
            };
            if !function.is_constant() && coordinate.is_none() {
                return Err(cx.refuse(
                    t,
                    format!("{tname} of joint {jname} has a LinearFunction but no coordinate"),
                ));
            }
            axes[k] = TransformAxis {
                axis,
                coordinate,
                function,
            };
        }
        Ok(axes)
    }

    /// The function of a TransformAxis or MultiplierFunction: 4.x `<X name="function">`,
    /// 3.x `<function><X>`.
    fn function_node<'a, 'i>(n: Node<'a, 'i>) -> Option<Node<'a, 'i>> {
        for c in elements(n) {
            match c.tag_name().name() {
                "function" => return elements(c).next(),
                "coordinates" | "axis" | "scale" => {}
                _ => return Some(c),
            }
        }
        None
    }

    fn function(cx: &Cx, f: Node) -> Result<AxisFunction, OsimError> {
        match f.tag_name().name() {
            "Constant" => Ok(AxisFunction::Constant(
                child(f, "value").map_or(Ok(0.0), |n| number(cx, n))?,
            )),
            "LinearFunction" => {
                let v = match child(f, "coefficients") {
                    Some(n) => numbers(cx, n, 2)?,
                    None => vec![1.0, 0.0],
                };
                Ok(AxisFunction::Linear {
                    slope: v[0],
                    intercept: v[1],
                })
            }
            "MultiplierFunction" => {
                let scale = child(f, "scale").map_or(Ok(1.0), |n| number(cx, n))?;
                let inner =
                    function_node(f).ok_or_else(|| cx.refuse(f, "has no function to scale"))?;
                Ok(AxisFunction::Multiplier {
                    scale,
                    function: Box::new(function(cx, inner)?),
                })
            }
            _ => Err(cx.refuse(f, FUNCTIONS)),
        }
    }

    fn constraints(cx: &Cx, set: Node, notes: &mut Vec<String>) -> Result<(), OsimError> {
        for c in objects(set) {
            // 4.x `isEnforced` (default true), 3.x `isDisabled` (default false).
            let enforced = match (child(c, "isEnforced"), child(c, "isDisabled")) {
                (Some(n), _) => boolean(cx, n)?,
                (None, Some(n)) => !boolean(cx, n)?,
                _ => true,
            };
            if enforced {
                return Err(cx.refuse(
                    c,
                    format!(
                        "constraint {} is enforced: armdyn's chain has no constraints (its joints are rotations and translations about constant axes, its coordinates independent); disable the constraint or remove it",
                        c.attribute("name").unwrap_or("")
                    ),
                ));
            }
            notes.push(format!(
                "ignored disabled <{}> {} (line {})",
                c.tag_name().name(),
                c.attribute("name").unwrap_or(""),
                cx.line(c)
            ));
        }
        Ok(())
    }

    fn marker(cx: &Cx, k: Node, ground: &str) -> Result<OsimMarker, OsimError> {
        if k.tag_name().name() != "Marker" {
            return Err(cx.refuse(k, "armdyn reads <Marker> elements in a MarkerSet"));
        }
        let body = match (child(k, "socket_parent_frame"), child(k, "body")) {
            (Some(s), _) => {
                let p = text(s);
                if p == format!("/{ground}") {
                    None
                } else {
                    body_path(p).ok_or_else(|| {
                        cx.refuse(
                            s,
                            format!("'{p}': armdyn reads markers on /ground or /bodyset/<name>"),
                        )
                    })?
                }
            }
            (None, Some(b)) => Some(text(b).to_string()).filter(|b| b != ground),
            _ => return Err(cx.refuse(k, "has no <socket_parent_frame>")),
        };
        Ok(OsimMarker {
            name: name(cx, k)?,
            body,
            location_m: opt_vec3(cx, k, "location")?,
        })
    }
}

mod write {
    //! The OpenSim 4 writer (`quick-xml` escapes names and text).
    use super::*;
    use quick_xml::Writer;
    use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};

    /// An indented document being written to memory.
    struct W(Writer<Vec<u8>>);

    impl W {
        fn event(&mut self, e: Event) {
            self.0
                .write_event(e)
                .expect("writing to memory does not fail");
        }

        fn start(&mut self, tag: &str, name: Option<&str>) {
            let mut s = BytesStart::new(tag);
            if let Some(n) = name {
                s.push_attribute(("name", n));
            }
            self.event(Event::Start(s));
        }

        fn end(&mut self, tag: &str) {
            self.event(Event::End(BytesEnd::new(tag)));
        }

        fn leaf(&mut self, tag: &str, text: &str) {
            self.start(tag, None);
            if !text.is_empty() {
                self.event(Event::Text(BytesText::new(text)));
            }
            self.end(tag);
        }

        /// `<tag name="..."><objects>`.
        fn set(&mut self, tag: &str, name: &str) {
            self.start(tag, Some(name));
            self.start("objects", None);
        }

        fn end_set(&mut self, tag: &str) {
            self.end("objects");
            self.end(tag);
        }
    }

    fn v3(v: &Vector3<f64>) -> String {
        format!("{} {} {}", v.x, v.y, v.z)
    }

    fn body_path(ground: &str, b: &Option<String>) -> String {
        match b {
            None => format!("/{ground}"),
            Some(b) => format!("/bodyset/{b}"),
        }
    }

    fn function(w: &mut W, f: &AxisFunction) {
        match f {
            AxisFunction::Constant(v) => {
                w.start("Constant", Some("function"));
                w.leaf("value", &v.to_string());
                w.end("Constant");
            }
            AxisFunction::Linear { slope, intercept } => {
                w.start("LinearFunction", Some("function"));
                w.leaf("coefficients", &format!("{slope} {intercept}"));
                w.end("LinearFunction");
            }
            AxisFunction::Multiplier { scale, function: f } => {
                w.start("MultiplierFunction", Some("function"));
                function(w, f);
                w.leaf("scale", &scale.to_string());
                w.end("MultiplierFunction");
            }
        }
    }

    fn frame(w: &mut W, ground: &str, f: &JointFrame) {
        if let Some(n) = &f.offset_name {
            w.start("PhysicalOffsetFrame", Some(n));
            w.leaf("socket_parent", &body_path(ground, &f.body));
            w.leaf("translation", &v3(&f.translation_m));
            w.leaf("orientation", &v3(&f.orientation_xyz_rad));
            w.end("PhysicalOffsetFrame");
        }
    }

    fn joint(w: &mut W, ground: &str, j: &OsimJoint) {
        let tag = j.kind.element();
        w.start(tag, Some(&j.name));
        for (socket, f) in [
            ("socket_parent_frame", &j.parent),
            ("socket_child_frame", &j.child),
        ] {
            let path = match &f.offset_name {
                Some(n) => n.clone(),
                None => body_path(ground, &f.body),
            };
            w.leaf(socket, &path);
        }
        w.start("coordinates", None);
        for c in &j.coordinates {
            w.start("Coordinate", Some(&c.name));
            w.leaf("default_value", &c.default_value.to_string());
            w.leaf("range", &format!("{} {}", c.range[0], c.range[1]));
            w.leaf("clamped", &c.clamped.to_string());
            w.leaf("locked", &c.locked.to_string());
            w.end("Coordinate");
        }
        w.end("coordinates");
        w.start("frames", None);
        frame(w, ground, &j.parent);
        frame(w, ground, &j.child);
        w.end("frames");
        if let JointKind::Custom(axes) = &j.kind {
            w.start("SpatialTransform", None);
            for (k, t) in axes.iter().enumerate() {
                let kind = if k < 3 { "rotation" } else { "translation" };
                w.start("TransformAxis", Some(&format!("{kind}{}", k % 3 + 1)));
                w.leaf("coordinates", t.coordinate.as_deref().unwrap_or(""));
                w.leaf("axis", &v3(&t.axis));
                function(w, &t.function);
                w.end("TransformAxis");
            }
            w.end("SpatialTransform");
        }
        w.end(tag);
    }

    pub(super) fn model(m: &OsimModel) -> String {
        let mut w = W(Writer::new_with_indent(Vec::new(), '\t', 1));
        w.event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
        let mut s = BytesStart::new("OpenSimDocument");
        s.push_attribute(("Version", "40000"));
        w.event(Event::Start(s));
        w.start("Model", Some(&m.name));
        w.event(Event::Empty({
            let mut g = BytesStart::new("Ground");
            g.push_attribute(("name", m.ground.as_str()));
            g
        }));
        w.leaf("gravity", &v3(&m.gravity_m_s2));
        w.leaf("length_units", "meters");
        w.leaf("force_units", "N");
        w.set("BodySet", "bodyset");
        for b in &m.bodies {
            w.start("Body", Some(&b.name));
            w.leaf("mass", &b.mass_kg.to_string());
            w.leaf("mass_center", &v3(&b.mass_center_m));
            let i = &b.inertia_kg_m2;
            let six = [
                i[(0, 0)],
                i[(1, 1)],
                i[(2, 2)],
                i[(0, 1)],
                i[(0, 2)],
                i[(1, 2)],
            ];
            let six: Vec<String> = six.iter().map(f64::to_string).collect();
            w.leaf("inertia", &six.join(" "));
            w.end("Body");
        }
        w.end_set("BodySet");
        w.set("JointSet", "jointset");
        for j in &m.joints {
            joint(&mut w, &m.ground, j);
        }
        w.end_set("JointSet");
        w.set("MarkerSet", "markerset");
        for k in &m.markers {
            w.start("Marker", Some(&k.name));
            w.leaf("socket_parent_frame", &body_path(&m.ground, &k.body));
            w.leaf("location", &v3(&k.location_m));
            w.leaf("fixed", "false");
            w.end("Marker");
        }
        w.end_set("MarkerSet");
        w.end("Model");
        w.end("OpenSimDocument");
        let mut s = String::from_utf8(w.0.into_inner()).expect("the writer writes UTF-8");
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ball_coordinates_invert_ball_rotation() {
        for a in [
            [0.3, -0.7, 1.2],
            [-2.0, 1.4, -3.0],
            [0.0, 0.0, 0.0],
            [1.0, -1.5, 0.2],
        ] {
            let r = ball_rotation(a);
            let b = ball_coordinates(&r);
            for k in 0..3 {
                assert_relative_eq!(a[k], b[k], epsilon = 1e-12);
            }
        }
        // Body-fixed: Rx(a) first, then about the new Y, then the new Z.
        let r = ball_rotation([std::f64::consts::FRAC_PI_2, 0.0, 0.0])
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.4);
        assert_relative_eq!(
            ball_rotation([std::f64::consts::FRAC_PI_2, 0.4, 0.0]),
            r,
            epsilon = 1e-15
        );
    }

    #[test]
    fn multiplier_of_linear_is_linear() {
        let f = AxisFunction::Multiplier {
            scale: 2.0,
            function: Box::new(AxisFunction::Linear {
                slope: 0.5,
                intercept: 0.1,
            }),
        };
        assert_eq!(f.linear(), (1.0, 0.2));
        assert!(!f.is_constant());
    }
}
