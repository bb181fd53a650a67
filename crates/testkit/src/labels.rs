//! The hand-written label maps of the shared recordings (`model name`, `file label`), as the
//! tests of the library and of the command line give them to a subject file's `[labels]`.

/// pyomeca's box-handling trial (`data/pyomeca/markers_analogs.c3d`; IRSST, Vicon): thorax,
/// right clavicle, scapula, upper arm, forearm and hand.
pub const PYOMECA: [(&str, &str); 33] = [
    ("IJ", "STER"),
    ("PX", "XIPH"),
    ("C7", "T1"),
    ("T8", "T10"),
    ("TH1", "STERr"),
    ("TH2", "STERl"),
    ("RSC", "CLAV_SC"),
    ("RAC", "CLAV_AC"),
    ("RCL1", "CLAVm"),
    ("RCL2", "CLAV_ant"),
    ("RCL3", "CLAV_post"),
    ("RCL4", "CLAVl"),
    ("RSHA", "ACRO_tip"),
    ("RSHP", "SCAP_AA"),
    ("REL", "EPICl"),
    ("REM", "EPICm"),
    ("RUA1", "ARMl"),
    ("RUA2", "ARMm"),
    ("RUA3", "ARMp_up"),
    ("RUA4", "ARMp_do"),
    ("RUA5", "DELT"),
    ("RRS", "STYLr"),
    ("RUS", "STYLu"),
    ("RFA1", "LARMm"),
    ("RFA2", "LARMl"),
    ("RFA3", "LARM_elb"),
    ("RFA4", "LARM_ant"),
    ("RFA5", "STYLr_up"),
    ("RMH2", "INDEX"),
    ("RMH5", "LASTC"),
    ("RHA1", "MEDH"),
    ("RHA2", "LATH"),
    ("RHA3", "WRIST"),
];

/// kineticstoolkit's racing wheelchair (`data/kineticstoolkit/kinematics_racing_*.c3d`;
/// OptiTrack): the right acromion, epicondyles, styloids and the arm and forearm clusters.
pub const RACING: [(&str, &str); 11] = [
    ("RGH", "AcromionR"),
    ("REL", "LateralEpicondyleR"),
    ("REM", "MedialEpicondyleR"),
    ("RRS", "RadialStyloidR"),
    ("RUS", "UlnarStyloidR"),
    ("RUA1", "ArmR1"),
    ("RUA2", "ArmR2"),
    ("RUA3", "ArmR3"),
    ("RFA1", "ForearmR1"),
    ("RFA2", "ForearmR2"),
    ("RFA3", "ForearmR3"),
];

/// The fei-nta wheelchair propulsion (`data/fei-nta-wheelchair-propulsion/trial-03/wc3.trc`):
/// the right acromion as the shoulder centre, the upper-arm cluster, the epicondyles and the
/// third and fifth metacarpals.
pub const WHEELCHAIR: [(&str, &str); 9] = [
    ("RGH", "RAC"),
    ("RUA1", "RAS"),
    ("RUA2", "RPS"),
    ("RUA3", "RAI"),
    ("RUA4", "RPI"),
    ("REL", "RLE"),
    ("REM", "RME"),
    ("RMH2", "R3M"),
    ("RMH5", "R5M"),
];

/// `map` as a subject file's `[labels]` table: the header line, then `NAME = "label"` a line.
pub fn toml(map: &[(&str, &str)]) -> String {
    let mut s = String::from("[labels]\n");
    for (name, label) in map {
        s += &format!("{name} = \"{label}\"\n");
    }
    s
}
