//! The peak-memory harness shared by the benchmarks that measure reading an input
//! (`armdyn`'s `read_inputs`, `armdyn-study`'s `read_study`). Each kind is read in a child
//! process of the benchmark binary, which
//! - resets its peak (`/proc/self/clear_refs`), notes its resident size, reads, and reports
//!   the peak (`VmHWM`) minus that resident size, relative to the decoded arrays (or label
//!   strings) counted by their element sizes (`peak/dec`);
//! - counts heap bytes with a counting global allocator (`cap`, declared by the binary): the
//!   peak in use during the read above what was in use before it, relative to what the result
//!   still holds after it, its true in-memory size with string headers and map nodes
//!   (`heap/res`).
//!
//! Linux only (reads /proc).

use std::path::Path;
use std::process::Command;

/// The counting allocator's type.
pub type Heap = cap::Cap<std::alloc::System>;

fn status_kb(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Whether /proc can be read for the peak.
pub fn supported() -> bool {
    Path::new("/proc/self/status").exists()
}

/// In the child: when this process was started by [`run`], reads the kind named in its
/// environment with `read` (given the kind and the inputs' folder; it returns the result,
/// kept alive while the heap it holds is counted, and the bytes of its decoded arrays or
/// strings), prints the figures and returns true.
pub fn child(
    heap: &'static Heap,
    read: impl FnOnce(&str, &Path) -> (Box<dyn std::any::Any>, usize),
) -> bool {
    let (Ok(kind), Ok(dir)) = (
        std::env::var("ARMDYN_READ_KIND"),
        std::env::var("ARMDYN_READ_DIR"),
    ) else {
        return false;
    };
    let before_reset = reset_peak();
    let base = status_kb("VmRSS:").unwrap_or(0);
    // Start-up's own peak (arguments, environment) is far below any input's.
    let heap_base = heap.allocated();
    let (result, decoded) = read(&kind, Path::new(&dir));
    let peak = status_kb("VmHWM:").unwrap_or(0);
    let kept = heap.allocated() - heap_base;
    let heap_peak = heap.max_allocated() - heap_base;
    drop(result);
    println!("{before_reset} {base} {peak} {decoded} {kept} {heap_peak}");
    true
}

/// Prints the table's header.
pub fn header() {
    println!(
        "{:30} {:>8} {:>11} {:>8} {:>8} {:>8} {:>9} {:>10}",
        "input", "file MB", "decoded MB", "peak MB", "peak/dec", "heap MB", "result MB", "heap/res"
    );
}

/// In the parent: reads `kind` from `dir` in a child process (with `env` set too) and prints
/// its row; `file` is the input, for its size.
pub fn run(kind: &str, dir: &Path, file: &str, env: &[(&str, String)]) {
    let o = Command::new(std::env::current_exe().unwrap())
        .env("ARMDYN_READ_KIND", kind)
        .env("ARMDYN_READ_DIR", dir)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    let f: Vec<&str> = text.split_whitespace().collect();
    if !o.status.success() || f.len() != 6 {
        println!(
            "{kind}: child failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        return;
    }
    let n = |i: usize| f[i].parse::<u64>().unwrap();
    let (reset, base, peak, decoded, kept, heap_peak) =
        (f[0] == "true", n(1), n(2), n(3), n(4), n(5));
    let size = std::fs::metadata(dir.join(file)).map_or(0, |m| m.len());
    let peak_mb = peak.saturating_sub(base) as f64 * 1024.0 / 1e6;
    let dec_mb = decoded as f64 / 1e6;
    let (kept_mb, heap_mb) = (kept as f64 / 1e6, heap_peak as f64 / 1e6);
    // Small files' figures need more digits than the trials'.
    let mb = |v: f64| {
        if v < 0.1 {
            format!("{v:.4}")
        } else {
            format!("{v:.1}")
        }
    };
    println!(
        "{kind:30} {:>8} {:>11} {:>8} {:>8.2} {:>8} {:>9} {:>10.2}{}",
        mb(size as f64 / 1e6),
        mb(dec_mb),
        mb(peak_mb),
        peak_mb / dec_mb,
        mb(heap_mb),
        mb(kept_mb),
        heap_mb / kept_mb,
        if reset {
            ""
        } else {
            "  (peak not reset: includes start-up)"
        }
    );
}
