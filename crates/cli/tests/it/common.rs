//! What the command-line tests on real recordings share: the binary, the shared data, the
//! pyomeca label map.

use std::path::PathBuf;
use std::process::{Command, Output};

pub fn armdyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armdyn"))
        .args(args)
        .output()
        .expect("run armdyn")
}

pub fn shared() -> PathBuf {
    std::env::var_os("ARMDYN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")))
}

/// The data file, or `None` (with a message) when the shared data are not there.
pub fn data(path: &str) -> Option<PathBuf> {
    let p = shared().join("data").join(path);
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("skipped: {} is not here", p.display());
        None
    }
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The pyomeca box-handling trial's label map (IRSST, Vicon).
pub const PYOMECA: &str = r#"
id = "P"
mass_kg = 60
height_m = 1.65
sex = "female"
[labels]
IJ = "STER"
PX = "XIPH"
C7 = "T1"
T8 = "T10"
TH1 = "STERr"
TH2 = "STERl"
RSC = "CLAV_SC"
RAC = "CLAV_AC"
RCL1 = "CLAVm"
RCL2 = "CLAV_ant"
RCL3 = "CLAV_post"
RCL4 = "CLAVl"
RSHA = "ACRO_tip"
RSHP = "SCAP_AA"
REL = "EPICl"
REM = "EPICm"
RUA1 = "ARMl"
RUA2 = "ARMm"
RUA3 = "ARMp_up"
RUA4 = "ARMp_do"
RUA5 = "DELT"
RRS = "STYLr"
RUS = "STYLu"
RFA1 = "LARMm"
RFA2 = "LARMl"
RFA3 = "LARM_elb"
RFA4 = "LARM_ant"
RFA5 = "STYLr_up"
RMH2 = "INDEX"
RMH5 = "LASTC"
RHA1 = "MEDH"
RHA2 = "LATH"
RHA3 = "WRIST"
"#;

/// The subject file of docs/guide.md §7 (markerless poses), as the guide gives it.
#[allow(dead_code)]
pub fn guide_poses_subject() -> String {
    let guide =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/guide.md"))
            .unwrap();
    let section = guide
        .split("## 7. Markerless poses")
        .nth(1)
        .expect("the guide's markerless section");
    let block = section.split("```toml\n").nth(1).unwrap();
    block.split("```").next().unwrap().to_string()
}

/// Minimum, maximum and count of the finite values of column `name` of an output CSV.
pub fn range_of(csv: &std::path::Path, name: &str) -> (f64, f64, usize) {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let i = r
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    r.records()
        .filter_map(|rec| rec.unwrap()[i].parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY, 0), |(a, b, n), v| {
            (a.min(v), b.max(v), n + 1)
        })
}
