//! Body segment parameters (BSP) of the upper extremity: mass, centre of mass (COM) and
//! inertia tensor of the upper arm, forearm, hand and thorax, per subject.
//!
//! # Frames and conventions
//! Every result is expressed in the **ISB anatomical segment frame** of docs/conventions.md §2: origin at the
//! segment's proximal joint centre (GH for the upper arm, EJC for the forearm, WJC for the
//! hand, IJ for the thorax), **Y** along the long axis pointing proximally (so a limb's COM is at
//! about `(0, −d, 0)`), **X** anterior, **Z** to the right (lateral, after mirroring a left arm).
//! `com_m` is the COM position from the proximal joint centre; `inertia_kgm2` is the tensor about
//! the COM with the usual off-diagonal entries `−∫xy dm` (docs/conventions.md §9).
//!
//! Right-side values are returned; a left arm uses them in its mirrored (right-equivalent) frame.
//!
//! ## Which radius of gyration goes about which axis
//! de Leva (1996) and Zatsiorsky give three principal radii per segment, called "sagittal",
//! "transverse" and "longitudinal". This crate maps them as
//!
//! | de Leva column | Zatsiorsky–Seluyanov (1983) regression | ISB axis |
//! |---|---|---|
//! | sagittal     | moment about the antero-posterior axis | **X** (abduction/adduction axis `aa`) |
//! | transverse   | moment about the medio-lateral axis    | **Z** (flexion/extension axis `fe`) |
//! | longitudinal | moment about the long axis             | **Y** (axial rotation `rot`) |
//!
//! i.e. "sagittal" is read as *about the sagittal (antero-posterior) axis*, **not** as
//! "rotation in the sagittal plane". The evidence, all checked in the tests:
//! 1. de Leva's Table 4 was computed from Zatsiorsky's mean subject (73 kg, 1.741 m), and the
//!    Zatsiorsky–Seluyanov regression for the antero-posterior axis, evaluated there (with the
//!    regression's own mass and de Leva's lengths), reproduces de Leva's *sagittal* radius
//!    (upper arm 0.284 vs 0.285, forearm 0.276 vs 0.276, hand 0.625 vs 0.628, upper trunk
//!    0.713 vs 0.716) and the medio-lateral one his *transverse* radius (0.268 vs 0.269,
//!    0.266 vs 0.265, 0.511 vs 0.513, 0.456 vs 0.454): moments within 1 %. Swapped, the
//!    moments are 8–150 % off.
//! 2. Shape: the chest is wider than deep, so its moment about the antero-posterior axis
//!    (lateral bending) must be the larger; de Leva's upper-trunk "sagittal" radius is the larger
//!    (71.6 % vs 45.4 %); the head is deeper than wide and its "sagittal" radius is the smaller.
//! 3. R. Gurchiek's de Leva lookup (`deleva.m`, 2018) reaches the same reading.
//!
//! For the limb segments the two transverse radii differ by ≤ 6 %, so the choice moves the
//! flexion-axis moment by ≤ 12 %.
//!
//! # Tables ([`Table`])
//! * **`de-leva`** (default) — de Leva P. (1996) Adjustments to Zatsiorsky–Seluyanov's segment
//!   inertia parameters. *J Biomech* 29(9):1223–1230, Table 4 (male, female). Mass = fraction ×
//!   body mass; COM = fraction × the subject's own segment length from the proximal endpoint;
//!   principal moments = m·(r·L)². Endpoints: upper arm SJC→EJC, forearm EJC→WJC, hand WJC→MET3,
//!   thorax = de Leva's "upper trunk" SUPR→XYPH (IJ→PX).
//!   *Hand*: de Leva's hand runs to MET3 (the 3rd metacarpal head); the model's hand frame runs
//!   to mid(MH2, MH5). MH3 lies between MH2 and MH5 and a few mm distal to their midpoint, so the
//!   measured WJC→mid(MH2, MH5) distance is used **as** de Leva's hand length, unchanged; the COM
//!   is put on the frame's −Y axis at 79.0 % (male) / 74.7 % (female) of it. This may place the
//!   hand COM a few mm too proximal and under-estimate the hand moments by a few per cent.
//! * **`zatsiorsky-seluyanov`** — Zatsiorsky V., Seluyanov V. (1983) The mass and inertia
//!   characteristics of the main segments of the human body. *Biomechanics VIII-B*,
//!   pp. 1152–1159 (also Zatsiorsky 2002, *Kinetics of Human Motion*, ch. 4): multiple linear
//!   regressions `y = B0 + B1·M + B2·H` (M in kg, H in cm) for the segment mass (kg) and the three
//!   principal moments (kg·cm²), from 100 adult men. The COM regressions of that paper give
//!   a distance from bony landmarks (acromion, radiale, stylion), not from joint centres, so the
//!   COM is placed at de Leva's joint-centre fraction of the subject's segment length instead.
//!   Results outside the adult sample — e.g. a negative moment of inertia for a child
//!   (upper arm, antero-posterior axis: −45.6 kg·cm² at 20 kg, 1.15 m) — are refused with
//!   [`BspError::OutsideSample`]. The regressions are from men; a female subject gets them with a
//!   warning.
//! * **`zatsiorsky-seluyanov-scaled`** — adult reference values scaled to the subject:
//!   m = m_ref·M/M_ref, COM = c·L, I = I_ref·(m/m_ref)·(L/L_ref)². Reference subject: de Leva's
//!   mean subject (male 73.0 kg, 1.741 m, upper arm 281.7 mm, forearm 268.9 mm, hand 86.2 mm,
//!   upper trunk 170.7 mm; female 61.9 kg, 1.735 m, 275.1, 264.3, 78.0, 142.5 mm). For a male,
//!   m_ref and I_ref are the Zatsiorsky–Seluyanov regressions evaluated at that subject; for a
//!   female (the 1983 regressions are male-only) they are de Leva's female values, so for females
//!   this table equals `de-leva`. It never goes negative, which makes it the adult-regression
//!   answer for children.
//! * **`dumas-2007`** — Dumas R., Chèze L., Verriest J.-P. (2007) Adjustments to McConville et al.
//!   and Young et al. body segment inertial parameters. *J Biomech* 40(3):543–553, Table 2, with
//!   products of inertia. Dumas' segment coordinate systems are the ISB ones used here (origin at
//!   the proximal joint centre, Y from the distal to the proximal joint centre, X anterior, Z to
//!   the right; arm GH→EJC, forearm EJC→WJC, hand WJC→mid(MH2, MH5) — the model's hand frame
//!   exactly), so no axis conversion is needed. Tensor = m·L²·(r²ᵢⱼ) with each off-diagonal entry
//!   `+(r·L)²·m`, or `−(r·L)²·m` where the paper prints "i" (the CSV's `j` suffix: an imaginary
//!   radius), taken as the tensor entries (`−∫xy dm`). Thorax: Dumas' "AltThorax" (origin
//!   suprasternale = IJ, length IJ → C7/T1 joint centre); that length is estimated from the
//!   model's IJ→PX thorax length by the ratio of the two tables' mean lengths, with a warning.
//!   Sign evidence: with the printed values taken as tensor entries every arm tensor is a valid
//!   rigid-body inertia; with the opposite reading (printed values = +∫xy dm) the female hand
//!   violates the triangle inequality by 5 %. The published *female thorax* (r_xy 0.22 with
//!   r_xx 0.29, r_yy 0.27) violates it under either reading; for it the products are dropped
//!   (principal radii kept) and a warning is returned — the thorax does not enter the arm loads.
//! * **`dempster`** — Dempster W.T. (1955) *Space requirements of the seated operator*, WADC
//!   Technical Report 55-159, as tabulated by Winter D.A. (2009) *Biomechanics and Motor Control
//!   of Human Movement*, 4th ed., Wiley, Table 4.1 (upper arm: glenohumeral axis → elbow axis,
//!   0.028 of body mass, COM at 0.436 from proximal, radius of gyration about the COM 0.322;
//!   forearm: elbow axis → ulnar styloid, 0.016, 0.430, 0.303; hand: wrist axis → knuckle II of
//!   the middle finger, 0.006, 0.506, 0.297). Moments about the transverse axes X and Z
//!   m·(r·L)²; Dempster's data are planar and give no moment about the long axis, which is
//!   taken as a slender rod's ([`DEMPSTER_AXIAL_FRACTION`] of the transverse one; Plug-in Gait
//!   sets it to 0). *Hand*: Dempster's hand runs to knuckle II, 1.5 × the model's hand length
//!   (wrist centre → metacarpal heads), the proportion Plug-in Gait uses (its hand is
//!   2 × WJC→HO, knuckle II at 0.75 of it); `length_m` of the hand is that Dempster length.
//!   *Thorax*: Winter's Dempster thorax (C7-T1 → T12-L1, 0.216) has no radius of gyration and
//!   is not the model's IJ → PX segment; de Leva's upper trunk is used (the thorax does not
//!   enter the arm's loads).
//! * **`dempster-plug-in-gait`** — the same rows as Vicon's Plug-in Gait applies them (pyCGM2
//!   4.2's port: `pyCGM2/Model/bodySegmentParameters.py`, `Bsp.TABLE`): the radius of gyration
//!   is Winter's radius about the **proximal end** (0.542, 0.526, 0.587), taken about the COM;
//!   everything else as `dempster`. With it armdyn reproduces the kinetics Nexus writes into a
//!   C3D (docs/conventions.md §2.2, `crates/armdyn/tests/it/plug_in_gait.rs`); it over-estimates the transverse
//!   moments of inertia about the COM by (0.542/0.322)² ≈ 2.8 (upper arm), 3.0 (forearm),
//!   3.9 (hand), so use it to compare with Nexus, not as a body model.
//! * **Explicit values** from the subject file: [`SegmentParameters::explicit`] validates them
//!   and [`BodySegmentParameters::replace`] puts them in place of a table's segment.
//!
//! # Segment lengths without markers
//! [`SegmentLengths::from_stature`] scales de Leva's (1996, Table 4) mean segment lengths by the
//! subject's stature over the reference stature (1.741 m male, 1.735 m female).
//!
//! # Validation
//! Every result of every table passes [`SegmentParameters::validate`]: finite positive mass,
//! finite COM, finite symmetric positive-definite inertia tensor whose principal moments satisfy
//! the triangle inequality; and the whole arm must be 2–10 % of body mass. Any failure is a
//! [`BspError`] naming the segment and the quantity. Inputs outside the samples produce
//! `warnings` in the result.
//!
//! # Where each number was verified
//! * de Leva fractions: the three BMClab files (`BSPmale_ZdeLeva.txt`, `BSPfemale_ZdeLeva.txt`,
//!   `BSP_ZdeLeva.txt`, compared by a unit test) and R. Gurchiek's retyped Table 4; lengths,
//!   reference masses and statures: Gurchiek's table and two further public de Leva
//!   implementations (thigh/shank/foot length ratios, 1.741 m); the four male lengths are also
//!   confirmed to ~1 % by the Zatsiorsky–Seluyanov check below (a radius r = √(I/m)/L matches
//!   only with the right L).
//! * Zatsiorsky–Seluyanov coefficients: W. Robertson's `body-segment-param` data, the AIST
//!   database (head row), the issue's child value (−45.6 kg·cm²), and de Leva's Table 4 at the
//!   mean subject (masses within 1.3 %, moments within 1 %, all four segments; see the tests).
//! * Dumas 2007: the shared kineticstoolkit CSV (unit test), kineticstoolkit's 2025 table and
//!   HuMoD's implementation.
//! * Dempster/Winter: the shared BMClab `BSP_DempsterWinter.txt` (unit test) and pyCGM2 4.2's
//!   table (`crates/bsp/dev/dempster/`: its script reads pyCGM2's `Bsp.TABLE` and
//!   `Bsp.setParameters` and writes `pycgm2_dempster.json`, which a unit test compares).
//!
//! # Example
//! ```
//! use armdyn_bsp::{body_segment_parameters, Anthropometry, SegmentLengths, Sex, Table};
//!
//! let boy = Anthropometry { mass_kg: 30.0, height_m: 1.35, sex: Sex::Male };
//! let lengths = SegmentLengths::from_stature(boy.height_m, boy.sex)?;
//! let bsp = body_segment_parameters(Table::DeLeva, &boy, &lengths)?;
//! assert!((bsp.upper_arm.mass_kg - 0.0271 * 30.0).abs() < 1e-12);
//! assert!(bsp.upper_arm.com_m.y < 0.0); // below the shoulder, Y points proximally
//! assert!(!bsp.warnings.is_empty()); // a child on an adult table is flagged
//! println!("{}", armdyn_bsp::render_table(&bsp));
//!
//! // The adult regression refuses a small child instead of returning a negative inertia.
//! let small = Anthropometry { mass_kg: 20.0, height_m: 1.15, sex: Sex::Male };
//! let l = SegmentLengths::from_stature(1.15, Sex::Male)?;
//! let err = body_segment_parameters(Table::ZatsiorskySeluyanov, &small, &l).unwrap_err();
//! assert!(err.to_string().contains("outside the adult sample"));
//! # Ok::<(), armdyn_bsp::BspError>(())
//! ```

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::ser::{SerializeStruct, Serializer};
use serde::{Deserialize, Serialize};

mod tables;

use tables::{DeLevaRow, DempsterRow, DumasRow, ZsSegment};

/// Smallest and largest plausible mass of the whole arm (upper arm + forearm + hand) as a
/// fraction of body mass. de Leva: 4.9 % (male), 4.5 % (female); Dumas 2007: 4.7 %, 4.0 %.
pub const ARM_MASS_FRACTION_RANGE: (f64, f64) = (0.02, 0.10);

/// The lightest body mass accepted, kg (a preterm newborn weighs about 1 kg).
pub const MIN_BODY_MASS_KG: f64 = 1.0;
/// The heaviest body mass accepted, kg (above any recorded human's).
pub const MAX_BODY_MASS_KG: f64 = 650.0;
/// The shortest stature accepted, m (a newborn measures about 0.5 m).
pub const MIN_STATURE_M: f64 = 0.4;
/// The tallest stature accepted, m (a stature in centimetres is far above it).
pub const MAX_STATURE_M: f64 = 2.6;

/// A value for a message: in exponent form when very large or small (`1e308`, not its 309
/// digits).
pub fn value_text(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Relative tolerance of the symmetry and triangle-inequality checks.
pub const INERTIA_REL_TOL: f64 = 1e-9;

/// Biological sex, selecting the sex-specific table rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Sex {
    /// Male rows.
    Male,
    /// Female rows.
    Female,
}

impl FromStr for Sex {
    type Err = BspError;
    /// Parses `male` or `female` (any case).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "male" => Ok(Sex::Male),
            "female" => Ok(Sex::Female),
            _ => Err(BspError::UnknownName {
                what: "sex",
                name: s.to_string(),
                expected: "male, female",
            }),
        }
    }
}

impl fmt::Display for Sex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sex::Male => "male",
            Sex::Female => "female",
        })
    }
}

/// Body side. The tables are for the right side; a left arm uses them in its mirrored frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    /// Right side (`r`).
    #[serde(rename = "r")]
    Right,
    /// Left side (`l`).
    #[serde(rename = "l")]
    Left,
}

impl FromStr for Side {
    type Err = BspError;
    /// Parses `r`/`right` or `l`/`left` (any case).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "r" | "right" => Ok(Side::Right),
            "l" | "left" => Ok(Side::Left),
            _ => Err(BspError::UnknownName {
                what: "side",
                name: s.to_string(),
                expected: "r, l",
            }),
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::Right => "r",
            Side::Left => "l",
        })
    }
}

/// A segment with body segment parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Segment {
    /// Upper arm (humerus), GH → EJC.
    UpperArm,
    /// Forearm, EJC → WJC.
    Forearm,
    /// Hand, WJC → mid(MH2, MH5).
    Hand,
    /// Thorax, origin IJ.
    Thorax,
}

impl Segment {
    /// All segments, proximal arm segment first, thorax last.
    pub const ALL: [Segment; 4] = [
        Segment::UpperArm,
        Segment::Forearm,
        Segment::Hand,
        Segment::Thorax,
    ];

    /// The name used in files and output (`upper_arm`, `forearm`, `hand`, `thorax`).
    pub fn name(self) -> &'static str {
        match self {
            Segment::UpperArm => "upper_arm",
            Segment::Forearm => "forearm",
            Segment::Hand => "hand",
            Segment::Thorax => "thorax",
        }
    }
}

impl fmt::Display for Segment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Segment {
    type Err = BspError;
    /// Parses `upper_arm`, `forearm`, `hand` or `thorax`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Segment::ALL
            .into_iter()
            .find(|seg| seg.name() == s.trim())
            .ok_or_else(|| BspError::UnknownName {
                what: "segment",
                name: s.to_string(),
                expected: "upper_arm, forearm, hand, thorax",
            })
    }
}

/// The source of the body segment parameters (see the crate docs for each citation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Table {
    /// de Leva (1996) Table 4, scaled by body mass and the subject's segment lengths (default).
    #[default]
    #[serde(rename = "de-leva")]
    DeLeva,
    /// Zatsiorsky & Seluyanov (1983) regressions on body mass and stature.
    #[serde(rename = "zatsiorsky-seluyanov")]
    ZatsiorskySeluyanov,
    /// Adult (Zatsiorsky–Seluyanov / de Leva reference subject) values scaled by mass and length.
    #[serde(rename = "zatsiorsky-seluyanov-scaled")]
    ZatsiorskySeluyanovScaled,
    /// Dumas, Chèze & Verriest (2007), with products of inertia.
    #[serde(rename = "dumas-2007")]
    Dumas2007,
    /// Dempster (1955) as Winter (2009, Table 4.1) tabulates it: radii of gyration about the
    /// COM, a slender rod about the long axis.
    #[serde(rename = "dempster")]
    Dempster,
    /// Dempster (1955) as Vicon's Plug-in Gait applies it: Winter's radii about the *proximal
    /// end* taken about the COM, a slender rod about the long axis (to reproduce Nexus).
    #[serde(rename = "dempster-plug-in-gait")]
    DempsterPlugInGait,
}

impl Table {
    /// Every table, default first.
    pub const ALL: [Table; 6] = [
        Table::DeLeva,
        Table::ZatsiorskySeluyanov,
        Table::ZatsiorskySeluyanovScaled,
        Table::Dumas2007,
        Table::Dempster,
        Table::DempsterPlugInGait,
    ];

    /// The names accepted by [`FromStr`], default first (for CLI help).
    pub const NAMES: [&'static str; 6] = [
        "de-leva",
        "zatsiorsky-seluyanov",
        "zatsiorsky-seluyanov-scaled",
        "dumas-2007",
        "dempster",
        "dempster-plug-in-gait",
    ];

    /// The table's name (`de-leva`, …).
    pub fn name(self) -> &'static str {
        match self {
            Table::DeLeva => Self::NAMES[0],
            Table::ZatsiorskySeluyanov => Self::NAMES[1],
            Table::ZatsiorskySeluyanovScaled => Self::NAMES[2],
            Table::Dumas2007 => Self::NAMES[3],
            Table::Dempster => Self::NAMES[4],
            Table::DempsterPlugInGait => Self::NAMES[5],
        }
    }

    /// A one-line citation of the table's source.
    pub fn citation(self) -> &'static str {
        match self {
            Table::DeLeva => {
                "de Leva P. (1996) J Biomech 29(9):1223-1230, Table 4; scaled by body mass and segment lengths"
            }
            Table::ZatsiorskySeluyanov => {
                "Zatsiorsky V., Seluyanov V. (1983) Biomechanics VIII-B:1152-1159, regressions on mass and stature (men)"
            }
            Table::ZatsiorskySeluyanovScaled => {
                "Zatsiorsky-Seluyanov adult values at de Leva's (1996) mean subject, scaled m~M, COM~L, I~m*L^2"
            }
            Table::Dumas2007 => {
                "Dumas R., Cheze L., Verriest J.-P. (2007) J Biomech 40(3):543-553, Table 2"
            }
            Table::Dempster => {
                "Dempster W.T. (1955) WADC TR 55-159, as in Winter D.A. (2009) Biomechanics and Motor Control of Human Movement, Table 4.1; radii about the COM"
            }
            Table::DempsterPlugInGait => {
                "Dempster (1955) via Winter (2009) Table 4.1 as Vicon's Plug-in Gait applies it: radii about the proximal end taken about the COM"
            }
        }
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Table {
    type Err = BspError;
    /// Parses one of [`Table::NAMES`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Table::ALL
            .into_iter()
            .find(|t| t.name() == s.trim())
            .ok_or_else(|| BspError::UnknownName {
                what: "BSP table",
                name: s.to_string(),
                expected: "de-leva, zatsiorsky-seluyanov, zatsiorsky-seluyanov-scaled, dumas-2007, dempster, dempster-plug-in-gait",
            })
    }
}

/// The subject's whole-body measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Anthropometry {
    /// Body mass (kg).
    pub mass_kg: f64,
    /// Stature (m).
    pub height_m: f64,
    /// Sex, selecting the table rows.
    pub sex: Sex,
}

impl Anthropometry {
    /// Checks that mass and height are finite and positive, and human: a body mass within
    /// [`MIN_BODY_MASS_KG`]–[`MAX_BODY_MASS_KG`], a stature within
    /// [`MIN_STATURE_M`]–[`MAX_STATURE_M`] ([`BspError::Implausible`]).
    pub fn validate(&self) -> Result<(), BspError> {
        for (quantity, value) in [("mass_kg", self.mass_kg), ("height_m", self.height_m)] {
            if !value.is_finite() || value <= 0.0 {
                return Err(BspError::InvalidInput {
                    quantity,
                    value,
                    reason: "must be finite and positive",
                });
            }
        }
        check_body_mass(self.mass_kg)?;
        check_stature(self.height_m)
    }
}

/// Refuses a body mass outside [`MIN_BODY_MASS_KG`]–[`MAX_BODY_MASS_KG`].
pub fn check_body_mass(mass_kg: f64) -> Result<(), BspError> {
    if (MIN_BODY_MASS_KG..=MAX_BODY_MASS_KG).contains(&mass_kg) {
        return Ok(());
    }
    Err(BspError::Implausible {
        quantity: "mass_kg",
        value: mass_kg,
        unit: "kg",
        what: "body mass",
        min: MIN_BODY_MASS_KG,
        max: MAX_BODY_MASS_KG,
        hint: "grams or pounds given?",
    })
}

/// Refuses a stature outside [`MIN_STATURE_M`]–[`MAX_STATURE_M`].
pub fn check_stature(height_m: f64) -> Result<(), BspError> {
    if (MIN_STATURE_M..=MAX_STATURE_M).contains(&height_m) {
        return Ok(());
    }
    Err(BspError::Implausible {
        quantity: "height_m",
        value: height_m,
        unit: "m",
        what: "stature",
        min: MIN_STATURE_M,
        max: MAX_STATURE_M,
        hint: if height_m > MAX_STATURE_M {
            "centimetres given?"
        } else {
            "a newborn measures about 0.5 m"
        },
    })
}

/// Segment lengths (m) between the joint centres that define each segment's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentLengths {
    /// GH → EJC.
    pub upper_arm_m: f64,
    /// EJC → WJC.
    pub forearm_m: f64,
    /// WJC → mid(MH2, MH5) (used as de Leva's WJC → MET3, see the crate docs).
    pub hand_m: f64,
    /// IJ → PX (de Leva's upper trunk, suprasternale → xiphion).
    pub thorax_m: f64,
}

impl SegmentLengths {
    /// Segment lengths from stature, by de Leva's (1996, Table 4) mean segment lengths relative
    /// to the reference stature: male 281.7 / 268.9 / 86.2 / 170.7 mm of 1741 mm, female
    /// 275.1 / 264.3 / 78.0 / 142.5 mm of 1735 mm (upper arm, forearm, hand, upper trunk).
    ///
    /// A stature outside [`MIN_STATURE_M`]–[`MAX_STATURE_M`] is refused
    /// ([`BspError::Implausible`]).
    pub fn from_stature(height_m: f64, sex: Sex) -> Result<Self, BspError> {
        if !height_m.is_finite() || height_m <= 0.0 {
            return Err(BspError::InvalidInput {
                quantity: "height_m",
                value: height_m,
                reason: "must be finite and positive",
            });
        }
        check_stature(height_m)?;
        let r = tables::de_leva(sex);
        let k = height_m / r.stature_m;
        Ok(Self {
            upper_arm_m: r.upper_arm.length_m * k,
            forearm_m: r.forearm.length_m * k,
            hand_m: r.hand.length_m * k,
            thorax_m: r.upper_trunk.length_m * k,
        })
    }

    /// The length of one segment.
    pub fn get(&self, segment: Segment) -> f64 {
        match segment {
            Segment::UpperArm => self.upper_arm_m,
            Segment::Forearm => self.forearm_m,
            Segment::Hand => self.hand_m,
            Segment::Thorax => self.thorax_m,
        }
    }

    /// Checks that every length is finite and positive.
    pub fn validate(&self) -> Result<(), BspError> {
        for segment in Segment::ALL {
            let value = self.get(segment);
            if !value.is_finite() || value <= 0.0 {
                return Err(BspError::InvalidLength { segment, value });
            }
        }
        Ok(())
    }
}

/// Inertial parameters of one segment in its ISB anatomical frame (see the crate docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentParameters {
    /// Mass (kg).
    pub mass_kg: f64,
    /// COM position from the proximal joint centre, in the segment frame (m).
    pub com_m: Vector3<f64>,
    /// Inertia tensor about the COM in the segment frame (kg·m²), off-diagonals `−∫xy dm`.
    pub inertia_kgm2: Matrix3<f64>,
    /// Segment length used (m); 0 when unknown (explicit values).
    pub length_m: f64,
}

impl SegmentParameters {
    /// Explicit values (e.g. from the subject file), validated as any table result
    /// ([`Self::validate`]). `length_m` is set to 0 (unknown). Errors say "explicit segment";
    /// use [`Self::explicit_for`] to have them name the segment.
    pub fn explicit(
        mass_kg: f64,
        com_m: Vector3<f64>,
        inertia_kgm2: Matrix3<f64>,
    ) -> Result<Self, BspError> {
        let p = Self {
            mass_kg,
            com_m,
            inertia_kgm2,
            length_m: 0.0,
        };
        p.validate_inner(None)?;
        Ok(p)
    }

    /// Like [`Self::explicit`], naming `segment` in any error.
    pub fn explicit_for(
        segment: Segment,
        mass_kg: f64,
        com_m: Vector3<f64>,
        inertia_kgm2: Matrix3<f64>,
    ) -> Result<Self, BspError> {
        let p = Self {
            mass_kg,
            com_m,
            inertia_kgm2,
            length_m: 0.0,
        };
        p.validate(segment)?;
        Ok(p)
    }

    /// Checks the parameters: finite positive mass; finite COM; finite, symmetric,
    /// positive-definite inertia whose principal moments satisfy the triangle inequality
    /// (I₁ + I₂ ≥ I₃ for every permutation, relative tolerance [`INERTIA_REL_TOL`]); finite
    /// non-negative length. Errors name `segment` and the quantity.
    pub fn validate(&self, segment: Segment) -> Result<(), BspError> {
        self.validate_inner(Some(segment))
    }

    fn validate_inner(&self, segment: Option<Segment>) -> Result<(), BspError> {
        let seg = SegmentName(segment);
        if !self.mass_kg.is_finite() {
            return Err(BspError::NonFinite {
                segment: seg,
                quantity: "mass_kg",
            });
        }
        if self.mass_kg <= 0.0 {
            return Err(BspError::NonPositiveMass {
                segment: seg,
                value: self.mass_kg,
            });
        }
        if self.com_m.iter().any(|v| !v.is_finite()) {
            return Err(BspError::NonFinite {
                segment: seg,
                quantity: "com_m",
            });
        }
        if !self.length_m.is_finite() || self.length_m < 0.0 {
            return Err(BspError::NonFinite {
                segment: seg,
                quantity: "length_m",
            });
        }
        let i = &self.inertia_kgm2;
        if i.iter().any(|v| !v.is_finite()) {
            return Err(BspError::NonFinite {
                segment: seg,
                quantity: "inertia_kgm2",
            });
        }
        let scale = i.amax();
        let asym = (i - i.transpose()).amax();
        if asym > INERTIA_REL_TOL * scale {
            return Err(BspError::NotSymmetric {
                segment: seg,
                max_difference: asym,
            });
        }
        let sym = (i + i.transpose()) * 0.5;
        let mut moments: Vec<f64> = SymmetricEigen::new(sym)
            .eigenvalues
            .iter()
            .copied()
            .collect();
        moments.sort_by(f64::total_cmp);
        let principal = [moments[0], moments[1], moments[2]];
        if principal[0] <= 0.0 {
            return Err(BspError::NotPositiveDefinite {
                segment: seg,
                principal,
            });
        }
        // Sorted ascending, the only binding permutation is I1 + I2 >= I3.
        let tol = INERTIA_REL_TOL * principal[2];
        if principal[0] + principal[1] < principal[2] - tol {
            return Err(BspError::TriangleInequality {
                segment: seg,
                principal,
            });
        }
        Ok(())
    }

    /// Principal moments (kg·m²), ascending.
    pub fn principal_moments(&self) -> [f64; 3] {
        let sym = (self.inertia_kgm2 + self.inertia_kgm2.transpose()) * 0.5;
        let mut m: Vec<f64> = SymmetricEigen::new(sym)
            .eigenvalues
            .iter()
            .copied()
            .collect();
        m.sort_by(f64::total_cmp);
        [m[0], m[1], m[2]]
    }
}

impl Serialize for SegmentParameters {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let com: [f64; 3] = [self.com_m.x, self.com_m.y, self.com_m.z];
        let i = &self.inertia_kgm2;
        let inertia: [[f64; 3]; 3] = [
            [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
            [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
            [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
        ];
        let mut s = serializer.serialize_struct("SegmentParameters", 4)?;
        s.serialize_field("mass_kg", &self.mass_kg)?;
        s.serialize_field("com_m", &com)?;
        s.serialize_field("inertia_kgm2", &inertia)?;
        s.serialize_field("length_m", &self.length_m)?;
        s.end()
    }
}

/// The parameters of all four segments, with the table used and any warnings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodySegmentParameters {
    /// The table the values came from (segments replaced by explicit values excepted).
    pub table: Table,
    /// Upper arm.
    pub upper_arm: SegmentParameters,
    /// Forearm.
    pub forearm: SegmentParameters,
    /// Hand.
    pub hand: SegmentParameters,
    /// Thorax.
    pub thorax: SegmentParameters,
    /// Things the caller should show the user (inputs outside a table's sample, approximations).
    pub warnings: Vec<String>,
}

impl BodySegmentParameters {
    /// One segment's parameters.
    pub fn get(&self, segment: Segment) -> &SegmentParameters {
        match segment {
            Segment::UpperArm => &self.upper_arm,
            Segment::Forearm => &self.forearm,
            Segment::Hand => &self.hand,
            Segment::Thorax => &self.thorax,
        }
    }

    fn get_mut(&mut self, segment: Segment) -> &mut SegmentParameters {
        match segment {
            Segment::UpperArm => &mut self.upper_arm,
            Segment::Forearm => &mut self.forearm,
            Segment::Hand => &mut self.hand,
            Segment::Thorax => &mut self.thorax,
        }
    }

    /// Replaces one segment by explicit values (docs/conventions.md §9 `[segments.*]`), after validating them
    /// and re-checking the arm's share of body mass. A warning records the replacement. On error
    /// nothing is changed.
    pub fn replace(
        &mut self,
        segment: Segment,
        params: SegmentParameters,
        who: &Anthropometry,
    ) -> Result<(), BspError> {
        params.validate(segment)?;
        who.validate()?;
        let mut arm = self.upper_arm.mass_kg + self.forearm.mass_kg + self.hand.mass_kg;
        if segment != Segment::Thorax {
            arm += params.mass_kg - self.get(segment).mass_kg;
        }
        check_arm_fraction(arm, who.mass_kg)?;
        *self.get_mut(segment) = params;
        self.warnings.push(format!(
            "{segment}: explicit values from the subject file replace the {} values",
            self.table
        ));
        Ok(())
    }
}

/// Displays a segment that may be unknown (explicit values validated without a name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SegmentName(pub Option<Segment>);

impl fmt::Display for SegmentName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(s) => write!(f, "{s}"),
            None => f.write_str("explicit segment"),
        }
    }
}

/// Everything that can go wrong; every variant names the item and the quantity.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BspError {
    /// A whole-body input is not usable.
    #[error("{quantity} = {value}: {reason}")]
    InvalidInput {
        /// `mass_kg` or `height_m`.
        quantity: &'static str,
        /// The value given.
        value: f64,
        /// Why it was refused.
        reason: &'static str,
    },
    /// A whole-body input is finite and positive but not a human's (a body mass in grams, a
    /// stature in centimetres).
    #[error(
        "{quantity} = {} {unit} is not a human {what} ({min}–{max} {unit}; {hint})",
        value_text(*value)
    )]
    Implausible {
        /// `mass_kg` or `height_m`.
        quantity: &'static str,
        /// The value given.
        value: f64,
        /// Its unit (`kg`, `m`).
        unit: &'static str,
        /// What it is (`body mass`, `stature`).
        what: &'static str,
        /// The smallest value accepted.
        min: f64,
        /// The largest value accepted.
        max: f64,
        /// The likely mistake.
        hint: &'static str,
    },
    /// A segment length is not finite and positive.
    #[error("{segment}: length_m = {value} must be finite and positive")]
    InvalidLength {
        /// The segment.
        segment: Segment,
        /// The length given (m).
        value: f64,
    },
    /// A quantity is NaN or infinite.
    #[error("{segment}: {quantity} is not finite")]
    NonFinite {
        /// The segment.
        segment: SegmentName,
        /// `mass_kg`, `com_m`, `inertia_kgm2` or `length_m`.
        quantity: &'static str,
    },
    /// Mass zero or negative.
    #[error("{segment}: mass_kg = {value} must be positive")]
    NonPositiveMass {
        /// The segment.
        segment: SegmentName,
        /// The mass (kg).
        value: f64,
    },
    /// The inertia tensor is not symmetric.
    #[error(
        "{segment}: inertia_kgm2 is not symmetric (largest difference {max_difference:e} kg·m²)"
    )]
    NotSymmetric {
        /// The segment.
        segment: SegmentName,
        /// Largest |I_ij − I_ji| (kg·m²).
        max_difference: f64,
    },
    /// The inertia tensor is not positive-definite.
    #[error(
        "{segment}: inertia_kgm2 is not positive-definite (principal moments {principal:?} kg·m²)"
    )]
    NotPositiveDefinite {
        /// The segment.
        segment: SegmentName,
        /// Principal moments, ascending (kg·m²).
        principal: [f64; 3],
    },
    /// The principal moments violate I₁ + I₂ ≥ I₃: no rigid body has such an inertia.
    #[error(
        "{segment}: inertia_kgm2 violates the triangle inequality of principal moments {principal:?} kg·m² (I1 + I2 < I3)"
    )]
    TriangleInequality {
        /// The segment.
        segment: SegmentName,
        /// Principal moments, ascending (kg·m²).
        principal: [f64; 3],
    },
    /// A regression gave an impossible value for this subject (e.g. a negative moment of inertia
    /// for a child on the adult Zatsiorsky–Seluyanov regressions).
    #[error(
        "{table}: {segment} {quantity} = {value:.4} {unit} at {mass_kg} kg, {height_m} m is impossible: the subject is outside the adult sample of the regression (use zatsiorsky-seluyanov-scaled or de-leva)"
    )]
    OutsideSample {
        /// The table.
        table: Table,
        /// The segment.
        segment: Segment,
        /// Which regression, e.g. `moment of inertia about the antero-posterior (X) axis`.
        quantity: &'static str,
        /// The regression's value.
        value: f64,
        /// Its unit (`kg`, `kg·cm²`).
        unit: &'static str,
        /// The subject's mass (kg).
        mass_kg: f64,
        /// The subject's stature (m).
        height_m: f64,
    },
    /// The whole arm's mass is an implausible share of body mass.
    #[error(
        "arm (upper_arm + forearm + hand) mass_kg = {arm_kg:.3} is {percent:.1} % of body mass; expected 2-10 %"
    )]
    ImplausibleArmMass {
        /// Arm mass (kg).
        arm_kg: f64,
        /// Arm mass as a percentage of body mass.
        percent: f64,
    },
    /// An unknown name for a sex, side, segment or table.
    #[error("unknown {what} `{name}` (expected one of: {expected})")]
    UnknownName {
        /// What was being parsed.
        what: &'static str,
        /// The name given.
        name: String,
        /// The accepted names.
        expected: &'static str,
    },
}

fn check_arm_fraction(arm_kg: f64, body_kg: f64) -> Result<(), BspError> {
    let f = arm_kg / body_kg;
    let (lo, hi) = ARM_MASS_FRACTION_RANGE;
    if !(lo..=hi).contains(&f) {
        return Err(BspError::ImplausibleArmMass {
            arm_kg,
            percent: 100.0 * f,
        });
    }
    Ok(())
}

/// A segment with principal axes along the frame: COM at `(0, −com·L, 0)`, moments about X, Y,
/// Z (kg·m²).
fn principal_segment(
    mass_kg: f64,
    com_frac: f64,
    length_m: f64,
    moments: [f64; 3],
) -> SegmentParameters {
    SegmentParameters {
        mass_kg,
        com_m: Vector3::new(0.0, -com_frac * length_m, 0.0),
        inertia_kgm2: Matrix3::from_diagonal(&Vector3::from(moments)),
        length_m,
    }
}

fn de_leva_segment(row: &DeLevaRow, body_kg: f64, length_m: f64) -> SegmentParameters {
    let m = row.mass * body_kg;
    let sq = |r: f64| m * (r * length_m).powi(2);
    principal_segment(
        m,
        row.com,
        length_m,
        [sq(row.r_sag), sq(row.r_long), sq(row.r_trans)],
    )
}

/// ZS regressions at (kg, cm): mass (kg) and moments about X, Y, Z (kg·cm²), each checked.
fn zs_eval(seg: Segment, zs: &ZsSegment, who: &Anthropometry) -> Result<(f64, [f64; 3]), BspError> {
    let (m_kg, h_cm) = (who.mass_kg, who.height_m * 100.0);
    let check = |value: f64, quantity: &'static str, unit: &'static str| {
        if value > 0.0 && value.is_finite() {
            Ok(value)
        } else {
            Err(BspError::OutsideSample {
                table: Table::ZatsiorskySeluyanov,
                segment: seg,
                quantity,
                value,
                unit,
                mass_kg: who.mass_kg,
                height_m: who.height_m,
            })
        }
    };
    let mass = check(zs.mass.eval(m_kg, h_cm), "mass", "kg")?;
    let ix = check(
        zs.i_ap.eval(m_kg, h_cm),
        "moment of inertia about the antero-posterior (X) axis",
        "kg·cm²",
    )?;
    let iy = check(
        zs.i_long.eval(m_kg, h_cm),
        "moment of inertia about the longitudinal (Y) axis",
        "kg·cm²",
    )?;
    let iz = check(
        zs.i_ml.eval(m_kg, h_cm),
        "moment of inertia about the medio-lateral (Z) axis",
        "kg·cm²",
    )?;
    Ok((mass, [ix, iy, iz]))
}

const KGCM2_TO_KGM2: f64 = 1e-4;

/// The moment about the long axis of a Dempster segment, as a fraction of the transverse
/// moment: Dempster's (planar) data and Winter's table give none, and Plug-in Gait sets it to
/// zero (a slender rod); armdyn keeps every tensor positive-definite, so it is this small
/// fraction, whose effect on the loads is of its order (10⁻⁶ of the inertial moment).
pub const DEMPSTER_AXIAL_FRACTION: f64 = 1e-6;

/// A Dempster segment of `length_m` (the model's length; the hand's is scaled by
/// [`tables::DEMPSTER_HAND_LENGTH_RATIO`] first): COM on −Y, transverse moments
/// m·(r·L)² about X and Z with r about the COM (`proximal_radius` false) or Winter's radius about
/// the proximal end (Plug-in Gait), the long-axis moment [`DEMPSTER_AXIAL_FRACTION`] of it.
fn dempster_segment(
    row: &DempsterRow,
    body_kg: f64,
    length_m: f64,
    proximal_radius: bool,
) -> SegmentParameters {
    let m = row.mass * body_kg;
    let r = if proximal_radius {
        row.r_proximal
    } else {
        row.r_com
    };
    let it = m * (r * length_m).powi(2);
    SegmentParameters {
        length_m,
        ..principal_segment(m, row.com, length_m, [it, DEMPSTER_AXIAL_FRACTION * it, it])
    }
}

fn dumas_segment(row: &DumasRow, body_kg: f64, length_m: f64) -> SegmentParameters {
    let m = row.mass * body_kg;
    let ml2 = m * length_m * length_m;
    let d = |r: f64| ml2 * r * r;
    let o = |(r, sign): (f64, f64)| sign * ml2 * r * r;
    let (xy, xz, yz) = (o(row.r_prod[0]), o(row.r_prod[1]), o(row.r_prod[2]));
    SegmentParameters {
        mass_kg: m,
        com_m: Vector3::from(row.com) * length_m,
        inertia_kgm2: Matrix3::new(
            d(row.r[0]),
            xy,
            xz,
            xy,
            d(row.r[1]),
            yz,
            xz,
            yz,
            d(row.r[2]),
        ),
        length_m,
    }
}

/// A Dumas segment, validated. The published female thorax tensor (both "Thorax" and
/// "AltThorax" rows: r_xx 0.29, r_yy 0.27, r_xy 0.22) violates the triangle inequality of
/// principal moments whatever the sign convention, so no rigid body has it; in that one case
/// (a violation of the triangle inequality only) the products are dropped, the principal radii
/// of the table kept, and a warning says so. Every other failure is an error.
fn dumas_checked(
    seg: Segment,
    row: &DumasRow,
    who: &Anthropometry,
    length_m: f64,
    warnings: &mut Vec<String>,
) -> Result<SegmentParameters, BspError> {
    let p = dumas_segment(row, who.mass_kg, length_m);
    match p.validate(seg) {
        Ok(()) => Ok(p),
        Err(BspError::TriangleInequality { principal, .. }) => {
            let diagonal = SegmentParameters {
                inertia_kgm2: Matrix3::from_diagonal(&p.inertia_kgm2.diagonal()),
                ..p
            };
            diagonal.validate(seg)?;
            warnings.push(format!(
                "dumas-2007 {seg} ({}): the published tensor with products of inertia violates the \
                 triangle inequality (principal moments {:.3e}, {:.3e}, {:.3e} kg·m²); its products \
                 are dropped and only the principal radii r_xx, r_yy, r_zz are used",
                who.sex, principal[0], principal[1], principal[2]
            ));
            Ok(diagonal)
        }
        Err(e) => Err(e),
    }
}

/// Body segment parameters of the subject `who` with segment lengths `lengths`, from `table`.
///
/// Every segment is validated ([`SegmentParameters::validate`]) and the arm's share of body mass
/// checked; inputs outside the table's sample give `warnings`.
pub fn body_segment_parameters(
    table: Table,
    who: &Anthropometry,
    lengths: &SegmentLengths,
) -> Result<BodySegmentParameters, BspError> {
    who.validate()?;
    lengths.validate()?;
    let mut warnings = Vec::new();
    let reference = tables::de_leva(who.sex);
    length_warnings(who, lengths, &mut warnings);

    let rows = [
        (Segment::UpperArm, &reference.upper_arm),
        (Segment::Forearm, &reference.forearm),
        (Segment::Hand, &reference.hand),
        (Segment::Thorax, &reference.upper_trunk),
    ];
    let zs_rows = [
        &tables::ZS_UPPER_ARM,
        &tables::ZS_FOREARM,
        &tables::ZS_HAND,
        &tables::ZS_UPPER_TRUNK,
    ];

    let mut out: Vec<SegmentParameters> = Vec::with_capacity(4);
    match table {
        Table::DeLeva => {
            adult_size_warning(table, who, &mut warnings);
            for (seg, row) in rows {
                out.push(de_leva_segment(row, who.mass_kg, lengths.get(seg)));
            }
        }
        Table::ZatsiorskySeluyanov => {
            zs_range_warnings(who, &mut warnings);
            for ((seg, row), zs) in rows.into_iter().zip(zs_rows) {
                let (m, i) = zs_eval(seg, zs, who)?;
                out.push(principal_segment(
                    m,
                    row.com,
                    lengths.get(seg),
                    i.map(|v| v * KGCM2_TO_KGM2),
                ));
            }
        }
        Table::ZatsiorskySeluyanovScaled => {
            adult_size_warning(table, who, &mut warnings);
            let ref_who = Anthropometry {
                mass_kg: reference.mass_kg,
                height_m: reference.stature_m,
                sex: who.sex,
            };
            for ((seg, row), zs) in rows.into_iter().zip(zs_rows) {
                let reference_seg = match who.sex {
                    Sex::Male => {
                        let (m, i) = zs_eval(seg, zs, &ref_who)?;
                        principal_segment(m, row.com, row.length_m, i.map(|v| v * KGCM2_TO_KGM2))
                    }
                    Sex::Female => de_leva_segment(row, reference.mass_kg, row.length_m),
                };
                out.push(scale_segment(
                    &reference_seg,
                    who.mass_kg / reference.mass_kg,
                    lengths.get(seg) / row.length_m,
                ));
            }
        }
        Table::Dumas2007 => {
            adult_size_warning(table, who, &mut warnings);
            let d = tables::dumas(who.sex);
            let thorax_len =
                lengths.thorax_m * d.thorax_ij.length_m / reference.upper_trunk.length_m;
            warnings.push(format!(
                "dumas-2007 thorax: Dumas' IJ-C7/T1 length ({thorax_len:.3} m) estimated from the \
                 IJ-PX length ({:.3} m) by the ratio of the mean lengths of Dumas 2007 and de Leva 1996",
                lengths.thorax_m
            ));
            for (seg, row, len) in [
                (Segment::UpperArm, &d.arm, lengths.upper_arm_m),
                (Segment::Forearm, &d.forearm, lengths.forearm_m),
                (Segment::Hand, &d.hand, lengths.hand_m),
                (Segment::Thorax, &d.thorax_ij, thorax_len),
            ] {
                out.push(dumas_checked(seg, row, who, len, &mut warnings)?);
            }
        }
        Table::Dempster | Table::DempsterPlugInGait => {
            adult_size_warning(table, who, &mut warnings);
            let proximal = table == Table::DempsterPlugInGait;
            for (row, len) in [
                (&tables::DEMPSTER_UPPER_ARM, lengths.upper_arm_m),
                (&tables::DEMPSTER_FOREARM, lengths.forearm_m),
                (
                    &tables::DEMPSTER_HAND,
                    lengths.hand_m * tables::DEMPSTER_HAND_LENGTH_RATIO,
                ),
            ] {
                out.push(dempster_segment(row, who.mass_kg, len, proximal));
            }
            // Winter's Dempster thorax (C7-T1 to T12-L1) has no radius of gyration and is not
            // the model's IJ-PX thorax; the thorax does not enter the arm's loads.
            out.push(de_leva_segment(
                &reference.upper_trunk,
                who.mass_kg,
                lengths.thorax_m,
            ));
        }
    }

    let bsp = BodySegmentParameters {
        table,
        upper_arm: out[0],
        forearm: out[1],
        hand: out[2],
        thorax: out[3],
        warnings,
    };
    for seg in Segment::ALL {
        bsp.get(seg).validate(seg)?;
    }
    check_arm_fraction(
        bsp.upper_arm.mass_kg + bsp.forearm.mass_kg + bsp.hand.mass_kg,
        who.mass_kg,
    )?;
    Ok(bsp)
}

/// Geometric scaling of a reference segment: m·k_m, COM·k_l, I·k_m·k_l².
fn scale_segment(reference: &SegmentParameters, k_mass: f64, k_len: f64) -> SegmentParameters {
    SegmentParameters {
        mass_kg: reference.mass_kg * k_mass,
        com_m: reference.com_m * k_len,
        inertia_kgm2: reference.inertia_kgm2 * (k_mass * k_len * k_len),
        length_m: reference.length_m * k_len,
    }
}

/// The stature below which de Leva's and Dumas's adult samples hold no one, m.
const ADULT_MIN_STATURE_M: f64 = 1.50;
/// The body mass below which de Leva's and Dumas's adult samples hold no one, kg.
const ADULT_MIN_MASS_KG: f64 = 40.0;

fn adult_size_warning(table: Table, who: &Anthropometry, warnings: &mut Vec<String>) {
    // The adult samples behind de Leva (Zatsiorsky et al. 1990: young adults, mean 1.74 m) and
    // Dumas 2007 (McConville 1980, Young 1983: adults) hold no children. The note names what
    // is below the adults' (a short and heavy subject is short, not small).
    let mut below = Vec::new();
    if who.height_m < ADULT_MIN_STATURE_M {
        below.push(format!("shorter than {ADULT_MIN_STATURE_M:.2} m"));
    }
    if who.mass_kg < ADULT_MIN_MASS_KG {
        below.push(format!("lighter than {ADULT_MIN_MASS_KG} kg"));
    }
    if !below.is_empty() {
        warnings.push(format!(
            "{table}: the subject ({} kg, {} m) is {}, unlike the adults the table was measured on; \
             adult mass fractions and radii of gyration are applied unchanged",
            value_text(who.mass_kg),
            value_text(who.height_m),
            below.join(" and ")
        ));
    }
}

fn zs_range_warnings(who: &Anthropometry, warnings: &mut Vec<String>) {
    if who.sex == Sex::Female {
        warnings.push(
            "zatsiorsky-seluyanov: the 1983 regressions come from 100 men; applied to a female subject"
                .to_string(),
        );
    }
    // An approximate adult range around the sample mean (73.0 kg, 1.741 m); the published
    // standard deviations of the sample were not verified.
    if !(50.0..=100.0).contains(&who.mass_kg) || !(1.60..=1.90).contains(&who.height_m) {
        warnings.push(format!(
            "zatsiorsky-seluyanov: {} kg, {} m is outside the approximate range of the adult male \
             sample (50-100 kg, 1.60-1.90 m; mean 73.0 kg, 1.741 m): regression values are extrapolated",
            who.mass_kg, who.height_m
        ));
    }
}

fn length_warnings(who: &Anthropometry, lengths: &SegmentLengths, warnings: &mut Vec<String>) {
    let r = tables::de_leva(who.sex);
    let refs = [
        (Segment::UpperArm, r.upper_arm.length_m),
        (Segment::Forearm, r.forearm.length_m),
        (Segment::Hand, r.hand.length_m),
        (Segment::Thorax, r.upper_trunk.length_m),
    ];
    for (seg, ref_len) in refs {
        let expected = ref_len * who.height_m / r.stature_m;
        let ratio = lengths.get(seg) / expected;
        if !(0.6..=1.6).contains(&ratio) {
            warnings.push(format!(
                "{seg}: length {:.3} m is {:.0} % of the {:.3} m expected from stature \
                 (de Leva 1996 proportions); check the joint centres",
                lengths.get(seg),
                100.0 * ratio,
                expected
            ));
        }
    }
}

/// A fixed-width table of the parameters, for a terminal: per segment the length, mass, COM
/// (m from the proximal joint centre), moments and products of inertia (kg·m²), then the warnings.
pub fn render_table(bsp: &BodySegmentParameters) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Body segment parameters: {} ({})",
        bsp.table,
        bsp.table.citation()
    );
    let _ = writeln!(
        s,
        "Frames: ISB anatomical, origin at the proximal joint centre, X anterior, Y proximal, Z right."
    );
    let _ = writeln!(
        s,
        "{:<10} {:>8} {:>8} {:>29} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "segment",
        "length_m",
        "mass_kg",
        "com_m (x, y, z)",
        "Ixx",
        "Iyy",
        "Izz",
        "Ixy",
        "Ixz",
        "Iyz"
    );
    for seg in Segment::ALL {
        let p = bsp.get(seg);
        let i = &p.inertia_kgm2;
        let len = if p.length_m > 0.0 {
            format!("{:.4}", p.length_m)
        } else {
            "-".to_string()
        };
        let com = format!("({:.4}, {:.4}, {:.4})", p.com_m.x, p.com_m.y, p.com_m.z);
        let _ = writeln!(
            s,
            "{:<10} {:>8} {:>8.4} {:>29} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e}",
            seg.name(),
            len,
            p.mass_kg,
            com,
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)]
        );
    }
    let _ = writeln!(
        s,
        "Inertia in kg·m² about the COM; products are tensor entries (−∫xy dm)."
    );
    if bsp.warnings.is_empty() {
        let _ = writeln!(s, "Warnings: none");
    } else {
        let _ = writeln!(s, "Warnings:");
        for w in &bsp.warnings {
            let _ = writeln!(s, "  - {w}");
        }
    }
    s
}

#[cfg(test)]
mod tests;
