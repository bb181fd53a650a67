//! Files and resources (issue 12), end to end through the real binary: planted links, inputs
//! named like outputs, concurrent runs into one folder, `kill -9` then a rerun, a full disk,
//! special files as inputs, the permutation and allocation bombs, and messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{BIN, armdyn, assert_user_error, synth};
use armdyn_testkit::{fresh_dir, s, stderr, stdout};

const TEMP_PREFIX: &str = ".armdyn-tmp.";

/// A tiny virtual lab (151 frames) in `dir`: static.c3d, dynamic.c3d, subject.toml, truth.csv.
fn tiny_lab(dir: &Path) {
    let cfg = dir.join("tiny.toml");
    std::fs::write(
        &cfg,
        "duration_s = 1.5\nstatic_s = 0.3\n[sensor]\nrest_s = 0.2\n",
    )
    .unwrap();
    synth(&cfg, dir);
}

fn analyze_args<'a>(
    lab: &'a Path,
    subject: &'a Path,
    trial: &'a Path,
    out: &'a Path,
) -> Vec<String> {
    vec![
        "analyze".into(),
        "--subject".into(),
        s(subject).into(),
        "--static".into(),
        s(&lab.join("static.c3d")).into(),
        s(trial).into(),
        "--out".into(),
        s(out).into(),
    ]
}

fn run(args: &[String]) -> Output {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    armdyn(&a)
}

/// Names in `dir` that are armdyn temporary files or folders.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(TEMP_PREFIX))
                .collect()
        })
        .unwrap_or_default()
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| stdout(&o).trim() == "0")
}

/// Links planted in the output folder (at the outputs' names and at the old predictable
/// temporary names) never make armdyn write through them: the victim outside `--out` keeps
/// its content, and the links are replaced by the results.
#[cfg(unix)]
#[test]
fn planted_links_in_the_output_folder_are_never_followed() {
    let dir = fresh_dir("files-links");
    tiny_lab(&dir);
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious\n").unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // The old names were `.<name>.<pid>-<n>.tmp`: plant every pid near ours, and the targets.
    let me = std::process::id();
    for pid in me..me + 64 {
        for name in ["dynamic.csv", "dynamic.sto", "dynamic.json"] {
            let _ = std::os::unix::fs::symlink(&victim, out.join(format!(".{name}.{pid}-0.tmp")));
        }
    }
    for name in ["dynamic.csv", "dynamic.sto", "dynamic.json"] {
        std::os::unix::fs::symlink(&victim, out.join(name)).unwrap();
    }
    let subject = dir.join("subject.toml");
    let o = run(&analyze_args(
        &dir,
        &subject,
        &dir.join("dynamic.c3d"),
        &out,
    ));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n");
    for name in ["dynamic.csv", "dynamic.sto", "dynamic.json"] {
        let m = std::fs::symlink_metadata(out.join(name)).unwrap();
        assert!(m.is_file(), "{name} is still a link");
    }
    assert!(leftovers(&out).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The escape of the issue across two users: `nobody` can write into the output folder and
/// plants links there to a root-owned file; root's `analyze` and `synth` leave that file
/// untouched. Then `nobody` runs armdyn itself. Needs root and `setpriv`; skipped otherwise.
#[cfg(unix)]
#[test]
fn another_users_planted_links_do_not_redirect_roots_outputs() {
    if !is_root() {
        eprintln!("skipped: needs root to act as two users");
        return;
    }
    let as_nobody = |args: &[&str]| {
        Command::new("setpriv")
            .args(["--reuid=65534", "--regid=65534", "--clear-groups", "--"])
            .args(args)
            .stdin(Stdio::null())
            .output()
    };
    if !as_nobody(&["true"]).is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: setpriv cannot run a command as nobody here");
        return;
    }
    use std::os::unix::fs::PermissionsExt;
    let dir = fresh_dir("files-two-users");
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    tiny_lab(&dir);
    let victim = dir.join("root-owned.txt");
    std::fs::write(&victim, "root's\n").unwrap();
    let out = dir.join("shared-out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o777)).unwrap();
    let me = std::process::id();
    let mut planted = 0;
    for name in [
        "dynamic.csv",
        "dynamic.sto",
        "dynamic.json",
        "truth.csv",
        "static.c3d",
    ] {
        let mut names = vec![name.to_string()];
        for pid in me..me + 32 {
            names.push(format!(".{name}.{pid}-0.tmp"));
            names.push(format!(".{name}.tmp-{pid}"));
        }
        for n in names {
            let o = as_nobody(&["ln", "-s", s(&victim), s(&out.join(&n))]).unwrap();
            assert!(o.status.success(), "{}", stderr(&o));
            planted += 1;
        }
    }
    assert!(planted > 300);
    let subject = dir.join("subject.toml");
    let o = run(&analyze_args(
        &dir,
        &subject,
        &dir.join("dynamic.c3d"),
        &out,
    ));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "root's\n");
    let cfg = dir.join("tiny.toml");
    let o = armdyn(&["synth", "--config", s(&cfg), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "root's\n");
    assert!(
        std::fs::symlink_metadata(out.join("truth.csv"))
            .unwrap()
            .is_file()
    );
    // And armdyn as nobody, into a folder of its own.
    let mine = dir.join("nobody-out");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::set_permissions(&mine, std::fs::Permissions::from_mode(0o777)).unwrap();
    if as_nobody(&[BIN, "--version"]).is_ok_and(|o| o.status.success()) {
        let o = as_nobody(&[BIN, "synth", "--config", s(&cfg), "--out", s(&mine)]).unwrap();
        assert!(o.status.success(), "as nobody: {}", stderr(&o));
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(mine.join("dynamic.c3d")).unwrap();
        assert_eq!(m.uid(), 65534);
        assert!(leftovers(&mine).is_empty());
    } else {
        eprintln!("skipped the run as nobody: the binary is not reachable for it");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A sensor CSV named `{trial}.csv` in the output folder, and a `truth.csv` beside a trial
/// called `truth.c3d`: both would have been overwritten (and a rerun would read its own
/// table as sensor data). Both are refused before anything is written, naming both paths.
#[test]
fn an_input_named_like_an_output_is_refused() {
    let dir = fresh_dir("files-named-like");
    tiny_lab(&dir);
    // The sensor's channels from `{trial}.csv`, in the folder that is also --out.
    let subject = dir.join("csv-subject.toml");
    let text = std::fs::read_to_string(dir.join("subject.toml")).unwrap();
    std::fs::write(
        &subject,
        format!(
            "{text}\n[sensor.csv]\nfile = \"{{trial}}.csv\"\nrate_hz = 100.0\nforce_columns = [1, 2, 3]\nheader_rows = 1\n"
        ),
    )
    .unwrap();
    let sensor = "time,fx,fy,fz\n0,0,0,0\n1,0,0,0\n";
    std::fs::write(dir.join("dynamic.csv"), sensor).unwrap();
    let o = run(&analyze_args(
        &dir,
        &subject,
        &dir.join("dynamic.c3d"),
        &dir,
    ));
    assert_user_error(&o, &["dynamic.csv", "would replace the input"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("dynamic.csv")).unwrap(),
        sensor
    );
    // The same through `..` and a link to the folder.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&dir, dir.join("alias")).unwrap();
        let via = dir.join("alias/sub/..");
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let o = run(&analyze_args(
            &dir,
            &subject,
            &dir.join("dynamic.c3d"),
            &via,
        ));
        assert_user_error(&o, &["would replace the input"]);
    }
    // A trial called truth.c3d: its outputs would replace synth's truth.csv.
    std::fs::copy(dir.join("dynamic.c3d"), dir.join("truth.c3d")).unwrap();
    let truth = std::fs::read(dir.join("truth.csv")).unwrap();
    let o = run(&analyze_args(
        &dir,
        &dir.join("subject.toml"),
        &dir.join("truth.c3d"),
        &dir,
    ));
    assert_user_error(&o, &["truth.csv", "not an armdyn output", "truth.json"]);
    assert_eq!(std::fs::read(dir.join("truth.csv")).unwrap(), truth);
    // synth and simulate refuse to write over their configuration.
    let cfg = dir.join("truth.csv");
    let o = armdyn(&["synth", "--config", s(&cfg), "--out", s(&dir)]);
    assert_user_error(&o, &["would replace the input"]);
    let sim = dir.join("simulation.csv");
    std::fs::write(&sim, "duration_s = 1.0\n").unwrap();
    let o = armdyn(&["simulate", "--config", s(&sim), "--out", s(&dir)]);
    assert_user_error(&o, &["simulation.csv", "would replace the input"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two runs into one folder, 200 times: every time, the trial's CSV, STO and JSON all come
/// from one run (each set is renamed under the folder's lock), and nothing temporary is
/// left.
#[test]
fn concurrent_runs_into_one_folder_never_mix_a_set() {
    let dir = fresh_dir("files-race");
    tiny_lab(&dir);
    let text = std::fs::read_to_string(dir.join("subject.toml")).unwrap();
    let a = dir.join("a.toml");
    let b = dir.join("b.toml");
    std::fs::write(&a, text.replace("id = \"SIM01\"", "id = \"RUN_A\"")).unwrap();
    std::fs::write(
        &b,
        text.replace("id = \"SIM01\"", "id = \"RUN_B\"")
            .replace("mass_kg = 30.0", "mass_kg = 31.0"),
    )
    .unwrap();
    let trial = dir.join("dynamic.c3d");
    let set = |out: &Path| -> Vec<Vec<u8>> {
        ["csv", "sto", "json"]
            .iter()
            .map(|e| std::fs::read(out.join(format!("dynamic.{e}"))).unwrap())
            .collect()
    };
    let reference = |subject: &Path, name: &str| {
        let out = dir.join(name);
        let o = run(&analyze_args(&dir, subject, &trial, &out));
        assert!(o.status.success(), "{}", stderr(&o));
        set(&out)
    };
    let ref_a = reference(&a, "ref-a");
    let ref_b = reference(&b, "ref-b");
    assert!(
        ref_a.iter().zip(&ref_b).all(|(x, y)| x != y),
        "the runs must differ in every file"
    );
    let out = dir.join("shared");
    let (mut from_a, mut from_b) = (0, 0);
    for i in 0..200 {
        let spawn = |subject: &Path| {
            let args = analyze_args(&dir, subject, &trial, &out);
            Command::new(BIN)
                .args(&args)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (pa, pb) = if i % 2 == 0 {
            let pa = spawn(&a);
            (pa, spawn(&b))
        } else {
            let pb = spawn(&b);
            (spawn(&a), pb)
        };
        for p in [pa, pb] {
            let o = p.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", stderr(&o));
        }
        let got = set(&out);
        if got == ref_a {
            from_a += 1;
        } else if got == ref_b {
            from_b += 1;
        } else {
            let which: Vec<&str> = got
                .iter()
                .enumerate()
                .map(|(k, g)| {
                    if *g == ref_a[k] {
                        "A"
                    } else if *g == ref_b[k] {
                        "B"
                    } else {
                        "?"
                    }
                })
                .collect();
            panic!("iteration {i}: a mixed set (csv, sto, json from {which:?})");
        }
        assert!(
            leftovers(&out).is_empty(),
            "iteration {i}: {:?}",
            leftovers(&out)
        );
    }
    eprintln!("200 concurrent pairs: the last set was run A's {from_a} times, run B's {from_b}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Waits until `dir` holds an armdyn temporary entry (then kills the child with SIGKILL) or
/// the child ends. True if it was killed mid-write.
fn kill_when_writing(child: &mut std::process::Child, dir: &Path) -> bool {
    let start = Instant::now();
    loop {
        if !leftovers(dir).is_empty() {
            let _ = child.kill(); // SIGKILL
            let _ = child.wait();
            return true;
        }
        if child.try_wait().unwrap().is_some() || start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            return false;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}

/// `kill -9` in the middle of writing leaves the previous complete set and temporary files;
/// the next run into the same folder removes them (they are older than it and no live process
/// holds them) and writes a complete set. The same for `synth`'s staging folder.
#[cfg(unix)]
#[test]
fn a_killed_run_leaves_the_previous_set_and_the_next_run_cleans_up() {
    let dir = fresh_dir("files-kill");
    // A longer trial, so that writing takes a while.
    let cfg = dir.join("long.toml");
    std::fs::write(
        &cfg,
        "duration_s = 120.0\nstatic_s = 0.3\n[sensor]\nrest_s = 0.2\n",
    )
    .unwrap();
    let o = armdyn(&["synth", "--config", s(&cfg), "--out", s(&dir)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    let subject = dir.join("subject.toml");
    let args = analyze_args(&dir, &subject, &dir.join("dynamic.c3d"), &out);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let before: Vec<Vec<u8>> = ["csv", "sto", "json"]
        .iter()
        .map(|e| std::fs::read(out.join(format!("dynamic.{e}"))).unwrap())
        .collect();
    let mut killed = false;
    for _ in 0..20 {
        let mut child = Command::new(BIN)
            .args(&args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        if kill_when_writing(&mut child, &out) {
            killed = true;
            break;
        }
    }
    assert!(killed, "never caught the run while it was writing");
    let left = leftovers(&out);
    assert!(!left.is_empty(), "the kill left nothing to clean up");
    let after: Vec<Vec<u8>> = ["csv", "sto", "json"]
        .iter()
        .map(|e| std::fs::read(out.join(format!("dynamic.{e}"))).unwrap())
        .collect();
    assert!(
        after == before,
        "the previous set was changed by the killed run"
    );
    std::thread::sleep(Duration::from_millis(20));
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        leftovers(&out).is_empty(),
        "not cleaned up: {:?}",
        leftovers(&out)
    );
    // synth: its staging folder is left by a kill and removed by the next synth.
    let lab = dir.join("lab");
    let mut killed = false;
    for _ in 0..20 {
        let mut child = Command::new(BIN)
            .args(["synth", "--config", s(&cfg), "--out", s(&lab)])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        if kill_when_writing(&mut child, &lab) {
            killed = true;
            break;
        }
    }
    assert!(killed, "never caught synth while it was writing");
    assert!(!leftovers(&lab).is_empty());
    std::thread::sleep(Duration::from_millis(20));
    let tiny = dir.join("tiny.toml");
    std::fs::write(
        &tiny,
        "duration_s = 1.5\nstatic_s = 0.3\n[sensor]\nrest_s = 0.2\n",
    )
    .unwrap();
    let o = armdyn(&["synth", "--config", s(&tiny), "--out", s(&lab)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        leftovers(&lab).is_empty(),
        "not cleaned up: {:?}",
        leftovers(&lab)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small tmpfs mounted for the test, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, size: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                &format!("size={size}"),
                "tmpfs",
                s(dir),
            ])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|st| st.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// Entries under `dir`, recursively, as relative paths.
fn tree(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<String>) {
        if let Ok(rd) = std::fs::read_dir(d) {
            for e in rd.flatten() {
                let p = e.path();
                out.push(p.strip_prefix(root).unwrap().display().to_string());
                if e.file_type().is_ok_and(|t| t.is_dir()) {
                    walk(root, &p, out);
                }
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// A full disk (a 1 MiB tmpfs): `synth`, `simulate`, `analyze` and `demo` fail with exit 1
/// and leave the previous complete result, or nothing, and no temporary file or folder.
#[test]
fn a_full_disk_leaves_the_previous_result_or_nothing() {
    if !is_root() {
        eprintln!("skipped: mounting a small tmpfs needs root");
        return;
    }
    let dir = fresh_dir("files-full");
    let Some(fs) = Tmpfs::mount(&dir.join("disk"), "1m") else {
        eprintln!("skipped: cannot mount a tmpfs here");
        return;
    };
    let disk = fs.0.clone();
    // synth: a small lab fits, a longer one does not.
    let small = dir.join("small.toml");
    std::fs::write(
        &small,
        "duration_s = 0.5\nstatic_s = 0.2\n[sensor]\nrest_s = 0.1\n",
    )
    .unwrap();
    let large = dir.join("large.toml");
    std::fs::write(
        &large,
        "duration_s = 20.0\nstatic_s = 0.2\n[sensor]\nrest_s = 0.1\n",
    )
    .unwrap();
    let lab = disk.join("lab");
    let o = armdyn(&["synth", "--config", s(&small), "--out", s(&lab)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = tree(&lab);
    let bytes: Vec<Vec<u8>> = before
        .iter()
        .map(|f| std::fs::read(lab.join(f)).unwrap())
        .collect();
    let o = armdyn(&["synth", "--config", s(&large), "--out", s(&lab)]);
    assert_user_error(&o, &["No space left on device"]);
    assert_eq!(tree(&lab), before, "synth on a full disk changed the set");
    for (f, b) in before.iter().zip(&bytes) {
        assert_eq!(&std::fs::read(lab.join(f)).unwrap(), b, "{f}");
    }
    // analyze: a long trial's outputs do not fit: nothing is written.
    let long = dir.join("lab-long");
    let o = armdyn(&["synth", "--config", s(&large), "--out", s(&long)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = disk.join("analysis");
    let o = run(&analyze_args(
        &long,
        &long.join("subject.toml"),
        &long.join("dynamic.c3d"),
        &out,
    ));
    assert_user_error(&o, &["No space left on device"]);
    assert!(tree(&out).is_empty(), "{:?}", tree(&out));
    // simulate: the three files together or none.
    let sim = disk.join("sim");
    let o = armdyn(&["simulate", "--out", s(&sim)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(tree(&sim).is_empty(), "{:?}", tree(&sim));
    // demo: its cohort alone is larger than the disk: nothing is left (no `.trial1/`).
    let demo = disk.join("demo");
    let o = armdyn(&["demo", "--out", s(&demo)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(tree(&demo).is_empty(), "{:?}", tree(&demo));
    drop(fs);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `/dev/zero`, a FIFO and a folder given as inputs are refused by type before anything is
/// opened (a sensor CSV at /dev/zero grew to 24 GB; a FIFO would hang).
#[cfg(unix)]
#[test]
fn special_files_as_inputs_are_refused() {
    let dir = fresh_dir("files-special");
    tiny_lab(&dir);
    let subject = dir.join("zero.toml");
    let text = std::fs::read_to_string(dir.join("subject.toml")).unwrap();
    std::fs::write(
        &subject,
        format!("{text}\n[sensor.csv]\nfile = \"/dev/zero\"\nrate_hz = 100.0\nforce_columns = [1, 2, 3]\n"),
    )
    .unwrap();
    let out = dir.join("out");
    let o = run(&analyze_args(
        &dir,
        &subject,
        &dir.join("dynamic.c3d"),
        &out,
    ));
    assert_user_error(&o, &["/dev/zero", "a character device"]);
    // A FIFO as the subject file and as a trial.
    let fifo = dir.join("fifo.toml");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|st| st.success())
    {
        let o = run(&analyze_args(&dir, &fifo, &dir.join("dynamic.c3d"), &out));
        assert_user_error(&o, &["fifo.toml", "FIFO"]);
        let o = armdyn(&["synth", "--config", s(&fifo), "--out", s(&out)]);
        assert_user_error(&o, &["fifo.toml", "FIFO"]);
        let o = armdyn(&["study", s(&fifo)]);
        assert_user_error(&o, &["fifo.toml", "FIFO"]);
        let o = run(&analyze_args(&dir, &dir.join("subject.toml"), &fifo, &out));
        assert_user_error(&o, &["fifo.toml", "FIFO"]);
        // A FIFO as a trial of a study file.
        let trial = dir.join("fifo.c3d");
        assert!(
            Command::new("mkfifo")
                .arg(&trial)
                .status()
                .unwrap()
                .success()
        );
        let study = dir.join("study.toml");
        std::fs::write(
            &study,
            "[[groups]]\nname = \"a\"\n[[groups.subjects]]\nsubject = \"subject.toml\"\nstatic = \"static.c3d\"\ntrials = [\"fifo.c3d\"]\n",
        )
        .unwrap();
        let o = armdyn(&["analyze", "--study", s(&study), "--out", s(&out)]);
        assert_user_error(&o, &["fifo.c3d", "FIFO"]);
    } else {
        eprintln!("skipped the FIFO cases: mkfifo is not available");
    }
    let o = armdyn(&["simulate", "--config", s(&dir), "--out", s(&out)]);
    assert_user_error(&o, &["a directory"]);
    let o = armdyn(&["simulate", "--config", "/dev/urandom", "--out", s(&out)]);
    assert_user_error(&o, &["/dev/urandom", "a character device"]);
    // A configuration file over its limit.
    let big = dir.join("big.toml");
    std::fs::write(&big, format!("# {}\n", "x".repeat(5 << 20))).unwrap();
    let o = armdyn(&["simulate", "--config", s(&big), "--out", s(&out)]);
    assert_user_error(&o, &["big.toml", "larger than 4 MiB"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Sizes that pass the old checks but imply tens of GB: refused before any allocation, the
/// message naming the key and the memory.
#[test]
fn allocation_bombs_are_refused_naming_the_key_and_the_memory() {
    let dir = fresh_dir("files-bombs");
    let cfg = dir.join("synth.toml");
    std::fs::write(&cfg, "[sensor]\nanalog_rate_hz = 1e9\n").unwrap();
    let o = armdyn(&["synth", "--config", s(&cfg), "--out", s(&dir.join("o"))]);
    assert_user_error(&o, &["sensor.analog_rate_hz", "GiB of memory"]);
    let cfg = dir.join("sim.toml");
    std::fs::write(
        &cfg,
        "sample_rate_hz = 1e6\nduration_s = 10.0\niro_deg = [0, 5, 10, 15, 20, 25, 30, 35, 40, 45]\n",
    )
    .unwrap();
    let o = armdyn(&["simulate", "--config", s(&cfg), "--out", s(&dir.join("o"))]);
    assert_user_error(&o, &["iro_deg", "10 internal rotation(s)", "GiB of memory"]);
    assert!(!dir.join("o").exists());
    // The permutation bomb: 15 vs 15 subjects and max_permutations = 77.6 M.
    let mut study = String::from("max_permutations = 77600000\n");
    for g in ["a", "b"] {
        study += &format!("[[groups]]\nname = \"{g}\"\n");
        for k in 0..15 {
            study += &format!(
                "[[groups.subjects]]\nsubject = \"{g}{k}/subject.toml\"\nstatic = \"{g}{k}/static.c3d\"\ntrials = [\"{g}{k}/t.c3d\"]\n"
            );
        }
    }
    let file = dir.join("study.toml");
    std::fs::write(&file, study).unwrap();
    let o = armdyn(&["study", s(&file), "--out", s(&dir.join("o"))]);
    assert_user_error(&o, &["max_permutations", "592 MiB", "at most 10000000"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Control characters in user-provided text (a NUL in an id, an escape sequence in a key)
/// never reach the terminal raw.
#[test]
fn control_characters_are_escaped_in_messages() {
    let dir = fresh_dir("files-control");
    let cfg = dir.join("sim.toml");
    std::fs::write(
        &cfg,
        "duration_s = 0.2\niro_deg = [0]\n[subject]\nid = \"A\\u0000B\\u001b[31m\"\nmass_kg = 30.0\nheight_m = 1.35\nsex = \"male\"\nsides = [\"r\"]\n",
    )
    .unwrap();
    let o = armdyn(&["simulate", "--config", s(&cfg), "--out", s(&dir.join("o"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(!out.contains('\0') && !out.contains('\x1b'), "{out:?}");
    assert!(out.contains("A\\u{0}B\\u{1b}[31m"), "{out}");
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "\"\\u001b]0;pwned\\u0007\" = 1\n").unwrap();
    let o = armdyn(&["simulate", "--config", s(&cfg), "--out", s(&dir.join("o"))]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(!e.contains('\x1b') && !e.contains('\x07'), "{e:?}");
    assert!(e.contains("\\u{1b}]0;pwned\\u{7}"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
