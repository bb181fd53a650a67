//! Plug-in Gait upper body as a user runs it: `armdyn init` on kineticstoolkit's tennis
//! serve (Vicon's PiG names with a `Derrick:` prefix, OptiTrack, no PROCESSING group), the
//! measurements filled in, then `armdyn analyze` on the serve and on its `_nan` variant
//! (RSHO missing in 145 frames). Skipped, with a message, without the shared data.

use crate::common::armdyn;
use armdyn_testkit::{data, range_of, s, stderr};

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
        // One warning for the three segments the missing RSHO leaves without a pose.
        err.contains("kinematics_tennis_serve_nan.c3d: r upper arm, forearm, hand: poses 'Plug-in Gait r upper arm (RSHO RELB RWRA RWRB)', 'Plug-in Gait r forearm (RSHO RELB RWRA RWRB)', 'Plug-in Gait r hand (RSHO RELB RWRA RWRB RFIN)' missing in frames 661–702")
            && err.contains("marker Derrick:RSHO missing"),
        "{err}"
    );
    let nan_csv = out.join("kinematics_tennis_serve_nan.csv");
    let (a, b, _) = range_of(&nan_csv, "l_elbow_angle_fe_deg");
    assert!(a > 34.0 && b < 134.0, "the left arm is untouched: {a}..{b}");
}

/// RMS over the frames both give of |ours| − |Nexus's|, as a percentage of Nexus's peak |·|.
fn rms_of_peak(ours: &[[f64; 3]], theirs: &[[f64; 3]]) -> f64 {
    let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let (mut sum, mut n, mut peak) = (0.0, 0usize, 0.0f64);
    for (a, b) in ours.iter().zip(theirs) {
        let (a, b) = (norm(a), norm(b));
        if a.is_finite() && b.is_finite() {
            sum += (a - b).powi(2);
            n += 1;
            peak = peak.max(b);
        }
    }
    assert!(n > 300, "{n} frames compared");
    100.0 * (sum / n as f64).sqrt() / peak
}

/// Vicon Nexus's own Plug-in Gait kinetics, stored in the pyCGM recording (subject "Test",
/// 85 kg; 323 frames at 120 Hz): `armdyn init` on its static, the marker diameter (Nexus's
/// 14 mm, not in its PROCESSING group) filled in, and the three settings the guide gives to
/// reproduce Nexus — `bsp = "dempster-plug-in-gait"`, `lowpass_hz = 0` and
/// `per_frame_lengths = true` — then `analyze`. The joint forces (N/kg × 85) and moments
/// (N·mm/kg × 85 / 1000) Nexus wrote as points are compared by magnitude (Nexus gives them in
/// its own segment axes, armdyn's CSV in the lab's), per joint and side, as RMS of the
/// difference over Nexus's peak. Without `per_frame_lengths` (one median length per segment)
/// the wrists differ most: the hand's WJC–HO distance varies by ±6 % (left) in the trial.
#[test]
fn nexus_kinetics_are_reproduced() {
    let dir = armdyn_testkit::shared().join("data-labs/pycgm");
    let (stat, trial) = (dir.join("Static_trial.c3d"), dir.join("Movement_trial.c3d"));
    if !trial.is_file() || !stat.is_file() {
        eprintln!("skipped: {} is not here", trial.display());
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let proposed = tmp.path().join("test.toml");
    let o = armdyn(&[
        "init",
        "--static",
        s(&stat),
        "--mass",
        "85",
        "--height",
        "1.679",
        "--sex",
        "male",
        "--out",
        s(&proposed),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&proposed).unwrap();
    assert!(text.contains("preset = \"plug-in-gait-upper\""), "{text}");
    assert!(text.contains("r_elbow_width_mm = 92.0"), "{text}");
    let c3d = armdyn_c3d::read_file(&trial, &Default::default()).unwrap();
    let p = &c3d.points;
    let nexus = |name: &str, scale: f64| -> Vec<[f64; 3]> {
        let i = p.index_of(name).unwrap_or_else(|| panic!("{name}"));
        (0..p.frame_count)
            .map(|k| [p.x(i)[k] * scale, p.y(i)[k] * scale, p.z(i)[k] * scale])
            .collect()
    };
    let mass = 85.0;
    // Tolerances (RMS of peak, %) just above the measured agreement, per side: (force, moment)
    // at the shoulder, elbow, wrist. Per-frame lengths: forces 0.01 % everywhere, moments
    // r 0.04 / 0.12 / 0.27, l 0.05 / 0.13 / 0.27. Median lengths: forces r 0.23 / 0.19 / 0.51,
    // l 0.15 / 0.40 / 1.14, moments r 0.09 / 0.19 / 0.87, l 0.18 / 0.29 / 1.06. (De Leva
    // with the default 6 Hz filter: 1.6–1.9 % and 3.0–5.7 %.)
    for (per_frame, r_tols, l_tols) in [
        (
            true,
            [(0.05, 0.08), (0.05, 0.2), (0.05, 0.35)],
            [(0.05, 0.08), (0.05, 0.2), (0.05, 0.35)],
        ),
        (
            false,
            [(0.3, 0.15), (0.25, 0.25), (0.6, 1.0)],
            [(0.2, 0.25), (0.45, 0.35), (1.2, 1.15)],
        ),
    ] {
        let filled = text
            .replace(
                "# marker_diameter_mm = FILL_IN",
                "marker_diameter_mm = 14.0",
            )
            .replace("# bsp = \"de-leva\"", "bsp = \"dempster-plug-in-gait\"")
            .replace("# lowpass_hz = 6.0", "lowpass_hz = 0.0")
            .replace(
                "[plug_in_gait]\n",
                &format!("[plug_in_gait]\nper_frame_lengths = {per_frame}\n"),
            );
        assert_eq!(filled.matches(" = 14.0\n").count(), 1, "{filled}");
        assert!(
            filled.contains("\nbsp = \"dempster-plug-in-gait\""),
            "{filled}"
        );
        assert!(filled.contains("\nlowpass_hz = 0.0"), "{filled}");
        assert!(
            filled.contains(&format!("\nper_frame_lengths = {per_frame}")),
            "{filled}"
        );
        std::fs::write(&proposed, &filled).unwrap();
        let out = tmp.path().join(format!("out-{per_frame}"));
        let o = armdyn(&[
            "analyze",
            "--subject",
            s(&proposed),
            "--out",
            s(&out),
            "--no-report",
            s(&trial),
        ]);
        let e = stderr(&o);
        assert!(o.status.success(), "{e}");
        // The four force platforms' reader notices (ORIGIN z) concern no arm analysis: not
        // printed (they were, twice: for the posed model and for the trial). The poses'
        // construction is a note, printed once per arm.
        assert!(!e.contains("force platform"), "{e}");
        for side in ["r", "l"] {
            let posed = format!("{side} segments posed from Plug-in Gait's construction");
            assert_eq!(
                e.lines()
                    .filter(|l| l.starts_with("note: ") && l.contains(&posed))
                    .count(),
                1,
                "{e}"
            );
        }
        let mut csv = csv::Reader::from_path(out.join("Movement_trial.csv")).unwrap();
        let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<Vec<f64>> = csv
            .records()
            .map(|r| {
                r.unwrap()
                    .iter()
                    .map(|c| c.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        assert_eq!(rows.len(), 323);
        let ours = |name: &str, unit: &str| -> Vec<[f64; 3]> {
            let col = |c: &str| {
                let name = format!("{name}_{c}_{unit}");
                header
                    .iter()
                    .position(|h| *h == name)
                    .unwrap_or_else(|| panic!("{name}"))
            };
            let (x, y, z) = (col("x"), col("y"), col("z"));
            rows.iter().map(|r| [r[x], r[y], r[z]]).collect()
        };
        let mut measured = Vec::new();
        for (side, prefix, tols) in [("r", "R", r_tols), ("l", "L", l_tols)] {
            for ((joint, name), (force_tol, moment_tol)) in [
                ("shoulder", "Shoulder"),
                ("elbow", "Elbow"),
                ("wrist", "Wrist"),
            ]
            .into_iter()
            .zip(tols)
            {
                let f = rms_of_peak(
                    &ours(&format!("{side}_{joint}_force"), "N"),
                    &nexus(&format!("{prefix}{name}Force"), mass),
                );
                let m = rms_of_peak(
                    &ours(&format!("{side}_{joint}_moment"), "Nm"),
                    &nexus(&format!("{prefix}{name}Moment"), mass / 1000.0),
                );
                measured.push(format!("{side} {joint}: force {f:.3} %, moment {m:.3} %"));
                assert!(
                    f < force_tol && m < moment_tol,
                    "per_frame_lengths = {per_frame}: {measured:#?}"
                );
            }
        }
        eprintln!(
            "agreement with Nexus (RMS of peak), per_frame_lengths = {per_frame}: {measured:#?}"
        );
    }
}
