//! Plug-in Gait upper body as a user runs it: `armdyn init` on kineticstoolkit's tennis
//! serve (Vicon's PiG names with a `Derrick:` prefix, OptiTrack, no PROCESSING group), the
//! measurements filled in, then `armdyn analyze` on the serve and on its `_nan` variant
//! (RSHO missing in 145 frames). Skipped, with a message, without the shared data.

use std::path::Path;

#[allow(dead_code)]
mod common;
use common::{armdyn, data, range_of, stderr};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The measurements the user fills in (those of crates/armdyn/dev/pycgm2_pig).
const MEASURED: [(&str, &str); 9] = [
    ("marker_diameter_mm", "14.0"),
    ("r_shoulder_offset_mm", "50.0"),
    ("r_elbow_width_mm", "75.0"),
    ("r_wrist_width_mm", "55.0"),
    ("r_hand_thickness_mm", "30.0"),
    ("l_shoulder_offset_mm", "50.0"),
    ("l_elbow_width_mm", "75.0"),
    ("l_wrist_width_mm", "55.0"),
    ("l_hand_thickness_mm", "30.0"),
];

#[test]
fn init_then_analyze_the_tennis_serve() {
    let (Some(serve), Some(nan)) = (
        data("kineticstoolkit/kinematics_tennis_serve.c3d"),
        data("kineticstoolkit/kinematics_tennis_serve_nan.c3d"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let proposed = dir.path().join("derrick.toml");
    let o = armdyn(&[
        "init",
        "--static",
        s(&serve),
        "--mass",
        "75",
        "--height",
        "1.80",
        "--sex",
        "male",
        "--out",
        s(&proposed),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("fill in plug_in_gait.marker_diameter_mm") && !err.contains("--mass"),
        "{err}"
    );
    let text = std::fs::read_to_string(&proposed).unwrap();
    assert!(text.contains("preset = \"plug-in-gait-upper\""), "{text}");
    assert!(text.contains("sides = [\"r\", \"l\"]"), "{text}");
    assert!(text.contains("# r_elbow_width_mm = FILL_IN"), "{text}");
    // As the file stands, analyze refuses it, naming the first measurement to fill in.
    let out = dir.path().join("out");
    let o = armdyn(&[
        "analyze",
        "--subject",
        s(&proposed),
        "--out",
        s(&out),
        s(&serve),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("plug_in_gait.marker_diameter_mm"),
        "{}",
        stderr(&o)
    );
    // The user fills in the FILL_IN lines of [plug_in_gait].
    let mut filled = text.clone();
    for (k, v) in MEASURED {
        filled = filled.replace(&format!("# {k} = FILL_IN"), &format!("{k} = {v}"));
    }
    std::fs::write(&proposed, &filled).unwrap();
    let o = armdyn(&[
        "analyze",
        "--subject",
        s(&proposed),
        "--out",
        s(&out),
        "--no-report",
        s(&serve),
        s(&nan),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    // Physiological ranges (measured 25.5–122.1° right, 35.2–132.2° left after the 6 Hz
    // filter; pyCGM2, unfiltered: 28.5–122.2°, 35.2–131.8°); the elbow is flexion only, as
    // Plug-in Gait's is; shoulder angles stay principal (no winding turns).
    let csv = out.join("kinematics_tennis_serve.csv");
    for (side, lo, hi) in [("r", 24.0, 124.0), ("l", 34.0, 134.0)] {
        let (a, b, _) = range_of(&csv, &format!("{side}_elbow_angle_fe_deg"));
        assert!(a > lo && b < hi, "{side} elbow {a}..{b}");
        for c in ["aa", "rot"] {
            let (a, b, _) = range_of(&csv, &format!("{side}_elbow_angle_{c}_deg"));
            assert!(a > -1e-3 && b < 1e-3, "{side} elbow {c} {a}..{b}");
        }
        for c in ["fe", "aa", "rot"] {
            let (a, b, _) = range_of(&csv, &format!("{side}_shoulder_angle_{c}_deg"));
            assert!(a >= -180.0 && b <= 180.0, "{side} shoulder {c} {a}..{b}");
        }
    }
    // The warnings the data deserve: no sensor; the right arm's marker spikes in each
    // serve's fast phase; the _nan trial's RSHO gaps, each named with its frames.
    assert!(err.contains("no [sensor]"), "{err}");
    assert!(
        err.contains("r shoulder: the moment magnitude spikes"),
        "{err}"
    );
    assert!(
        err.contains("kinematics_tennis_serve_nan.c3d: r upper arm: pose 'Plug-in Gait r upper arm (RSHO RELB RWRA RWRB)' missing in frames 661–702")
            && err.contains("marker Derrick:RSHO missing"),
        "{err}"
    );
    let nan_csv = out.join("kinematics_tennis_serve_nan.csv");
    let (a, b, _) = range_of(&nan_csv, "l_elbow_angle_fe_deg");
    assert!(a > 34.0 && b < 134.0, "the left arm is untouched: {a}..{b}");
}
