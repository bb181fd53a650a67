//! The pieces every armdyn page shares: its style sheet, the script that catches and shows
//! script errors, the WebGL 3-D view (three.js and the code that draws the arm), and the
//! 3-D view's pose data as JSON. The study report ([`crate::report`]) and the trial page
//! ([`mod@crate::trial_page`]) are built from them.

use armdyn_study::study::ViewTrial;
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

pub(crate) const CSS: &str = r#"
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;max-width:1600px;padding:0 24px 48px;color:#222;line-height:1.45}
h1{font-size:1.7em;margin:24px 0 4px} h2{margin-top:36px;border-bottom:1px solid #ddd;padding-bottom:4px}
figure{margin:16px 0} figure svg{width:100%;max-width:1100px;height:auto;display:block} figcaption{color:#444;font-size:.92em;margin-top:4px}
.file{color:#595959} ul.verdicts li{margin:4px 0} ul.verdicts li.disagree{background:#fff4e5;border-left:4px solid #d55e00;padding:2px 8px} table{border-collapse:collapse;margin:8px 0;font-size:.92em} th,td{border:1px solid #ccc;padding:3px 8px;text-align:right} th{background:#f3f3f3}
td.l,th.l{text-align:left} .sig{background:#fde2d2;font-weight:600} .note{background:#f6f8fa;border-left:4px solid #0072b2;padding:8px 12px}
#js-errors{background:#fee;border:2px solid #c00;color:#900;padding:8px;white-space:pre-wrap;font-family:monospace}
#view-status{font-weight:600;margin:6px 0} #view-status.fail{color:#b00;background:#fee;padding:8px;border:2px solid #c00}
#arm3d{width:100%;max-width:1100px;aspect-ratio:1100/600;border:1px solid #ccc;display:block;background:#f7f7f7;touch-action:none}
#arm3d:focus-visible{outline:3px solid #0072b2;outline-offset:2px} .hint,.small{font-size:.88em;color:#555;margin:4px 0}
.controls{margin:6px 0} .controls input[type=range]{width:min(520px,60%);vertical-align:middle} #readout{font-family:monospace;white-space:pre-wrap}
table{display:block;max-width:100%;overflow-x:auto} code{overflow-wrap:anywhere} nav{line-height:1.8}
@media (max-width:600px){body{padding:0 10px 32px} h1{font-size:1.35em} .controls input[type=range]{width:100%}}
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
let THREE;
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
  // The camera orbits the target (drag, wheel, pinch, keys): spherical coordinates about it.
  const home = new THREE.Vector3(1.9, -1.2, zc + 0.95);
  const target = new THREE.Vector3(0, 0, zc - 0.05);
  const orbit = { r: 1, theta: 0, phi: 1 };
  function place() {
    orbit.phi = Math.min(Math.max(orbit.phi, 0.05), Math.PI - 0.05);
    orbit.r = Math.min(Math.max(orbit.r, 0.4), 12);
    const s = Math.sin(orbit.phi);
    camera.position.set(target.x + orbit.r * s * Math.cos(orbit.theta),
      target.y + orbit.r * s * Math.sin(orbit.theta), target.z + orbit.r * Math.cos(orbit.phi));
    camera.lookAt(target);
  }
  function reset() {
    const d = home.clone().sub(target);
    orbit.r = d.length(); orbit.theta = Math.atan2(d.y, d.x); orbit.phi = Math.acos(d.z / orbit.r);
    place();
  }
  reset();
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
  const redraw = () => renderer.render(scene, camera);
  const turn = (dt, dp) => { orbit.theta += dt; orbit.phi += dp; place(); redraw(); };
  const zoom = f => { orbit.r *= f; place(); redraw(); };
  const pointers = new Map();
  canvas.addEventListener('pointerdown', e => {
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    try { canvas.setPointerCapture(e.pointerId); } catch (_) { /* a synthetic pointer */ }
  });
  const release = e => pointers.delete(e.pointerId);
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('pointermove', e => {
    const p = pointers.get(e.pointerId);
    if (!p) return;
    if (pointers.size === 1) {
      turn(-(e.clientX - p.x) * 0.008, -(e.clientY - p.y) * 0.008);
    } else if (pointers.size === 2) {
      // Pinch: the distance between the two fingers scales the distance to the target.
      const q = [...pointers.entries()].find(([id]) => id !== e.pointerId)[1];
      const before = Math.hypot(p.x - q.x, p.y - q.y), after = Math.hypot(e.clientX - q.x, e.clientY - q.y);
      if (before > 0 && after > 0) zoom(before / after);
    }
    p.x = e.clientX; p.y = e.clientY;
  });
  canvas.addEventListener('wheel', e => { e.preventDefault(); zoom(Math.exp(e.deltaY * 0.0015)); }, { passive: false });
  canvas.addEventListener('keydown', e => {
    const k = e.key, step = 0.08;
    if (k === 'ArrowLeft') turn(step, 0);
    else if (k === 'ArrowRight') turn(-step, 0);
    else if (k === 'ArrowUp') turn(0, -step);
    else if (k === 'ArrowDown') turn(0, step);
    else if (k === '+' || k === '=') zoom(1 / 1.15);
    else if (k === '-' || k === '_') zoom(1.15);
    else if (k === '0' || k === 'Home') { reset(); redraw(); }
    else return;
    e.preventDefault();
  });
  // For the browser test (page address ending in #orbit-test): a key, a wheel turn, a drag and
  // a pinch must each move the camera; the result in <body data-orbit>.
  if (location.hash === '#orbit-test') {
    const pos = () => camera.position.clone();
    const moved = (a) => a.distanceTo(camera.position) > 1e-3;
    const checks = [];
    let a = pos();
    canvas.dispatchEvent(new KeyboardEvent('keydown', { key: 'ArrowLeft', bubbles: true }));
    checks.push(['key', moved(a)]);
    a = pos(); const r0 = orbit.r;
    canvas.dispatchEvent(new WheelEvent('wheel', { deltaY: -400, bubbles: true, cancelable: true }));
    checks.push(['wheel', moved(a) && orbit.r < r0]);
    a = pos();
    const pe = (type, x) => new PointerEvent(type, { pointerId: 7, clientX: x, clientY: 100, bubbles: true });
    canvas.dispatchEvent(pe('pointerdown', 100));
    canvas.dispatchEvent(pe('pointermove', 160));
    canvas.dispatchEvent(pe('pointerup', 160));
    checks.push(['drag', moved(a)]);
    // Two fingers moving apart: closer.
    const r1 = orbit.r;
    const pt = (type, id, x) => new PointerEvent(type, { pointerId: id, clientX: x, clientY: 200, bubbles: true });
    canvas.dispatchEvent(pt('pointerdown', 11, 100));
    canvas.dispatchEvent(pt('pointerdown', 12, 200));
    canvas.dispatchEvent(pt('pointermove', 12, 300));
    canvas.dispatchEvent(pt('pointerup', 12, 300));
    canvas.dispatchEvent(pt('pointerup', 11, 100));
    checks.push(['pinch', orbit.r < 0.9 * r1]);
    const bad = checks.filter(c => !c[1]).map(c => c[0]);
    document.body.dataset.orbit = bad.length ? 'failed: ' + bad.join(', ') : 'ok';
  }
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
try {
  const url = window.__armdynThreeURL;
  if (!url) throw new Error('three.js is missing from this page');
  THREE = await import(url);
  main();
} catch (e) {
  const shared = document.querySelector('script[data-three]');
  const why = shared && !window.__armdynThreeURL
    ? 'the shared script ' + shared.getAttribute('src') + ' beside the trial folders did not load'
    : e.message;
  window.__armdynReport('3-D view: ' + why);
  fail('The 3-D view failed: ' + why + '.');
}
"#;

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
/// as the page loads and when it is resized.
const SCROLL_JS: &str = r#"
(function () {
  function mark() {
    document.querySelectorAll('table').forEach(function (t) {
      if (t.scrollWidth > t.clientWidth + 1) {
        t.setAttribute('tabindex', '0');
        if (!t.hasAttribute('aria-label')) t.setAttribute('aria-label', 'table, scrolls sideways');
      } else if (t.getAttribute('aria-label') === 'table, scrolls sideways') {
        t.removeAttribute('tabindex'); t.removeAttribute('aria-label');
      }
    });
  }
  document.addEventListener('DOMContentLoaded', mark);
  window.addEventListener('resize', mark);
})();
"#;

/// The page's `<head>` and the opening of its `<body>`: `title` (already HTML-escaped), the
/// shared style sheet with `extra_css` after it, the error catcher and three.js as `three`
/// says. `ready` is the `<body data-ready>` state the page starts in.
pub(crate) fn head(title: &str, extra_css: &str, three: Three<'_>, ready: &str) -> String {
    let mut h = String::with_capacity(1_000_000);
    let _ = writeln!(
        h,
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{CSS}{extra_css}</style>\n<script>{ERROR_CATCHER}{SCROLL_JS}</script>"
    );
    match three {
        Three::None => {}
        // three.js as a data: module (the licence header travels inside it).
        Three::Inline => {
            let _ = writeln!(
                h,
                "<!-- three.js r170 (https://threejs.org), MIT licence, Copyright 2010-2024 Three.js Authors; \
                 inlined below as a data: URL module. -->\n<script>window.__armdynThreeURL = \"data:text/javascript;base64,{}\";</script>",
                base64(THREE_JS.as_bytes())
            );
        }
        Three::Shared(src) => {
            let _ = writeln!(
                h,
                "<!-- three.js r170 (https://threejs.org), MIT licence, Copyright 2010-2024 Three.js Authors; \
                 in the shared script below. -->\n<script data-three src=\"{}\"></script>",
                crate::report::esc(src)
            );
        }
    }
    let _ = writeln!(
        h,
        "</head>\n<body data-ready=\"{ready}\">\n<div id=\"js-errors\" role=\"alert\" hidden></div>\n<main>"
    );
    h
}

/// The end of a page that [`head`] began: `footer` (HTML) after the main content.
pub(crate) fn foot(footer: &str) -> String {
    format!("</main>\n<footer><p class=\"small\">{footer}</p></footer>\n</body>\n</html>\n")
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
/// labelled controls (with `legend` HTML after the slider), the readout, the text alternative
/// ([`view_description`] of `view`, first frame at `t0` s), the pose data (`pose_json`, from
/// [`view_json`]) and the script that draws them.
pub(crate) fn view_html(legend: &str, view: &[ViewTrial], t0: f64, pose_json: &str) -> String {
    let mut text = String::new();
    for d in view_description(view, t0) {
        let _ = write!(text, "<li>{}</li>", crate::report::esc(&d));
    }
    format!(
        "<div id=\"view-status\" role=\"status\">Loading the 3-D view… (it needs JavaScript and WebGL)</div>\n\
         <canvas id=\"arm3d\" width=\"1100\" height=\"600\" tabindex=\"0\" role=\"img\" \
         aria-label=\"3-D view of the arm and the shoulder force; described below the controls\" \
         aria-describedby=\"view-text\"></canvas>\n\
         <p class=\"hint\" id=\"view-keys\">Turn the view: drag, or arrow keys with the view focused; zoom: wheel, pinch, \
         or + and −; 0 resets.</p>\n<div class=\"controls\">\
         <button id=\"play\" type=\"button\">Play</button> <label for=\"frame\">Frame</label> \
         <input id=\"frame\" type=\"range\" min=\"0\" max=\"0\" value=\"0\" aria-describedby=\"readout\"> {legend}</div>\n\
         <div id=\"readout\" aria-label=\"values at the frame shown\"></div>\n\
         <div id=\"view-text\"><p>What the 3-D view shows, in numbers:</p><ul>{text}</ul></div>\n\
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
        let html = view_html("", &[trial(vec![[1.0, 0.0, 0.0]], vec![1.0])], 0.0, "{}");
        assert!(html.contains("<li>A1 &lt;right&gt;: 1 frames"));
        assert!(html.contains("aria-describedby=\"view-text\""));
        assert!(html.contains("<label for=\"frame\">Frame</label>"));
        assert!(html.contains(
            "<canvas id=\"arm3d\" width=\"1100\" height=\"600\" tabindex=\"0\" role=\"img\""
        ));
    }

    #[test]
    fn three_js_travels_inline_shared_or_not_at_all() {
        let inline = head("t", "", Three::Inline, "loading");
        assert!(inline.contains("window.__armdynThreeURL = \"data:text/javascript;base64,"));
        assert!(inline.len() > THREE_JS.len());
        let shared = head("t", "", Three::Shared("../armdyn-3d.js"), "loading");
        assert!(shared.contains("<script data-three src=\"../armdyn-3d.js\"></script>"));
        assert!(
            !shared.contains("base64,") && shared.len() < 20_000,
            "{}",
            shared.len()
        );
        let none = head("t", "", Three::None, "no-view");
        assert!(!none.contains("__armdynThreeURL") && !none.contains("data-three"));
        // The shared script: armdyn's head line, then three.js as one JS string, whole.
        let js = shared_script();
        assert!(js.starts_with(SHARED_SCRIPT_HEAD));
        let a = js.find("new Blob([").unwrap() + 10;
        let b = js.rfind("], { type: 'text/javascript' })").unwrap();
        let src: String = serde_json::from_str(&js[a..b]).unwrap();
        assert_eq!(src, THREE_JS);
        // Every page ends its <main> before the footer.
        assert!(inline.ends_with("<main>\n") && foot("x").starts_with("</main>\n<footer>"));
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
