//! Runs `armdyn_report::demo` into a directory (what `armdyn demo --out DIR` does):
//! `cargo run --release -p armdyn-study --example demo -- DIR`.

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "demo-out".into());
    let t = std::time::Instant::now();
    match armdyn_report::demo_with_progress(std::path::Path::new(&out), &|done, total| {
        eprint!("\r{done}/{total} trials");
    }) {
        Ok(s) => {
            eprintln!();
            print!("{}", s.summary());
            eprintln!("{:.2} s", t.elapsed().as_secs_f64());
        }
        Err(e) => {
            eprintln!("\nerror: {e}");
            std::process::exit(1);
        }
    }
}
