//! The body model: sides, joints, segments and the per-trial data they carry (docs/conventions.md §3).
//!
//! Per-frame quantities are stored structure-of-arrays: one contiguous `Vec` per quantity over
//! the frames of a trial, so that the inverse-dynamics loop streams through memory and nothing
//! is allocated per frame.

use nalgebra::{Matrix3, Vector3};

pub use crate::vocabulary::Side;

pub mod chain;

/// The joints at which armdyn reports angles and loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Joint {
    /// Sternoclavicular joint (thorax–clavicle); angles only.
    Sternoclavicular,
    /// Humerothoracic joint (thorax–upper arm).
    Shoulder,
    /// Elbow (upper arm–forearm).
    Elbow,
    /// Wrist (forearm–hand).
    Wrist,
}

impl Joint {
    /// The name used in column headers: `sc`, `shoulder`, `elbow`, `wrist`.
    pub fn name(self) -> &'static str {
        match self {
            Joint::Sternoclavicular => "sc",
            Joint::Shoulder => "shoulder",
            Joint::Elbow => "elbow",
            Joint::Wrist => "wrist",
        }
    }

    /// The joints whose net loads are computed, distal first (the order of the recursion).
    pub const LOADED: [Joint; 3] = [Joint::Wrist, Joint::Elbow, Joint::Shoulder];
}

/// Inertial parameters of one rigid segment, in its anatomical frame (docs/conventions.md §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialParameters {
    /// Mass in kg.
    pub mass_kg: f64,
    /// Centre of mass from the proximal joint centre, anatomical frame, m.
    pub com_m: Vector3<f64>,
    /// Inertia tensor about the centre of mass, anatomical frame, kg·m².
    pub inertia_kgm2: Matrix3<f64>,
}

impl InertialParameters {
    /// A segment with no mass (for closed-form tests and massless chains).
    pub fn massless() -> Self {
        InertialParameters {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
            inertia_kgm2: Matrix3::zeros(),
        }
    }
}

/// The three loaded segments of one arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmParameters {
    /// Upper arm (humerus).
    pub upper_arm: InertialParameters,
    /// Forearm.
    pub forearm: InertialParameters,
    /// Hand.
    pub hand: InertialParameters,
}

/// Kinematics of one rigid segment over a trial (structure of arrays, lab frame, SI).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SegmentKinematics {
    /// Origin of the anatomical frame (the proximal joint centre), m.
    pub origin: Vec<Vector3<f64>>,
    /// Orientation: anatomical frame → lab.
    pub rotation: Vec<Matrix3<f64>>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec<Vector3<f64>>,
    /// Angular acceleration, rad/s².
    pub angular_acceleration: Vec<Vector3<f64>>,
    /// Acceleration of the centre of mass, m/s².
    pub com_acceleration: Vec<Vector3<f64>>,
}

impl SegmentKinematics {
    /// Empty arrays with room for `frames` frames.
    pub fn with_capacity(frames: usize) -> Self {
        SegmentKinematics {
            origin: Vec::with_capacity(frames),
            rotation: Vec::with_capacity(frames),
            angular_velocity: Vec::with_capacity(frames),
            angular_acceleration: Vec::with_capacity(frames),
            com_acceleration: Vec::with_capacity(frames),
        }
    }

    /// Number of frames, or `None` when the arrays disagree in length.
    pub fn frames(&self) -> Option<usize> {
        let n = self.origin.len();
        [
            self.rotation.len(),
            self.angular_velocity.len(),
            self.angular_acceleration.len(),
            self.com_acceleration.len(),
        ]
        .iter()
        .all(|&m| m == n)
        .then_some(n)
    }
}

/// Kinematics of the three loaded segments of one arm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ArmKinematics {
    /// Upper arm.
    pub upper_arm: SegmentKinematics,
    /// Forearm.
    pub forearm: SegmentKinematics,
    /// Hand.
    pub hand: SegmentKinematics,
}

/// The fixed reflection of a left arm's data through the static trial's thorax sagittal plane
/// (docs/conventions.md §2): `p' = p − 2((p − point)·n) n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirror {
    /// A point of the plane (IJ), m.
    pub point: Vector3<f64>,
    /// The plane's unit normal (the thorax's lateral axis).
    pub normal: Vector3<f64>,
}

impl Mirror {
    /// Reflects a position.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p - 2.0 * (p - self.point).dot(&self.normal) * self.normal
    }

    /// Reflects a polar vector (force, velocity, gravity).
    pub fn polar(&self, v: &Vector3<f64>) -> Vector3<f64> {
        v - 2.0 * v.dot(&self.normal) * self.normal
    }

    /// Reflects an axial vector (moment, angular velocity): the reflected polar vector negated.
    pub fn axial(&self, v: &Vector3<f64>) -> Vector3<f64> {
        -self.polar(v)
    }
}

/// External wrench on the hand over a trial, lab frame: the force on the hand, the moment on
/// the hand about `point`, and the point itself.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExternalWrench {
    /// Force on the hand, N.
    pub force: Vec<Vector3<f64>>,
    /// Moment on the hand about `point`, N·m.
    pub moment: Vec<Vector3<f64>>,
    /// Point of application (the reduction point of `moment`), m.
    pub point: Vec<Vector3<f64>>,
}

impl ExternalWrench {
    /// No external load over `frames` frames (the point is irrelevant and set to the origin).
    pub fn none(frames: usize) -> Self {
        ExternalWrench {
            force: vec![Vector3::zeros(); frames],
            moment: vec![Vector3::zeros(); frames],
            point: vec![Vector3::zeros(); frames],
        }
    }
}

/// A joint's load over a trial in the lab's axes: what the distal chain exerts on the proximal
/// segment (docs/conventions.md §5), in the **physical lab** (a left arm's as recorded, never
/// its mirrored right-equivalent: [`crate::dynamics::ArmSpaceLoads::into_lab`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabLoads {
    /// Force, lab axes, N.
    pub force: Vec<Vector3<f64>>,
    /// Moment about the joint centre, lab axes, N·m.
    pub moment: Vec<Vector3<f64>>,
}

/// A joint's load over a trial in anatomical axes, ordered `[fe, aa, rot]` (Z, X, Y): the
/// distal segment's, or those [`ArmLoads::axes`] names; a left arm's are its right-equivalent
/// arm's (ISB signs on both sides, docs/conventions.md §2).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnatomicalLoads {
    /// Force components, N.
    pub force: Vec<Anatomical>,
    /// Moment components about the joint centre, N·m.
    pub moment: Vec<Anatomical>,
}

/// Net loads at one joint over a trial.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointLoads {
    /// In the lab's axes (physical lab).
    pub lab: LabLoads,
    /// In anatomical axes.
    pub anatomical: AnatomicalLoads,
    /// Net joint power, W: `P = −M·(ω_distal − ω_proximal)`, the power of the load the
    /// proximal side exerts on the distal segment (positive when it generates energy). Empty
    /// unless `[processing] power` asks for it ([`crate::dynamics::joint_power`]).
    pub power_w: Vec<f64>,
}

impl JointLoads {
    /// Zero-filled arrays for `frames` frames.
    pub fn zeros(frames: usize) -> Self {
        JointLoads {
            lab: LabLoads {
                force: vec![Vector3::zeros(); frames],
                moment: vec![Vector3::zeros(); frames],
            },
            anatomical: AnatomicalLoads {
                force: vec![Anatomical::default(); frames],
                moment: vec![Anatomical::default(); frames],
            },
            power_w: Vec::new(),
        }
    }
}

/// Net loads at wrist, elbow and shoulder of one arm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ArmLoads {
    /// Wrist (forearm–hand).
    pub wrist: JointLoads,
    /// Elbow (upper arm–forearm).
    pub elbow: JointLoads,
    /// Shoulder (thorax–upper arm).
    pub shoulder: JointLoads,
    /// The axes of the anatomical components ([`JointLoads::anatomical`]):
    /// the dynamics computes them in the distal segment's axes; the load-axes stage may
    /// re-express them.
    pub axes: crate::vocabulary::LoadAxes,
    /// The body weight and height the loads are also written normalised by (`None`: not
    /// written).
    pub normalise: Option<BodyScale>,
}

/// The scales of normalised loads (Visual3D's and OpenCap's `%BW` and `%BW·height`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyScale {
    /// Body weight `m·|g|`, N.
    pub weight_n: f64,
    /// Stature, m.
    pub height_m: f64,
}

impl BodyScale {
    /// The scale of a subject of `mass_kg` and `height_m` under `gravity` (lab, m/s²).
    pub fn new(mass_kg: f64, height_m: f64, gravity: &[f64; 3]) -> Self {
        BodyScale {
            weight_n: mass_kg * Vector3::from(*gravity).norm(),
            height_m,
        }
    }

    /// A force in % of body weight: `100·F/(m·g)`.
    #[inline]
    pub fn force_pct_bw(&self, force_n: f64) -> f64 {
        100.0 * force_n / self.weight_n
    }

    /// A moment in % of body weight × height: `100·M/(m·g·h)`.
    #[inline]
    pub fn moment_pct_bwh(&self, moment_nm: f64) -> f64 {
        100.0 * moment_nm / (self.weight_n * self.height_m)
    }
}

impl ArmLoads {
    /// The loads at one joint (`None` for the sternoclavicular joint, which carries none here).
    pub fn joint(&self, joint: Joint) -> Option<&JointLoads> {
        match joint {
            Joint::Wrist => Some(&self.wrist),
            Joint::Elbow => Some(&self.elbow),
            Joint::Shoulder => Some(&self.shoulder),
            Joint::Sternoclavicular => None,
        }
    }
}

/// A vector's components on a joint's anatomical axes (docs/conventions.md §2): `fe` flexion/extension
/// (about the segment's Z axis), `aa` ab/adduction (X), `rot` axial rotation (Y) — named, so
/// that no `x` silently means flexion. Which segment's (or joint's) axes they are is said by
/// [`ArmLoads::axes`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Anatomical {
    /// Flexion/extension component.
    pub fe: f64,
    /// Ab/adduction component.
    pub aa: f64,
    /// Axial-rotation component.
    pub rot: f64,
}

impl Anatomical {
    /// All components missing.
    pub const NAN: Anatomical = Anatomical {
        fe: f64::NAN,
        aa: f64::NAN,
        rot: f64::NAN,
    };

    /// From a vector in the segment's own axes (x, y, z): `fe = z`, `aa = x`, `rot = y`.
    #[inline]
    pub fn from_segment_axes(local: &Vector3<f64>) -> Self {
        Anatomical {
            fe: local.z,
            aa: local.x,
            rot: local.y,
        }
    }

    /// Back to the segment's own axes (x, y, z).
    #[inline]
    pub fn to_segment_axes(&self) -> Vector3<f64> {
        Vector3::new(self.aa, self.rot, self.fe)
    }

    /// `[fe, aa, rot]`, the order of the table columns.
    #[inline]
    pub fn to_array(&self) -> [f64; 3] {
        [self.fe, self.aa, self.rot]
    }

    /// The magnitude (the components of an orthonormal basis).
    pub fn norm(&self) -> f64 {
        (self.fe * self.fe + self.aa * self.aa + self.rot * self.rot).sqrt()
    }
}

impl std::ops::Sub for Anatomical {
    type Output = Anatomical;
    fn sub(self, o: Anatomical) -> Anatomical {
        Anatomical {
            fe: self.fe - o.fe,
            aa: self.aa - o.aa,
            rot: self.rot - o.rot,
        }
    }
}

impl std::ops::Index<usize> for Anatomical {
    type Output = f64;
    /// `0` = fe, `1` = aa, `2` = rot (the column order).
    fn index(&self, i: usize) -> &f64 {
        match i {
            0 => &self.fe,
            1 => &self.aa,
            2 => &self.rot,
            _ => panic!("anatomical component {i} (0 = fe, 1 = aa, 2 = rot)"),
        }
    }
}

/// The components of lab vector `v` on the anatomical axes of a segment whose orientation
/// (anatomical → lab) is `rotation`.
#[inline]
pub fn anatomical_components(rotation: &Matrix3<f64>, v: &Vector3<f64>) -> Anatomical {
    Anatomical::from_segment_axes(&rotation.tr_mul(v))
}
