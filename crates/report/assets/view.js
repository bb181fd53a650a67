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
