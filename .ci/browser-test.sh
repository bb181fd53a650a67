#!/usr/bin/env bash
# Browser test of the study report and of a trial page: runs `armdyn demo`, loads report.html
# in headless Debian chromium (installed if missing) and fails unless the page ran without a
# JavaScript error and its WebGL 3-D view drew a frame (the page sets <body data-ready="3d">).
# Also checks that with WebGL disabled the page says so visibly (data-ready="no-webgl"), so a
# broken 3-D view cannot pass silently. Then a virtual-lab trial's page, alone (three.js
# inside) and as a study writes it (three.js in the shared armdyn-3d.js): both draw, and a
# study page without its shared script says so. In each page the 3-D camera must orbit and
# zoom (a key, a wheel turn, a drag: <body data-orbit="ok"> with #orbit-test). Accessibility:
# axe-core (npm, into target/axe-core) runs inside the report and the trial page at 1400 and
# 420 px and fails on any serious or critical violation; at 420 px nothing may overflow
# sideways. Screenshots at 420, 900 and 1400 px of both pages are left to be looked at.
# Leaves report.html, the dom-*.html, screenshot.png, chromium.log, axe-*.json and shots/*.png
# in $BROWSER_TEST_OUT (default target/browser-test). ARMDYN_BIN: use this armdyn binary
# instead of building the release one.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${BROWSER_TEST_OUT:-$PWD/target/browser-test}"
rm -rf "$OUT"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"

fail() { echo "browser test FAILED: $*" >&2; exit 1; }

if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "== installing chromium (Debian package)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq && apt-get install -y -qq chromium >/dev/null
  else
    fail "chromium is not installed and this is not root: apt-get install chromium"
  fi
fi
command -v chromium >/dev/null 2>&1 || fail "chromium still not found after installing"
chromium --version

if [ -n "${ARMDYN_BIN:-}" ]; then
  BIN="$ARMDYN_BIN"
else
  cargo build --release -q -p armdyn-cli
  BIN="$PWD/target/release/armdyn"
fi
echo "== armdyn demo --out $OUT/demo"
"$BIN" demo --out "$OUT/demo" >/dev/null
REPORT="$OUT/demo/report.html"
[ -s "$REPORT" ] || fail "no report at $REPORT"

# Headless chromium; SwiftShader provides WebGL without a GPU.
run_chromium() {
  local profile
  profile="$(mktemp -d)"
  timeout 180 chromium --headless --no-sandbox --disable-gpu --enable-unsafe-swiftshader \
    --disable-quic --no-first-run --disable-background-networking --disable-component-update \
    --disable-sync --user-data-dir="$profile" --enable-logging=stderr --v=0 \
    --virtual-time-budget=15000 "$@"
  local rc=$?
  rm -rf "$profile"
  return $rc
}

echo "== loading the report"
run_chromium --dump-dom "file://$REPORT" >"$OUT/dom.html" 2>"$OUT/chromium.log" \
  || fail "chromium exited with an error (see $OUT/chromium.log)"
body="$(grep -o '<body[^>]*>' "$OUT/dom.html" | head -1 || true)"
echo "   $body"
errors="$(sed -n 's/.*<div id="js-errors"[^>]*>\([^<]*\)<.*/\1/p' "$OUT/dom.html" | head -1)"
status="$(sed -n 's/.*<div id="view-status"[^>]*>\([^<]*\)<.*/\1/p' "$OUT/dom.html" | head -1)"
echo "   view status: $status"
if grep -Eq '<html[^>]*data-js-error' "$OUT/dom.html" || [ -n "$errors" ]; then
  fail "JavaScript error in the page: $errors"
fi
if grep -E 'Uncaught|CONSOLE.*(Error|error)' "$OUT/chromium.log" >/dev/null; then
  grep -E 'Uncaught|CONSOLE' "$OUT/chromium.log" >&2 || true
  fail "the console reported an error (see $OUT/chromium.log)"
fi
case "$body" in
  *'data-ready="3d"'*) ;;
  *) fail "the 3-D view did not render (body: $body; status: $status)" ;;
esac
pixels="$(echo "$body" | sed -n 's/.*data-drawn-pixels="\([0-9]*\)".*/\1/p')"
[ "${pixels:-0}" -ge 2000 ] || fail "the 3-D view drew only ${pixels:-0} pixels"
grep -q '<svg' "$OUT/dom.html" || fail "no inline SVG figure in the report"

echo "== screenshot"
run_chromium --window-size=1400,3000 --screenshot="$OUT/screenshot.png" "file://$REPORT" \
  >/dev/null 2>>"$OUT/chromium.log" || fail "screenshot failed"
size="$(stat -c %s "$OUT/screenshot.png" 2>/dev/null || echo 0)"
[ "$size" -gt 50000 ] || fail "screenshot is $size bytes: blank page?"

echo "== the same page without WebGL must say so"
run_chromium --disable-webgl --dump-dom "file://$REPORT" >"$OUT/dom-nowebgl.html" 2>/dev/null \
  || fail "chromium (no WebGL) exited with an error"
grep -q 'data-ready="no-webgl"' "$OUT/dom-nowebgl.html" \
  || fail "without WebGL the page did not report it"
grep -q 'id="view-status" role="status" class="fail"' "$OUT/dom-nowebgl.html" \
  || fail "without WebGL the page shows no visible message"

# --- the trial pages -------------------------------------------------------------------------
echo "== a virtual-lab trial: its page alone and as a study writes it"
LAB="$OUT/lab"
mkdir -p "$LAB"
printf 'duration_s = 3.0\n' >"$LAB/cfg.toml"
"$BIN" synth --config "$LAB/cfg.toml" --out "$LAB/A1" >/dev/null
"$BIN" analyze --subject "$LAB/A1/subject.toml" --static "$LAB/A1/static.c3d" \
  "$LAB/A1/dynamic.c3d" --out "$OUT/trial" >/dev/null 2>&1
TRIAL="$OUT/trial/dynamic.html"
[ -s "$TRIAL" ] || fail "no trial page at $TRIAL"
printf '[[groups]]\nname = "one"\n[[groups.subjects]]\nsubject = "A1/subject.toml"\nstatic = "A1/static.c3d"\ntrials = ["A1/dynamic.c3d"]\n' \
  >"$LAB/study.toml"
"$BIN" analyze --study "$LAB/study.toml" --out "$OUT/study" >/dev/null 2>&1
id="$(sed -n 's/^id = "\(.*\)"/\1/p' "$LAB/A1/subject.toml" | head -1)"
SHARED_PAGE="$OUT/study/$id/dynamic.html"
[ -s "$SHARED_PAGE" ] || fail "no study trial page at $SHARED_PAGE"
[ -s "$OUT/study/armdyn-3d.js" ] || fail "the study wrote no shared armdyn-3d.js"
if grep -q 'base64,' "$SHARED_PAGE"; then fail "the study's trial page carries its own three.js"; fi

# Loads a page with #orbit-test; fails unless it drew, orbited and zoomed, and had no error.
check_view() {
  local page=$1 name=$2 dom="$OUT/dom-$2.html" b
  run_chromium --dump-dom "file://$page#orbit-test" >"$dom" 2>>"$OUT/chromium.log" \
    || fail "$name: chromium exited with an error"
  b="$(grep -o '<body[^>]*>' "$dom" | head -1 || true)"
  echo "   $name: $b"
  if grep -Eq '<html[^>]*data-js-error' "$dom"; then
    fail "$name: JavaScript error: $(sed -n 's/.*<div id="js-errors"[^>]*>\([^<]*\)<.*/\1/p' "$dom" | head -1)"
  fi
  case "$b" in *'data-ready="3d"'*) ;; *) fail "$name: the 3-D view did not render ($b)" ;; esac
  case "$b" in *'data-orbit="ok"'*) ;; *) fail "$name: the camera did not orbit and zoom ($b)" ;; esac
}
echo "== the 3-D views draw, orbit and zoom"
check_view "$REPORT" report
check_view "$TRIAL" trial
check_view "$SHARED_PAGE" study-trial
echo "== a study's trial page without its shared script must say so"
mkdir -p "$OUT/orphan/x"
cp "$SHARED_PAGE" "$OUT/orphan/x/"
run_chromium --dump-dom "file://$OUT/orphan/x/dynamic.html" >"$OUT/dom-orphan.html" 2>/dev/null \
  || fail "chromium (orphan page) exited with an error"
grep -q 'id="view-status" role="status" class="fail"' "$OUT/dom-orphan.html" \
  || fail "a trial page without armdyn-3d.js shows no visible message"
grep -q 'armdyn-3d.js beside the trial folders did not load' "$OUT/dom-orphan.html" \
  || fail "the orphan page does not name the missing script"

# --- accessibility: axe-core in the page -------------------------------------------------------
echo "== accessibility (axe-core)"
AXE_DIR="$PWD/target/axe-core"
if [ ! -s "$AXE_DIR/node_modules/axe-core/axe.min.js" ]; then
  command -v npm >/dev/null 2>&1 || fail "npm is needed for axe-core (apt-get install npm)"
  mkdir -p "$AXE_DIR"
  (cd "$AXE_DIR" && npm install --no-audit --no-fund --silent axe-core@4 >/dev/null) \
    || fail "npm install axe-core failed"
fi
echo "   axe-core $(sed -n 's/.*"version": *"\([^"]*\)".*/\1/p' "$AXE_DIR/node_modules/axe-core/package.json" | head -1)"
# A copy of the page beside it with axe injected (.ci/axe-run.py): axe runs in the browser
# after the page has loaded; the sideways overflow and the violations are written into the DOM.
axe_check() {
  local page=$1 name=$2 width=$3 dir copy dom
  dir="$(dirname "$page")"
  copy="$dir/.axe-$(basename "$page")"
  dom="$OUT/dom-axe-$name-$width.html"
  cp "$AXE_DIR/node_modules/axe-core/axe.min.js" "$dir/.axe.min.js"
  python3 .ci/axe-run.py inject "$page" "$copy"
  run_chromium --window-size="$width,3000" --dump-dom "file://$copy" >"$dom" 2>>"$OUT/chromium.log" \
    || fail "axe ($name, $width px): chromium exited with an error"
  rm -f "$copy" "$dir/.axe.min.js"
  python3 .ci/axe-run.py judge "$dom" "$OUT/axe-$name-$width.json" "$name" "$width" \
    || fail "axe: $name at $width px (see $OUT/axe-$name-$width.json)"
}
for w in 1400 420; do
  axe_check "$REPORT" report "$w"
  axe_check "$TRIAL" trial "$w"
done

echo "== screenshots at 420, 900 and 1400 px (look at them: $OUT/shots)"
mkdir -p "$OUT/shots"
for w in 420 900 1400; do
  for p in "report:$REPORT" "trial:$TRIAL"; do
    shot="$OUT/shots/${p%%:*}-$w.png"
    run_chromium --hide-scrollbars --window-size="$w,3000" --screenshot="$shot" "file://${p#*:}" \
      >/dev/null 2>>"$OUT/chromium.log" || fail "screenshot ${p%%:*} at $w px failed"
    [ "$(stat -c %s "$shot")" -gt 50000 ] || fail "${p%%:*} at $w px: a blank screenshot?"
  done
done

echo "browser test passed: $pixels pixels drawn by WebGL in the report; the trial pages drew," \
  "orbited and zoomed; no serious or critical accessibility violation; screenshots in $OUT/shots"
