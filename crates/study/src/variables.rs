//! The curves a study compares: every joint angle and every net load component of one arm,
//! plus the absolute values of the anatomical load components (|F|, as the original figures
//! plotted; compared with `curves = "magnitude"`, [`Curves`]).
//!
//! Names follow docs/conventions.md's column names without the side prefix (a study may compare a left affected arm with
//! a right healthy one; the arm is chosen per subject): `{joint}_{quantity}_{component}_{unit}`,
//! e.g. `shoulder_angle_fe_deg`, `shoulder_force_fe_N`, and `shoulder_force_fe_abs_N` for
//! `|F_fe|`.

use armdyn::analyze::ArmResult;
use armdyn::kinematics::angles::{JointAngles, component_names};
use armdyn::model::Joint;

/// What a variable measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// A joint angle, degrees.
    Angle,
    /// A net joint force, N.
    Force,
    /// A net joint moment, N·m.
    Moment,
}

impl Quantity {
    /// `angle`, `force` or `moment`.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Angle => "angle",
            Quantity::Force => "force",
            Quantity::Moment => "moment",
        }
    }
    /// `deg`, `N` or `Nm`.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Angle => "deg",
            Quantity::Force => "N",
            Quantity::Moment => "Nm",
        }
    }
}

/// One compared curve.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variable {
    /// Column-style name, e.g. `shoulder_force_fe_abs_N`.
    pub name: String,
    /// The joint.
    pub joint: Joint,
    /// The quantity.
    pub quantity: Quantity,
    /// `fe`, `aa`, `rot` (anatomical) or `x`, `y`, `z` (lab).
    pub component: &'static str,
    /// Absolute value of the component.
    pub abs: bool,
}

impl Variable {
    fn new(joint: Joint, quantity: Quantity, component: &'static str, abs: bool) -> Self {
        let name = format!(
            "{}_{}_{component}{}_{}",
            joint.name(),
            quantity.name(),
            if abs { "_abs" } else { "" },
            quantity.unit()
        );
        Variable {
            name,
            joint,
            quantity,
            component,
            abs,
        }
    }

    /// A label for plots and tables, e.g. `shoulder |F_fe| (N)`.
    pub fn label(&self) -> String {
        let sym = match self.quantity {
            Quantity::Angle => "angle",
            Quantity::Force => "F",
            Quantity::Moment => "M",
        };
        let unit = match self.quantity {
            Quantity::Angle => "deg",
            Quantity::Force => "N",
            Quantity::Moment => "N·m",
        };
        let joint = self.joint.name();
        match (self.quantity, self.abs) {
            (Quantity::Angle, _) => format!("{joint} {} angle ({unit})", self.component),
            (_, true) => format!("{joint} |{sym}_{}| ({unit})", self.component),
            (_, false) => format!("{joint} {sym}_{} ({unit})", self.component),
        }
    }

    /// The name of the positive direction of this component, after docs/conventions.md §2
    /// and docs/conventions.md §3.1 (right arm, and the mirrored left arm): ISB's right-handed Z-X-Y angles
    /// are positive for flexion, adduction (ulnar deviation at the wrist) and internal
    /// rotation (pronation at the elbow). Loads are those of the distal chain on the proximal
    /// segment (§5), so a moment is named by its axis, not by a motion: forces are positive
    /// along, moments about, the segment axes Z lateral, X anterior, Y proximal. `None` where
    /// no anatomical name applies (the sternoclavicular angles, whose sequence is not Z-X-Y).
    pub fn positive(&self) -> Option<&'static str> {
        let turn = || match (self.joint, self.component) {
            (Joint::Sternoclavicular, _) => None,
            (_, "fe") => Some("flexion"),
            (Joint::Wrist, "aa") => Some("ulnar deviation"),
            (_, "aa") => Some("adduction"),
            (Joint::Elbow, "rot") => Some("pronation"),
            (_, "rot") => Some("internal"),
            _ => None,
        };
        match (self.quantity, self.component) {
            (_, "x") => Some("lab X"),
            (_, "y") => Some("lab Y"),
            (_, "z") => Some("lab Z"),
            (Quantity::Angle, _) => turn(),
            (Quantity::Force, "fe") => Some("along lateral Z"),
            (Quantity::Force, "aa") => Some("along anterior X"),
            (Quantity::Force, _) => Some("along proximal Y"),
            (Quantity::Moment, "fe") => Some("about lateral Z"),
            (Quantity::Moment, "aa") => Some("about anterior X"),
            (Quantity::Moment, _) => Some("about proximal Y"),
        }
    }

    /// The axis description of a plot, with the sign of the axis: `aa angle (deg),
    /// + adduction`, `M_fe (N·m), + about lateral Z`; an absolute value says it is a magnitude
    /// (`|F_fe| (N), magnitude`).
    pub fn axis_label(&self) -> String {
        let unit = match self.quantity {
            Quantity::Angle => "deg",
            Quantity::Force => "N",
            Quantity::Moment => "N·m",
        };
        let sym = match self.quantity {
            Quantity::Angle => format!("{} angle", self.component),
            Quantity::Force => format!("F_{}", self.component),
            Quantity::Moment => format!("M_{}", self.component),
        };
        if self.abs {
            return format!("|{sym}| ({unit}), magnitude");
        }
        match self.positive() {
            Some(p) => format!("{sym} ({unit}), + {p}"),
            None => format!("{sym} ({unit})"),
        }
    }

    /// A plot caption: the joint and what the component is (`shoulder ab/adduction angle`,
    /// `shoulder |F| along the flexion/extension axis`).
    pub fn caption(&self) -> String {
        let what = match self.component {
            "fe" => "flexion/extension",
            "aa" => "ab/adduction",
            "rot" => "axial rotation",
            "x" => "lab X",
            "y" => "lab Y",
            _ => "lab Z",
        };
        let joint = self.joint.name();
        let sym = if self.quantity == Quantity::Force {
            "F"
        } else {
            "M"
        };
        match (self.quantity, self.abs) {
            (Quantity::Angle, _) => format!("{joint} {what} angle"),
            (_, true) => format!("{joint} |{sym}| on the {what} axis"),
            (_, false) => format!("{joint} {sym} on the {what} axis"),
        }
    }

    /// The variable's value at every frame of a trial for one arm (`None` when the arm has no
    /// such joint, e.g. no hand markers for the wrist angles).
    pub fn series(&self, arm: &ArmResult) -> Option<Vec<f64>> {
        match self.quantity {
            Quantity::Angle => {
                let a: &JointAngles = match self.joint {
                    Joint::Sternoclavicular => arm.sc.as_ref()?,
                    Joint::Shoulder => arm.shoulder.as_ref()?,
                    Joint::Elbow => &arm.elbow,
                    Joint::Wrist => arm.wrist.as_ref()?,
                };
                let i = component_names(a.sequence)
                    .iter()
                    .position(|n| *n == self.component)?;
                Some(a.angles.iter().map(|v| v[i].to_degrees()).collect())
            }
            Quantity::Force | Quantity::Moment => {
                let j = arm.loads.joint(self.joint)?;
                let (lab, anat) = if self.quantity == Quantity::Force {
                    (&j.lab.force, &j.anatomical.force)
                } else {
                    (&j.lab.moment, &j.anatomical.moment)
                };
                let f = |v: f64| if self.abs { v.abs() } else { v };
                let lab_axis = |i: usize| Some(lab.iter().map(|v| f(v[i])).collect());
                match self.component {
                    "x" => lab_axis(0),
                    "y" => lab_axis(1),
                    "z" => lab_axis(2),
                    "fe" => Some(anat.iter().map(|v| f(v.fe)).collect()),
                    "aa" => Some(anat.iter().map(|v| f(v.aa)).collect()),
                    _ => Some(anat.iter().map(|v| f(v.rot)).collect()),
                }
            }
        }
    }
}

/// Every variable of a study, in output order: angles (sc, shoulder, elbow, wrist × fe aa rot),
/// loads (shoulder, elbow, wrist × force, moment × x y z fe aa rot), then the absolute
/// anatomical loads.
pub fn all_variables() -> Vec<Variable> {
    let mut v = Vec::new();
    for joint in [
        Joint::Sternoclavicular,
        Joint::Shoulder,
        Joint::Elbow,
        Joint::Wrist,
    ] {
        for c in ["fe", "aa", "rot"] {
            v.push(Variable::new(joint, Quantity::Angle, c, false));
        }
    }
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        for q in [Quantity::Force, Quantity::Moment] {
            for c in ["x", "y", "z", "fe", "aa", "rot"] {
                v.push(Variable::new(joint, q, c, false));
            }
        }
    }
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        for q in [Quantity::Force, Quantity::Moment] {
            for c in ["fe", "aa", "rot"] {
                v.push(Variable::new(joint, q, c, true));
            }
        }
    }
    v
}

/// What the group figures and tests compare (`curves` in the study file): the signed
/// components (the default: the direction of a load is part of the finding, and |·| makes
/// cusps at zero crossings and biases Monte Carlo means away from zero), or their magnitudes
/// |F|, |M| as the original figures plotted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Curves {
    /// The signed components, positive in the sense [`Variable::positive`] names.
    #[default]
    Signed,
    /// The loads' magnitudes |F_fe| …; the angles stay signed.
    Magnitude,
}

impl Curves {
    /// `signed` or `magnitude`.
    pub fn name(self) -> &'static str {
        match self {
            Curves::Signed => "signed",
            Curves::Magnitude => "magnitude",
        }
    }

    /// The variables tested with SPM: the shoulder angles (always signed), then the shoulder
    /// force and moment along the anatomical axes, signed or as magnitudes.
    pub fn spm_variables(self) -> [&'static str; 9] {
        match self {
            Curves::Signed => SPM_VARIABLES_SIGNED,
            Curves::Magnitude => SPM_VARIABLES,
        }
    }

    /// The compared shoulder force components (fe, aa, rot).
    pub fn forces(self) -> [&'static str; 3] {
        let s = self.spm_variables();
        [s[3], s[4], s[5]]
    }

    /// The compared shoulder moment components (fe, aa, rot).
    pub fn moments(self) -> [&'static str; 3] {
        let s = self.spm_variables();
        [s[6], s[7], s[8]]
    }
}

/// The variables tested with SPM with `curves = "magnitude"`: the shoulder angles, and the
/// absolute shoulder force and moment along the anatomical axes.
pub const SPM_VARIABLES: [&str; 9] = [
    "shoulder_angle_fe_deg",
    "shoulder_angle_aa_deg",
    "shoulder_angle_rot_deg",
    "shoulder_force_fe_abs_N",
    "shoulder_force_aa_abs_N",
    "shoulder_force_rot_abs_N",
    "shoulder_moment_fe_abs_Nm",
    "shoulder_moment_aa_abs_Nm",
    "shoulder_moment_rot_abs_Nm",
];

/// The variables tested with SPM by default (`curves = "signed"`): the shoulder angles and
/// the signed shoulder force and moment along the anatomical axes.
pub const SPM_VARIABLES_SIGNED: [&str; 9] = [
    "shoulder_angle_fe_deg",
    "shoulder_angle_aa_deg",
    "shoulder_angle_rot_deg",
    "shoulder_force_fe_N",
    "shoulder_force_aa_N",
    "shoulder_force_rot_N",
    "shoulder_moment_fe_Nm",
    "shoulder_moment_aa_Nm",
    "shoulder_moment_rot_Nm",
];

/// The variable the repetitions are detected in.
pub const CYCLE_VARIABLE: &str = "shoulder_angle_fe_deg";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_follow_the_spec() {
        let v = all_variables();
        assert_eq!(v.len(), 12 + 36 + 18);
        let mut names: Vec<&str> = v.iter().map(|x| x.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), v.len());
        for n in SPM_VARIABLES
            .iter()
            .chain(&SPM_VARIABLES_SIGNED)
            .chain([&CYCLE_VARIABLE])
        {
            assert!(names.contains(n), "{n}");
        }
        assert!(names.contains(&"elbow_moment_x_Nm"));
        assert!(names.contains(&"sc_angle_rot_deg"));
        let f = v
            .iter()
            .find(|x| x.name == "shoulder_force_fe_abs_N")
            .unwrap();
        assert_eq!(f.label(), "shoulder |F_fe| (N)");
        assert_eq!(f.axis_label(), "|F_fe| (N), magnitude");
        let by = |n: &str| v.iter().find(|x| x.name == n).unwrap();
        assert_eq!(
            by("shoulder_angle_aa_deg").axis_label(),
            "aa angle (deg), + adduction"
        );
        assert_eq!(
            by("shoulder_angle_rot_deg").axis_label(),
            "rot angle (deg), + internal"
        );
        assert_eq!(
            by("shoulder_angle_fe_deg").axis_label(),
            "fe angle (deg), + flexion"
        );
        assert_eq!(by("elbow_angle_rot_deg").positive(), Some("pronation"));
        assert_eq!(by("wrist_angle_aa_deg").positive(), Some("ulnar deviation"));
        assert_eq!(
            by("shoulder_force_fe_N").axis_label(),
            "F_fe (N), + along lateral Z"
        );
        assert_eq!(
            by("shoulder_moment_aa_Nm").axis_label(),
            "M_aa (N·m), + about anterior X"
        );
        assert_eq!(by("sc_angle_fe_deg").positive(), None);
        assert_eq!(
            by("shoulder_force_aa_abs_N").caption(),
            "shoulder |F| on the ab/adduction axis"
        );
    }
}
