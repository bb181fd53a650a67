//! The pieces every armdyn page shares: its style sheet, the script that catches and shows
//! script errors, the WebGL 3-D view (three.js and the code that draws the arm), and the
//! 3-D view's pose data as JSON. The style sheet and scripts are files in `assets/`, included
//! at build time. The study report ([`crate::report`]) and the trial page
//! ([`mod@crate::trial_page`]) are built from them.

use armdyn_study::study::ViewTrial;
use maud::{Markup, PreEscaped, html};
use std::fmt::Write as _;

/// three.js r170 `build/three.module.min.js` (MIT licence; see `assets/three.LICENSE`).
pub const THREE_JS: &str = include_str!("../assets/three.module.min.js");

/// Standard base64 (RFC 4648, with padding), for the `data:` URL of three.js in a page alone.
pub fn base64(data: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(data)
}

/// A trajectory as the 3-D view reads it: x, y, z of every frame in one flat array, metres
/// rounded to 0.1 mm (a tenth of a marker's resolution, and a third of the page's size),
/// `null` where missing.
struct Flat<'a>(&'a [[f64; 3]]);

impl serde::Serialize for Flat<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().flatten().map(|p| {
            let r = (p * 1e4).round() / 1e4;
            r.is_finite().then_some(r)
        }))
    }
}

/// One trial of the 3-D view's pose data.
#[derive(serde::Serialize)]
struct ViewSubject<'a> {
    label: &'a str,
    group: usize,
    rate_hz: f64,
    frames: usize,
    ij: Flat<'a>,
    thorax_low: Flat<'a>,
    gh: Flat<'a>,
    ejc: Flat<'a>,
    wjc: Flat<'a>,
    hand_end: Flat<'a>,
    ua_x: Flat<'a>,
    ua_z: Flat<'a>,
    force: Flat<'a>,
    /// The shoulder force along the humeral flexion axis, as x of a vector per frame.
    fe3: Flat<'a>,
}

/// The 3-D view's pose data.
#[derive(serde::Serialize)]
struct ViewData<'a> {
    /// The time of the first frame, s (a trial page; none in the report).
    #[serde(skip_serializing_if = "Option::is_none")]
    t0: Option<f64>,
    subjects: Vec<ViewSubject<'a>>,
}

/// The 3-D view's pose data as JSON for a `<script type="application/json">` element (no
/// `</` in it); `t0`: the time of the first frame, for a trial page.
pub(crate) fn view_json(view: &[ViewTrial], t0: Option<f64>) -> String {
    let fe: Vec<Vec<[f64; 3]>> = view
        .iter()
        .map(|v| v.force_fe.iter().map(|f| [*f, 0.0, 0.0]).collect())
        .collect();
    let data = ViewData {
        t0,
        subjects: view
            .iter()
            .zip(&fe)
            .map(|(v, fe)| ViewSubject {
                label: &v.label,
                group: v.group,
                rate_hz: v.rate_hz,
                frames: v.ij.len(),
                ij: Flat(&v.ij),
                thorax_low: Flat(&v.thorax_low),
                gh: Flat(&v.gh),
                ejc: Flat(&v.ejc),
                wjc: Flat(&v.wjc),
                hand_end: Flat(&v.hand_end),
                ua_x: Flat(&v.ua_x),
                ua_z: Flat(&v.ua_z),
                force: Flat(&v.force),
                fe3: Flat(fe),
            })
            .collect(),
    };
    // Plain data: serialising it cannot fail.
    serde_json::to_string(&data)
        .unwrap_or_default()
        .replace("</", "<\\/")
}

/// The pages' style sheet (`assets/page.css`; each asset starts on a line of its own).
pub(crate) const CSS: &str = concat!("\n", include_str!("../assets/page.css"));

/// Catches script errors and shows them in `#js-errors` (`assets/error-catcher.js`).
pub(crate) const ERROR_CATCHER: &str = concat!("\n", include_str!("../assets/error-catcher.js"));

/// The module that draws the 3-D view from the pose data (`assets/view.js`).
pub(crate) const VIEW_JS: &str = concat!("\n", include_str!("../assets/view.js"));

/// How a page carries three.js for its 3-D view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Three<'a> {
    /// No 3-D view.
    None,
    /// Inside the page, as a `data:` URL (a single file that needs nothing beside it).
    Inline,
    /// The shared script [`SHARED_SCRIPT`] at this relative address (a study's trial pages).
    Shared(&'a str),
}

/// The name of the script a study writes once beside its subjects' folders, which their trial
/// pages load instead of each carrying three.js ([`shared_script`]).
pub const SHARED_SCRIPT: &str = "armdyn-3d.js";

/// The first line of [`shared_script`], by which armdyn knows the file as its own.
pub const SHARED_SCRIPT_HEAD: &str =
    "/* armdyn: three.js for the 3-D view of the trial pages in the folders beside this file. */";

/// The shared script's text: three.js r170 (its MIT licence header kept inside), handed to the
/// pages as a `blob:` module address in `window.__armdynThreeURL`. A classic script, since
/// browsers refuse module scripts from `file:` addresses.
pub fn shared_script() -> String {
    format!(
        "{SHARED_SCRIPT_HEAD}\nwindow.__armdynThreeURL = URL.createObjectURL(new Blob([{}], {{ type: 'text/javascript' }}));\n",
        serde_json::to_string(THREE_JS).unwrap_or_default()
    )
}

/// Makes a table that is wider than the page keyboard-scrollable (`tabindex="0"`, and a name),
/// as the page loads and when it is resized (`assets/scroll.js`).
const SCROLL_JS: &str = concat!("\n", include_str!("../assets/scroll.js"));

/// A whole page: `<head>` with `title`, the shared style sheet with `extra_css` after it, the
/// error catcher and three.js as `three` says; `<body data-ready>` in the state `ready`, with
/// `content` in its `<main>` and the `footer` line.
pub(crate) fn document(
    title: &str,
    extra_css: &str,
    three: Three<'_>,
    ready: &str,
    content: Markup,
    footer: Markup,
) -> String {
    const LICENCE: &str =
        "three.js r170 (https://threejs.org), MIT licence, Copyright 2010-2024 Three.js Authors";
    html! {
        (PreEscaped("<!doctype html>\n"))
        html lang="en" {
            "\n"
            head {
                "\n"
                meta charset="utf-8";
                "\n"
                meta name="viewport" content="width=device-width, initial-scale=1";
                "\n"
                title { (title) }
                "\n"
                style { (PreEscaped(CSS)) (PreEscaped(extra_css)) }
                "\n"
                script { (PreEscaped(ERROR_CATCHER)) (PreEscaped(SCROLL_JS)) }
                "\n"
                @match three {
                    Three::None => {}
                    // three.js as a data: module (the licence header travels inside it).
                    Three::Inline => {
                        (PreEscaped(format!("<!-- {LICENCE}; inlined below as a data: URL module. -->")))
                        "\n"
                        script {
                            (PreEscaped(format!(
                                "window.__armdynThreeURL = \"data:text/javascript;base64,{}\";",
                                base64(THREE_JS.as_bytes())
                            )))
                        }
                        "\n"
                    }
                    Three::Shared(src) => {
                        (PreEscaped(format!("<!-- {LICENCE}; in the shared script below. -->")))
                        "\n"
                        script data-three src=(src) {}
                        "\n"
                    }
                }
            }
            "\n"
            body data-ready=(ready) {
                "\n"
                div id="js-errors" role="alert" hidden {}
                "\n"
                main {
                    "\n"
                    (content)
                }
                "\n"
                footer { p class="small" { (footer) } }
                "\n"
            }
            "\n"
        }
        "\n"
    }
    .into_string()
}

/// A number for a page: `d` decimals, a true minus sign, no "−0.0", "–" when missing.
pub(crate) fn num(v: f64, d: usize) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let s = format!("{v:.d$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replacen('-', "\u{2212}", 1)
    }
}

/// The 3-D view's text alternative: per trial shown, its frames and the numbers the view
/// draws — the largest shoulder net force |F| and the range of F_fe, with their times (`t0`:
/// the time of the view's first frame, s).
pub fn view_description(view: &[ViewTrial], t0: f64) -> Vec<String> {
    view.iter()
        .map(|v| {
            let rate = v.rate_hz.max(1e-9);
            let t = |k: usize| num(t0 + k as f64 / rate, 2);
            let mut s = format!(
                "{}: {} frames at {} Hz ({} s).",
                v.label,
                v.ij.len(),
                num(v.rate_hz, 1),
                num(v.ij.len().saturating_sub(1) as f64 / rate, 2)
            );
            let norm = |f: &[f64; 3]| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            let peak = v
                .force
                .iter()
                .enumerate()
                .filter(|(_, f)| f.iter().all(|c| c.is_finite()))
                .max_by(|a, b| norm(a.1).total_cmp(&norm(b.1)));
            if let Some((k, f)) = peak {
                let _ = write!(
                    s,
                    " Shoulder net force |F|: largest {} N at t = {} s.",
                    num(norm(f), 1),
                    t(k)
                );
            }
            let fe: Vec<(usize, f64)> = v
                .force_fe
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, x)| x.is_finite())
                .collect();
            let lo = fe.iter().min_by(|a, b| a.1.total_cmp(&b.1));
            let hi = fe.iter().max_by(|a, b| a.1.total_cmp(&b.1));
            if let (Some(lo), Some(hi)) = (lo, hi)
                && lo.1.abs().max(hi.1.abs()) < 0.05
            {
                s.push_str(
                    " F_fe (along the humeral flexion/extension axis): 0.0 N throughout (|F_fe| < 0.05 N).",
                );
            } else if let (Some(lo), Some(hi)) = (lo, hi) {
                let _ = write!(
                    s,
                    " F_fe (along the humeral flexion/extension axis): from {} N at t = {} s to {} N at t = {} s.",
                    num(lo.1, 1),
                    t(lo.0),
                    num(hi.1, 1),
                    t(hi.0)
                );
            }
            if peak.is_none() && fe.is_empty() {
                s.push_str(" No shoulder force to show.");
            }
            s
        })
        .collect()
}

/// The 3-D view: its status line, canvas (a described image that takes the keyboard) and
/// labelled controls (with `legend` after the slider), the readout, the text alternative
/// ([`view_description`] of `view`, first frame at `t0` s), the pose data (`pose_json`, from
/// [`view_json`]) and the script that draws them.
pub(crate) fn view_html(legend: Markup, view: &[ViewTrial], t0: f64, pose_json: &str) -> Markup {
    html! {
        div id="view-status" role="status" { "Loading the 3-D view… (it needs JavaScript and WebGL)" }
        "\n"
        canvas id="arm3d" width="1100" height="600" tabindex="0" role="img"
            aria-label="3-D view of the arm and the shoulder force; described below the controls"
            aria-describedby="view-text" {}
        "\n"
        p class="hint" id="view-keys" {
            "Turn the view: drag, or arrow keys with the view focused; zoom: wheel, pinch, or + and \
             −; 0 resets."
        }
        "\n"
        div class="controls" {
            button id="play" type="button" { "Play" }
            " "
            label for="frame" { "Frame" }
            " "
            input id="frame" type="range" min="0" max="0" value="0" aria-describedby="readout";
            " "
            (legend)
        }
        "\n"
        div id="readout" aria-label="values at the frame shown" {}
        "\n"
        div id="view-text" {
            p { "What the 3-D view shows, in numbers:" }
            ul {
                @for d in view_description(view, t0) {
                    li { (d) }
                }
            }
        }
        "\n"
        script type="application/json" id="pose-data" { (PreEscaped(pose_json)) }
        "\n"
        script type="module" { (PreEscaped(VIEW_JS)) }
        "\n"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_js_is_inlined_with_its_licence_header() {
        assert!(THREE_JS.starts_with("/**\n * @license"));
        assert!(THREE_JS.contains("SPDX-License-Identifier: MIT"));
        assert!(THREE_JS.contains("WebGLRenderer"));
    }

    #[test]
    fn pose_json_cannot_close_its_script_element() {
        let v = ViewTrial {
            label: "</script><b>".into(),
            group: 0,
            rate_hz: 50.0,
            ij: vec![[0.0, f64::NAN, 1.23456789]],
            thorax_low: vec![[0.0; 3]],
            gh: vec![[0.0; 3]],
            ejc: vec![[0.0; 3]],
            wjc: vec![[0.0; 3]],
            hand_end: vec![[0.0; 3]],
            ua_x: vec![[1.0, 0.0, 0.0]],
            ua_z: vec![[0.0, 0.0, 1.0]],
            force: vec![[0.0; 3]],
            force_fe: vec![2.5],
        };
        let j = view_json(&[v], None);
        assert!(!j.contains("</"));
        let parsed: serde_json::Value = serde_json::from_str(&j).unwrap();
        let s = &parsed["subjects"][0];
        assert_eq!(s["label"], "</script><b>");
        assert_eq!(s["ij"][1], serde_json::Value::Null);
        assert_eq!(s["ij"][2], 1.2346);
        assert_eq!(s["fe3"][0], 2.5);
        assert_eq!(s["frames"], 1);
    }

    fn trial(force: Vec<[f64; 3]>, fe: Vec<f64>) -> ViewTrial {
        let n = force.len();
        ViewTrial {
            label: "A1 <right>".into(),
            group: 0,
            rate_hz: 50.0,
            ij: vec![[0.0; 3]; n],
            thorax_low: vec![[0.0; 3]; n],
            gh: vec![[0.0; 3]; n],
            ejc: vec![[0.0; 3]; n],
            wjc: vec![[0.0; 3]; n],
            hand_end: vec![[0.0; 3]; n],
            ua_x: vec![[1.0, 0.0, 0.0]; n],
            ua_z: vec![[0.0, 0.0, 1.0]; n],
            force,
            force_fe: fe,
        }
    }

    #[test]
    fn the_view_is_described_with_its_numbers() {
        let v = trial(
            vec![
                [1.0, 0.0, 0.0],
                [3.0, 4.0, 0.0],
                [f64::NAN; 3],
                [0.0, 2.0, 0.0],
            ],
            vec![-2.25, 1.0, f64::NAN, 3.5],
        );
        let d = view_description(&[v], 1.0);
        assert_eq!(
            d,
            [
                "A1 <right>: 4 frames at 50.0 Hz (0.06 s). Shoulder net force |F|: largest 5.0 N at \
              t = 1.02 s. F_fe (along the humeral flexion/extension axis): from \u{2212}2.2 N at t = \
              1.00 s to 3.5 N at t = 1.06 s."
            ]
        );
        // A force that rounds to zero is said to be zero, without times.
        let d = view_description(
            &[trial(vec![[0.01, 0.0, 0.0]; 3], vec![0.01, -0.02, 0.0])],
            0.0,
        );
        assert!(
            d[0].ends_with("0.0 N throughout (|F_fe| < 0.05 N)."),
            "{}",
            d[0]
        );
        // Nothing finite: said so.
        let d = view_description(&[trial(vec![[f64::NAN; 3]; 2], vec![f64::NAN; 2])], 0.0);
        assert!(d[0].ends_with("No shoulder force to show."), "{}", d[0]);
        // In the page: escaped, listed, and the canvas described by it.
        let html = view_html(
            html! {},
            &[trial(vec![[1.0, 0.0, 0.0]], vec![1.0])],
            0.0,
            "{}",
        )
        .into_string();
        assert!(html.contains("<li>A1 &lt;right&gt;: 1 frames"));
        assert!(html.contains("aria-describedby=\"view-text\""));
        assert!(html.contains("<label for=\"frame\">Frame</label>"));
        assert!(html.contains(
            "<canvas id=\"arm3d\" width=\"1100\" height=\"600\" tabindex=\"0\" role=\"img\""
        ));
    }

    #[test]
    fn three_js_travels_inline_shared_or_not_at_all() {
        let page = |three| document("t", "", three, "loading", html! {}, html! { "x" });
        let inline = page(Three::Inline);
        assert!(inline.contains("window.__armdynThreeURL = \"data:text/javascript;base64,"));
        assert!(inline.len() > THREE_JS.len());
        let shared = page(Three::Shared("../armdyn-3d.js"));
        assert!(shared.contains("<script data-three src=\"../armdyn-3d.js\"></script>"));
        assert!(
            !shared.contains("base64,") && shared.len() < 20_000,
            "{}",
            shared.len()
        );
        let none = page(Three::None);
        assert!(!none.contains("__armdynThreeURL") && !none.contains("data-three"));
        // The shared script: armdyn's head line, then three.js as one JS string, whole.
        let js = shared_script();
        assert!(js.starts_with(SHARED_SCRIPT_HEAD));
        let a = js.find("new Blob([").unwrap() + 10;
        let b = js.rfind("], { type: 'text/javascript' })").unwrap();
        let src: String = serde_json::from_str(&js[a..b]).unwrap();
        assert_eq!(src, THREE_JS);
        // Every page ends its <main> before the footer.
        assert!(inline.contains("<main>\n</main>\n<footer>"));
    }

    #[test]
    fn file_names_are_aa_contrast_on_white() {
        // WCAG 2 relative luminance and contrast ratio of the .file colour on white.
        let hex = CSS.split(".file{color:#").nth(1).unwrap();
        let c = u32::from_str_radix(&hex[..6], 16).unwrap();
        let lin = |v: u32| {
            let s = f64::from(v) / 255.0;
            if s <= 0.04045 {
                s / 12.92
            } else {
                ((s + 0.055) / 1.055).powf(2.4)
            }
        };
        let l = 0.2126 * lin(c >> 16) + 0.7152 * lin((c >> 8) & 255) + 0.0722 * lin(c & 255);
        let ratio = 1.05 / (l + 0.05);
        assert!(ratio >= 4.5, "contrast {ratio:.2}");
    }
}
