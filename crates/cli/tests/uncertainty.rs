//! `armdyn analyze --uncertainty N`: the band files, seeded reproducibility from the command
//! line, and the band around the nominal load column.

use std::process::Command;

fn armdyn(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armdyn"))
        .args(args)
        .output()
        .expect("run armdyn")
}

#[test]
fn analyze_writes_seeded_uncertainty_bands() {
    let dir = std::env::temp_dir().join(format!("armdyn-cli-mc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let o = armdyn(&["synth", "--out", d]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = |out: &str, seed: &str| {
        let o = armdyn(&[
            "analyze",
            "--subject",
            &format!("{d}/subject.toml"),
            "--static",
            &format!("{d}/static.c3d"),
            &format!("{d}/dynamic.c3d"),
            "--out",
            &format!("{d}/{out}"),
            "--uncertainty",
            "40",
            "--uncertainty-seed",
            seed,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let stdout = run("a", "3");
    assert!(stdout.contains("40 Monte Carlo draws (seed 3"), "{stdout}");
    assert!(
        stdout.contains("shoulder: moment spread dominated by"),
        "{stdout}"
    );
    run("b", "3");
    let read = |p: &str| std::fs::read_to_string(dir.join(p)).unwrap();
    assert_eq!(read("a/dynamic_mc.csv"), read("b/dynamic_mc.csv"));
    // Every load column has its three band columns; the band holds its mean.
    let mut r = csv::Reader::from_path(dir.join("a/dynamic_mc.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    assert_eq!(h.len(), 1 + 36 * 3);
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (m, lo, hi) = (
        col("r_shoulder_moment_fe_Nm_mc_mean"),
        col("r_shoulder_moment_fe_Nm_mc_lo"),
        col("r_shoulder_moment_fe_Nm_mc_hi"),
    );
    let mut rows = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let v = |i: usize| rec[i].parse::<f64>().unwrap();
        assert!(v(lo) <= v(m) && v(m) <= v(hi), "{rec:?}");
        rows += 1;
    }
    assert_eq!(rows, 551);
    let json: serde_json::Value = serde_json::from_str(&read("a/dynamic_mc.json")).unwrap();
    assert_eq!(json["draws"], 40);
    assert_eq!(json["joints"].as_array().unwrap().len(), 3);
    let _ = std::fs::remove_dir_all(&dir);
}
