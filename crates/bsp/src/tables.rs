//! The published numbers, retyped with a citation per row.
//!
//! Every number below was typed from the source named in its row and checked against a second
//! source (see the crate docs, "Where each number was verified"). The unit test
//! `embedded_numbers_match_shared_*` (in `src/tests.rs`) re-reads the shared copies of the BMClab de Leva files and the
//! kineticstoolkit Dumas CSV, when present, and compares them with these constants.

use crate::Sex;

/// One row of de Leva (1996) Table 4: fractions of body mass and of segment length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DeLevaRow {
    /// Segment mass / body mass.
    pub mass: f64,
    /// COM distance from the proximal endpoint / segment length.
    pub com: f64,
    /// Radius of gyration / length, de Leva's "sagittal" column (about the antero-posterior
    /// axis, ISB X; see the crate docs for the evidence).
    pub r_sag: f64,
    /// Radius of gyration / length, de Leva's "transverse" column (about the medio-lateral
    /// flexion axis, ISB Z).
    pub r_trans: f64,
    /// Radius of gyration / length, "longitudinal" column (about the long axis, ISB Y).
    pub r_long: f64,
    /// Mean segment length of de Leva's reference subject (m).
    pub length_m: f64,
}

/// de Leva's reference ("mean") subject of one sex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DeLevaSubject {
    pub mass_kg: f64,
    pub stature_m: f64,
    pub upper_arm: DeLevaRow,
    pub forearm: DeLevaRow,
    pub hand: DeLevaRow,
    /// "Upper trunk" SUPR–XYPH (suprasternale = IJ to xiphion = PX).
    pub upper_trunk: DeLevaRow,
}

/// de Leva P. (1996) J Biomech 29(9):1223–1230, Table 4, males.
/// Fractions: BMClab `BSPmale_ZdeLeva.txt` = `BSP_ZdeLeva.txt` "M" columns (percent).
/// Lengths, mass, stature: de Leva Table 4 as retyped in R. Gurchiek's `deleva.m` (2018).
pub(crate) const DE_LEVA_MALE: DeLevaSubject = DeLevaSubject {
    mass_kg: 73.0,    // de Leva 1996 Table 4 header (mean male, Zatsiorsky et al. 1990)
    stature_m: 1.741, // de Leva 1996 Table 4 header
    // UpperArm SJC–EJC: 2.71 % / 57.72 % / 28.5 / 26.9 / 15.8 ; 281.7 mm
    upper_arm: DeLevaRow {
        mass: 0.0271,
        com: 0.5772,
        r_sag: 0.285,
        r_trans: 0.269,
        r_long: 0.158,
        length_m: 0.2817,
    },
    // Forearm EJC–WJC: 1.62 % / 45.74 % / 27.6 / 26.5 / 12.1 ; 268.9 mm
    forearm: DeLevaRow {
        mass: 0.0162,
        com: 0.4574,
        r_sag: 0.276,
        r_trans: 0.265,
        r_long: 0.121,
        length_m: 0.2689,
    },
    // Hand WJC–MET3: 0.61 % / 79.00 % / 62.8 / 51.3 / 40.1 ; 86.2 mm
    hand: DeLevaRow {
        mass: 0.0061,
        com: 0.7900,
        r_sag: 0.628,
        r_trans: 0.513,
        r_long: 0.401,
        length_m: 0.0862,
    },
    // UpperTrunk SUPR–XYPH: 15.96 % / 29.99 % / 71.6 / 45.4 / 65.9 ; 170.7 mm
    upper_trunk: DeLevaRow {
        mass: 0.1596,
        com: 0.2999,
        r_sag: 0.716,
        r_trans: 0.454,
        r_long: 0.659,
        length_m: 0.1707,
    },
};

/// de Leva P. (1996) Table 4, females. Same sources as [`DE_LEVA_MALE`]
/// (`BSPfemale_ZdeLeva.txt` = `BSP_ZdeLeva.txt` "F" columns).
pub(crate) const DE_LEVA_FEMALE: DeLevaSubject = DeLevaSubject {
    mass_kg: 61.9,
    stature_m: 1.735,
    // UpperArm SJC–EJC: 2.55 % / 57.54 % / 27.8 / 26.0 / 14.8 ; 275.1 mm
    upper_arm: DeLevaRow {
        mass: 0.0255,
        com: 0.5754,
        r_sag: 0.278,
        r_trans: 0.260,
        r_long: 0.148,
        length_m: 0.2751,
    },
    // Forearm EJC–WJC: 1.38 % / 45.59 % / 26.1 / 25.7 / 9.4 ; 264.3 mm
    forearm: DeLevaRow {
        mass: 0.0138,
        com: 0.4559,
        r_sag: 0.261,
        r_trans: 0.257,
        r_long: 0.094,
        length_m: 0.2643,
    },
    // Hand WJC–MET3: 0.56 % / 74.74 % / 53.1 / 45.4 / 33.5 ; 78.0 mm
    hand: DeLevaRow {
        mass: 0.0056,
        com: 0.7474,
        r_sag: 0.531,
        r_trans: 0.454,
        r_long: 0.335,
        length_m: 0.0780,
    },
    // UpperTrunk SUPR–XYPH: 15.45 % / 20.77 % / 74.6 / 50.2 / 71.8 ; 142.5 mm
    upper_trunk: DeLevaRow {
        mass: 0.1545,
        com: 0.2077,
        r_sag: 0.746,
        r_trans: 0.502,
        r_long: 0.718,
        length_m: 0.1425,
    },
};

/// de Leva's reference subject for a sex.
pub(crate) fn de_leva(sex: Sex) -> &'static DeLevaSubject {
    match sex {
        Sex::Male => &DE_LEVA_MALE,
        Sex::Female => &DE_LEVA_FEMALE,
    }
}

/// A multiple linear regression y = b0 + b1·M + b2·H (M in kg, H in cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Regression {
    pub b0: f64,
    pub b1: f64,
    pub b2: f64,
}

impl Regression {
    pub(crate) const fn new(b0: f64, b1: f64, b2: f64) -> Self {
        Self { b0, b1, b2 }
    }
    /// Evaluate at body mass `m_kg` (kg) and stature `h_cm` (cm).
    pub(crate) fn eval(&self, m_kg: f64, h_cm: f64) -> f64 {
        self.b0 + self.b1 * m_kg + self.b2 * h_cm
    }
}

/// Zatsiorsky & Seluyanov (1983) regressions of one segment (100 adult males).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ZsSegment {
    /// Segment mass (kg).
    pub mass: Regression,
    /// Principal moment about the antero-posterior axis, ISB X (kg·cm²).
    pub i_ap: Regression,
    /// Principal moment about the medio-lateral (flexion) axis, ISB Z (kg·cm²).
    pub i_ml: Regression,
    /// Principal moment about the longitudinal axis, ISB Y (kg·cm²).
    pub i_long: Regression,
}

/// Zatsiorsky V., Seluyanov V. (1983) The mass and inertia characteristics of the main segments
/// of the human body. In Matsui H., Kobayashi K. (eds) Biomechanics VIII-B, Human Kinetics,
/// pp. 1152–1159; reproduced in Zatsiorsky (2002) Kinetics of Human Motion, ch. 4.
/// Coefficients retyped from W. Robertson's `body-segment-param` repository
/// (`data/regr-mass-height/zats2-M-mass.csv`, `data/zats-tables/zats2-male-moi-ap.csv`,
/// `zats2-male-moi-ml.csv`, `data/zatz-tables/zatz2-male-moi-si.csv`, rows foot, shank, thigh,
/// hand, forearm, arm, head, upper/middle/lower trunk); the row order and the head row were
/// checked against the AIST Human Body Properties Database page on this paper
/// (head mass 1.296 + 0.0171·M + 0.0143·H; head inertia −78 + 1.171·M + 1.519·H), and every
/// segment below against de Leva's Table 4 at the mean subject (tests `zs_*`).
pub(crate) const ZS_UPPER_ARM: ZsSegment = ZsSegment {
    mass: Regression::new(0.250, 0.03012, -0.0027),
    i_ap: Regression::new(-250.7, 1.56, 1.512),
    i_ml: Regression::new(-232.0, 1.525, 1.343),
    i_long: Regression::new(-16.9, 0.662, 0.0435),
};
/// Forearm, same source as [`ZS_UPPER_ARM`].
pub(crate) const ZS_FOREARM: ZsSegment = ZsSegment {
    mass: Regression::new(0.3185, 0.01445, -0.00114),
    i_ap: Regression::new(-64.0, 0.95, 0.34),
    i_ml: Regression::new(-67.9, 0.855, 0.376),
    i_long: Regression::new(5.66, 0.306, -0.088),
};
/// Hand, same source as [`ZS_UPPER_ARM`].
pub(crate) const ZS_HAND: ZsSegment = ZsSegment {
    mass: Regression::new(-0.1165, 0.0036, 0.00175),
    i_ap: Regression::new(-19.5, 0.17, 0.116),
    i_ml: Regression::new(-13.68, 0.088, 0.092),
    i_long: Regression::new(-6.26, 0.0762, 0.0347),
};
/// Upper trunk (used for the thorax), same source as [`ZS_UPPER_ARM`].
pub(crate) const ZS_UPPER_TRUNK: ZsSegment = ZsSegment {
    mass: Regression::new(8.2144, 0.1862, -0.0584),
    i_ap: Regression::new(81.2, 36.73, -5.97),
    i_ml: Regression::new(367.0, 18.3, -5.73),
    i_long: Regression::new(561.0, 36.03, -9.98),
};

/// One row of Dumas, Chèze & Verriest (2007) Table 2 (right side, segment coordinate system
/// with origin at the proximal joint centre, X anterior, Y proximal, Z right).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DumasRow {
    /// Mean segment length of the sample (m).
    pub length_m: f64,
    /// Segment mass / body mass.
    pub mass: f64,
    /// COM / segment length (x, y, z).
    pub com: [f64; 3],
    /// Radii of gyration / length about x, y, z.
    pub r: [f64; 3],
    /// Products: (|r| / length, sign) for xy, xz, yz; the sign is −1 where the paper prints
    /// "i" (the CSV's `j` suffix: an imaginary radius, i.e. a negative tensor entry).
    pub r_prod: [(f64, f64); 3],
}

/// Shorthand for a real (positive) product radius.
const fn p(r: f64) -> (f64, f64) {
    (r, 1.0)
}
/// Shorthand for an imaginary product radius ("i" in the paper, `j` in the CSV).
const fn n(r: f64) -> (f64, f64) {
    (r, -1.0)
}

/// Dumas R., Chèze L., Verriest J.-P. (2007) Adjustments to McConville et al. and Young et al.
/// body segment inertial parameters. J Biomech 40(3):543–553, Table 2; retyped from
/// kineticstoolkit `data/anthropometrics/dumas_2007.csv` (commit 222495e) and checked against
/// the table in kineticstoolkit's `anthropometrics.py` (2025) and the numbers in J. Wojtusch's
/// HuMoD `SubjectParameterEstimation.m`.
pub(crate) struct DumasSubject {
    pub arm: DumasRow,
    pub forearm: DumasRow,
    pub hand: DumasRow,
    /// "AltThorax": origin suprasternale (IJ), length IJ → C7/T1 joint centre.
    pub thorax_ij: DumasRow,
}

/// Dumas et al. (2007), males (McConville et al. 1980 sample).
pub(crate) const DUMAS_MALE: DumasSubject = DumasSubject {
    // Arm GH→EJC, M: 0.271, 0.024, (0.017, −0.452, −0.026), (0.31, 0.14, 0.32), 0.06, 0.05, 0.02
    arm: DumasRow {
        length_m: 0.271,
        mass: 0.024,
        com: [0.017, -0.452, -0.026],
        r: [0.31, 0.14, 0.32],
        r_prod: [p(0.06), p(0.05), p(0.02)],
    },
    // Forearm EJC→WJC, M: 0.253, 0.017, (0.010, −0.417, 0.014), (0.28, 0.11, 0.27), 0.03, 0.02, 0.08j
    forearm: DumasRow {
        length_m: 0.253,
        mass: 0.017,
        com: [0.010, -0.417, 0.014],
        r: [0.28, 0.11, 0.27],
        r_prod: [p(0.03), p(0.02), n(0.08)],
    },
    // Hand WJC→mid(MH2,MH5), M: 0.080, 0.006, (0.082, −0.839, 0.074), (0.61, 0.38, 0.56), 0.22, 0.15, 0.20j
    hand: DumasRow {
        length_m: 0.080,
        mass: 0.006,
        com: [0.082, -0.839, 0.074],
        r: [0.61, 0.38, 0.56],
        r_prod: [p(0.22), p(0.15), n(0.20)],
    },
    // AltThorax IJ→C7T1, M: 0.139, 0.333, (−0.456, −1.121, −0.008), (0.93, 0.85, 0.96), 0.62, 0.07, 0.13j
    thorax_ij: DumasRow {
        length_m: 0.139,
        mass: 0.333,
        com: [-0.456, -1.121, -0.008],
        r: [0.93, 0.85, 0.96],
        r_prod: [p(0.62), p(0.07), n(0.13)],
    },
};

/// Dumas et al. (2007), females (Young et al. 1983 sample).
pub(crate) const DUMAS_FEMALE: DumasSubject = DumasSubject {
    // Arm, F: 0.243, 0.022, (−0.073, −0.454, −0.028), (0.33, 0.17, 0.33), 0.03, 0.05j, 0.14
    arm: DumasRow {
        length_m: 0.243,
        mass: 0.022,
        com: [-0.073, -0.454, -0.028],
        r: [0.33, 0.17, 0.33],
        r_prod: [p(0.03), n(0.05), p(0.14)],
    },
    // Forearm, F: 0.247, 0.013, (0.021, −0.411, 0.019), (0.26, 0.14, 0.25), 0.10, 0.04, 0.13j
    forearm: DumasRow {
        length_m: 0.247,
        mass: 0.013,
        com: [0.021, -0.411, 0.019],
        r: [0.26, 0.14, 0.25],
        r_prod: [p(0.10), p(0.04), n(0.13)],
    },
    // Hand, F: 0.071, 0.005, (0.077, −0.768, 0.048), (0.63, 0.43, 0.58), 0.29, 0.23, 0.28j
    hand: DumasRow {
        length_m: 0.071,
        mass: 0.005,
        com: [0.077, -0.768, 0.048],
        r: [0.63, 0.43, 0.58],
        r_prod: [p(0.29), p(0.23), n(0.28)],
    },
    // AltThorax, F: 0.125, 0.304, (−0.411, −1.173, −0.019), (0.98, 0.93, 0.98), 0.76, 0.16, 0.19j
    thorax_ij: DumasRow {
        length_m: 0.125,
        mass: 0.304,
        com: [-0.411, -1.173, -0.019],
        r: [0.98, 0.93, 0.98],
        r_prod: [p(0.76), p(0.16), n(0.19)],
    },
};

/// Dumas et al. (2007) rows for a sex.
pub(crate) fn dumas(sex: Sex) -> &'static DumasSubject {
    match sex {
        Sex::Male => &DUMAS_MALE,
        Sex::Female => &DUMAS_FEMALE,
    }
}

/// One row of Dempster's (1955) segment table as Winter tabulates it (*Biomechanics and Motor
/// Control of Human Movement*, 4th ed. 2009, Table 4.1): fractions of body mass and of segment
/// length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DempsterRow {
    /// Segment mass / body mass.
    pub mass: f64,
    /// COM distance from the proximal end / segment length.
    pub com: f64,
    /// Radius of gyration about the COM / segment length.
    pub r_com: f64,
    /// Radius of gyration about the proximal end / segment length (the column Plug-in Gait
    /// takes about the COM).
    pub r_proximal: f64,
}

/// Winter (2009) Table 4.1, "Upper arm" (glenohumeral axis / elbow axis). Checked against
/// BMClab `BSP_DempsterWinter.txt` and pyCGM2 4.2 `bodySegmentParameters.Bsp.TABLE`.
pub(crate) const DEMPSTER_UPPER_ARM: DempsterRow = DempsterRow {
    mass: 0.028,
    com: 0.436,
    r_com: 0.322,
    r_proximal: 0.542,
};

/// Winter (2009) Table 4.1, "Forearm" (elbow axis / ulnar styloid). Same checks.
pub(crate) const DEMPSTER_FOREARM: DempsterRow = DempsterRow {
    mass: 0.016,
    com: 0.430,
    r_com: 0.303,
    r_proximal: 0.526,
};

/// Winter (2009) Table 4.1, "Hand" (wrist axis / knuckle II of the middle finger). Same checks.
pub(crate) const DEMPSTER_HAND: DempsterRow = DempsterRow {
    mass: 0.006,
    com: 0.506,
    r_com: 0.297,
    r_proximal: 0.587,
};

/// Dempster's hand length (wrist axis → knuckle II) per model hand length (wrist centre → the
/// metacarpal heads: Plug-in Gait's WJC → HO, the marker model's WJC → mid(MH2, MH5)), as
/// Plug-in Gait takes it: its hand runs WJC → 2·(HO − WJC) (Nexus's `HNO`) and knuckle II lies
/// at 0.75 of that (pyCGM2 4.2 `cgm.py::_hand_Anatomicalcalibrate`, "Knuckle_II_Proportion").
pub(crate) const DEMPSTER_HAND_LENGTH_RATIO: f64 = 2.0 * 0.75;
