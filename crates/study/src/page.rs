//! The pieces every armdyn page shares: its style sheet, the script that catches and shows
//! script errors, the WebGL 3-D view (three.js and the code that draws the arm), and the
//! 3-D view's pose data as JSON. The study report ([`crate::report`]) and the trial page
//! ([`crate::trial_page`]) are built from them.

use crate::study::ViewTrial;
use std::fmt::Write as _;

/// three.js r170 `build/three.module.min.js` (MIT licence; see `assets/three.LICENSE`).
pub const THREE_JS: &str = include_str!("../assets/three.module.min.js");

/// Standard base64 (RFC 4648, with padding).
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= c.len() {
                o.push(T[((n >> shift) & 63) as usize] as char);
            } else {
                o.push('=');
            }
        }
    }
    o
}

pub(crate) fn view_json(view: &[ViewTrial]) -> String {
    fn flat(o: &mut String, name: &str, v: &[[f64; 3]]) {
        let _ = write!(o, "\"{name}\":[");
        for (i, p) in v.iter().flatten().enumerate() {
            if i > 0 {
                o.push(',');
            }
            if p.is_finite() {
                let _ = write!(o, "{}", (p * 1e4).round() / 1e4);
            } else {
                o.push_str("null");
            }
        }
        o.push_str("],");
    }
    let mut o = String::from("{\"subjects\":[");
    for (i, v) in view.iter().enumerate() {
        if i > 0 {
            o.push(',');
        }
        let _ = write!(
            o,
            "{{\"label\":{},\"group\":{},\"rate_hz\":{},\"frames\":{},",
            serde_json::to_string(&v.label).unwrap_or_else(|_| "\"\"".into()),
            v.group,
            v.rate_hz,
            v.ij.len()
        );
        flat(&mut o, "ij", &v.ij);
        flat(&mut o, "thorax_low", &v.thorax_low);
        flat(&mut o, "gh", &v.gh);
        flat(&mut o, "ejc", &v.ejc);
        flat(&mut o, "wjc", &v.wjc);
        flat(&mut o, "hand_end", &v.hand_end);
        flat(&mut o, "ua_x", &v.ua_x);
        flat(&mut o, "ua_z", &v.ua_z);
        flat(&mut o, "force", &v.force);
        let fe: Vec<[f64; 3]> = v.force_fe.iter().map(|f| [*f, 0.0, 0.0]).collect();
        flat(&mut o, "fe3", &fe);
        o.pop();
        o.push('}');
    }
    o.push_str("]}");
    // Inside <script type="application/json">: no "</" may appear.
    o.replace("</", "<\\/")
}

pub(crate) const CSS: &str = r#"
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;max-width:1600px;padding:0 24px 48px;color:#222;line-height:1.45}
h1{font-size:1.7em;margin:24px 0 4px} h2{margin-top:36px;border-bottom:1px solid #ddd;padding-bottom:4px}
figure{margin:16px 0} figure svg{width:100%;max-width:1100px;height:auto;display:block} figcaption{color:#444;font-size:.92em;margin-top:4px}
.file{color:#888} ul.verdicts li{margin:4px 0} ul.verdicts li.disagree{background:#fff4e5;border-left:4px solid #d55e00;padding:2px 8px} table{border-collapse:collapse;margin:8px 0;font-size:.92em} th,td{border:1px solid #ccc;padding:3px 8px;text-align:right} th{background:#f3f3f3}
td.l,th.l{text-align:left} .sig{background:#fde2d2;font-weight:600} .note{background:#f6f8fa;border-left:4px solid #0072b2;padding:8px 12px}
#js-errors{background:#fee;border:2px solid #c00;color:#900;padding:8px;white-space:pre-wrap;font-family:monospace}
#view-status{font-weight:600;margin:6px 0} #view-status.fail{color:#b00;background:#fee;padding:8px;border:2px solid #c00}
#arm3d{width:100%;max-width:1100px;aspect-ratio:1100/600;border:1px solid #ccc;display:block;background:#f7f7f7}
.controls{margin:6px 0} .controls input[type=range]{width:520px;vertical-align:middle} #readout{font-family:monospace;white-space:pre}
.swatch{display:inline-block;width:12px;height:12px;margin:0 4px 0 12px;vertical-align:middle}
"#;

pub(crate) const ERROR_CATCHER: &str = r#"
window.__armdynErrors = [];
window.__armdynReport = function (msg) {
  window.__armdynErrors.push(msg);
  document.documentElement.setAttribute('data-js-error', 'yes');
  var el = document.getElementById('js-errors');
  if (el) { el.hidden = false; el.textContent = window.__armdynErrors.join('\n'); }
};
window.addEventListener('error', function (e) {
  var where = e.filename ? ' at ' + String(e.filename).slice(0, 80) + ':' + e.lineno : '';
  window.__armdynReport('JavaScript error: ' + (e.message || 'resource failed to load') + where);
}, true);
window.addEventListener('unhandledrejection', function (e) {
  window.__armdynReport('Unhandled promise rejection: ' + (e.reason && e.reason.message ? e.reason.message : e.reason));
});
document.addEventListener('DOMContentLoaded', function () {
  if (window.__armdynErrors.length) { window.__armdynReport('(errors before the page loaded)'); }
});
"#;

pub(crate) const VIEW_JS: &str = r#"
import * as THREE from "three";
const status = document.getElementById('view-status');
const canvas = document.getElementById('arm3d');
function fail(msg) {
  status.textContent = msg;
  status.className = 'fail';
  document.body.dataset.ready = 'no-webgl';
}
function main() {
  const data = JSON.parse(document.getElementById('pose-data').textContent);
  if (!data.subjects.length) { fail('No trial to show in the 3-D view.'); return; }
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail('The 3-D view needs WebGL, which this browser does not provide (' + e.message + ').');
    return;
  }
  const W = 1100, H = 600;
  renderer.setPixelRatio(1);
  renderer.setSize(W, H, false);
  THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf7f7f7);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, -3, 4);
  scene.add(sun);
  const groupColours = [0x0072b2, 0xd55e00];
  const N = data.subjects.length;
  const spacing = 1.0;
  const parts = data.subjects.map((s, i) => {
    // Centre each subject on its shoulder at the first frame, side by side along lab Y.
    const o = new THREE.Vector3(-(s.gh[0] ?? 0), -(s.gh[1] ?? 0) + (i - (N - 1) / 2) * spacing, 0);
    const colour = groupColours[s.group] ?? 0x444444;
    const mk = (r, c, opacity = 1) => {
      const m = new THREE.Mesh(new THREE.CylinderGeometry(r, r, 1, 20),
        new THREE.MeshStandardMaterial({ color: c, roughness: 0.6, transparent: opacity < 1, opacity }));
      scene.add(m); return m;
    };
    const ball = (r, c) => {
      const m = new THREE.Mesh(new THREE.SphereGeometry(r, 20, 14),
        new THREE.MeshStandardMaterial({ color: c, roughness: 0.5 }));
      scene.add(m); return m;
    };
    const arrow = (c) => {
      const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, c, 0.035, 0.022);
      // Drawn over the body so that no arrow hides inside the thorax.
      for (const part of [a.line, a.cone]) { part.material.depthTest = false; part.renderOrder = 10; }
      scene.add(a); return a;
    };
    return {
      s, o,
      thorax: mk(0.075, 0x9a9a9a, 0.45), girdle: mk(0.015, 0x9a9a9a),
      upper: mk(0.028, colour), fore: mk(0.022, colour), hand: mk(0.016, colour),
      joints: [ball(0.035, 0x555555), ball(0.03, 0x555555), ball(0.024, 0x555555)],
      axX: arrow(0xcc2222), axZ: arrow(0x2244cc), force: arrow(0x111111), fe: arrow(0xcc00cc),
    };
  });
  const grid = new THREE.GridHelper(4, 16, 0xbbbbbb, 0xdddddd);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  const camera = new THREE.PerspectiveCamera(38, W / H, 0.05, 50);
  camera.up.set(0, 0, 1);
  const zc = (data.subjects[0].gh[2] ?? 1.0) - 0.05;
  camera.position.set(1.9, -1.2, zc + 0.95);
  camera.lookAt(0, 0, zc - 0.05);
  const up = new THREE.Vector3(0, 1, 0);
  const v3 = (arr, k) => arr[3 * k] === null || arr[3 * k] === undefined ? null
    : new THREE.Vector3(arr[3 * k], arr[3 * k + 1], arr[3 * k + 2]);
  function segment(m, a, b, o) {
    if (!a || !b) { m.visible = false; return; }
    m.visible = true;
    const d = b.clone().sub(a);
    m.position.copy(a.clone().add(b).multiplyScalar(0.5).add(o));
    m.scale.set(1, Math.max(d.length(), 1e-6), 1);
    m.quaternion.setFromUnitVectors(up, d.normalize());
  }
  function setArrow(a, origin, dir, len) {
    if (!origin || !dir || !(len > 1e-4)) { a.visible = false; return; }
    a.visible = true;
    a.position.copy(origin);
    a.setDirection(dir.clone().normalize());
    a.setLength(len, Math.min(0.04, 0.4 * len), Math.min(0.025, 0.25 * len));
  }
  const slider = document.getElementById('frame');
  const readout = document.getElementById('readout');
  const frames = Math.min(...data.subjects.map(s => s.frames));
  const rate = data.subjects[0].rate_hz;
  slider.max = String(frames - 1);
  const scale = 0.03; // m per N
  function show(k) {
    const lines = ['t = ' + ((data.t0 ?? 0) + k / rate).toFixed(2) + ' s'];
    for (const p of parts) {
      const s = p.s, o = p.o;
      const ij = v3(s.ij, k), low = v3(s.thorax_low, k), gh = v3(s.gh, k), ejc = v3(s.ejc, k),
        wjc = v3(s.wjc, k), end = v3(s.hand_end, k);
      segment(p.thorax, ij, low, o); segment(p.girdle, ij, gh, o);
      segment(p.upper, gh, ejc, o); segment(p.fore, ejc, wjc, o); segment(p.hand, wjc, end, o);
      [gh, ejc, wjc].forEach((q, i) => { p.joints[i].visible = !!q; if (q) p.joints[i].position.copy(q.clone().add(o)); });
      const g = gh ? gh.clone().add(o) : null;
      setArrow(p.axX, g, v3(s.ua_x, k), 0.12);
      const z = v3(s.ua_z, k);
      setArrow(p.axZ, g, z, 0.12);
      const f = v3(s.force, k);
      setArrow(p.force, g, f, f ? f.length() * scale : 0);
      const fe = s.fe3[3 * k];
      setArrow(p.fe, g, z ? z.clone().multiplyScalar(Math.sign(fe) || 1) : null, Math.abs(fe ?? 0) * scale);
      lines.push(s.label + ':  |F| = ' + (f ? f.length().toFixed(1) : '–') + ' N,  F_fe = ' + (fe === null ? '–' : fe.toFixed(1)) + ' N');
    }
    readout.textContent = lines.join('\n');
    slider.value = String(k);
    renderer.render(scene, camera);
  }
  // First frame: the largest |F_fe| of the last subject (the second group) during its first
  // flexion (before the first maximal elevation); then check that it drew something.
  let k0 = 0, best = -1, top = -Infinity;
  const sl = data.subjects[N - 1];
  for (let k = 0; k < frames; k++) {
    const e = sl.ejc[3 * k + 2], fe = sl.fe3[3 * k];
    if (e === null || fe === null) continue;
    if (e < top - 0.05) break;
    top = Math.max(top, e);
    if (Math.abs(fe) > best) { best = Math.abs(fe); k0 = k; }
  }
  show(k0);
  const gl = renderer.getContext();
  const px = new Uint8Array(W * H * 4);
  gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, px);
  let drawn = 0;
  for (let i = 0; i < px.length; i += 4) {
    if (Math.abs(px[i] - 247) + Math.abs(px[i + 1] - 247) + Math.abs(px[i + 2] - 247) > 30) drawn++;
  }
  document.body.dataset.drawnPixels = String(drawn);
  document.body.dataset.drawCalls = String(renderer.info.render.calls);
  if (drawn < 2000) { fail('The 3-D view rendered an empty picture (' + drawn + ' pixels drawn).'); return; }
  status.textContent = '3-D view: ' + frames + ' frames at ' + Number(rate.toFixed(2)) + ' Hz (WebGL ' + (renderer.capabilities.isWebGL2 ? '2' : '1') + ').';
  document.body.dataset.ready = '3d';
  let playing = false, t0 = 0, kStart = k0;
  const button = document.getElementById('play');
  button.addEventListener('click', () => {
    playing = !playing; button.textContent = playing ? 'Pause' : 'Play';
    if (playing) { t0 = performance.now(); kStart = Number(slider.value); requestAnimationFrame(tick); }
  });
  slider.addEventListener('input', () => { playing = false; button.textContent = 'Play'; show(Number(slider.value)); });
  function tick(now) {
    if (!playing) return;
    show((kStart + Math.floor((now - t0) / 1000 * rate)) % frames);
    requestAnimationFrame(tick);
  }
}
try { main(); } catch (e) { window.__armdynReport('3-D view: ' + e.message); fail('The 3-D view failed: ' + e.message); }
"#;

/// The page's `<head>` and the opening of its `<body>`: `title` (already HTML-escaped), the
/// shared style sheet with `extra_css` after it, the error catcher and, with `three`, three.js.
/// `ready` is the `<body data-ready>` state the page starts in.
pub(crate) fn head(title: &str, extra_css: &str, three: bool, ready: &str) -> String {
    let mut h = String::with_capacity(1_000_000);
    let _ = writeln!(
        h,
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{CSS}{extra_css}</style>\n<script>{ERROR_CATCHER}</script>"
    );
    if three {
        // three.js as a data: module (the licence header travels inside it).
        let _ = writeln!(
            h,
            "<!-- three.js r170 (https://threejs.org), MIT licence, Copyright 2010-2024 Three.js Authors; \
             inlined below as a data: URL module. -->\n<script type=\"importmap\">{{\"imports\":{{\"three\":\"data:text/javascript;base64,{}\"}}}}</script>",
            base64(THREE_JS.as_bytes())
        );
    }
    let _ = writeln!(
        h,
        "</head>\n<body data-ready=\"{ready}\">\n<div id=\"js-errors\" hidden></div>"
    );
    h
}

/// The 3-D view: its status line, canvas and controls (with `legend` HTML after the slider),
/// the readout, the pose data (`pose_json`, from [`view_json`]) and the script that draws them.
pub(crate) fn view_html(legend: &str, pose_json: &str) -> String {
    format!(
        "<div id=\"view-status\">Loading the 3-D view… (it needs JavaScript and WebGL)</div>\n\
         <canvas id=\"arm3d\" width=\"1100\" height=\"600\"></canvas>\n<div class=\"controls\">\
         <button id=\"play\" type=\"button\">Play</button> <input id=\"frame\" type=\"range\" min=\"0\" max=\"0\" value=\"0\"> {legend}</div>\n\
         <div id=\"readout\"></div>\n\
         <script type=\"application/json\" id=\"pose-data\">{pose_json}</script>\n<script type=\"module\">{VIEW_JS}</script>\n"
    )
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
        let j = view_json(&[v]);
        assert!(!j.contains("</"));
        let parsed: serde_json::Value = serde_json::from_str(&j).unwrap();
        let s = &parsed["subjects"][0];
        assert_eq!(s["label"], "</script><b>");
        assert_eq!(s["ij"][1], serde_json::Value::Null);
        assert_eq!(s["ij"][2], 1.2346);
        assert_eq!(s["fe3"][0], 2.5);
        assert_eq!(s["frames"], 1);
    }
}
