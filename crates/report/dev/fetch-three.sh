#!/usr/bin/env bash
# Refreshes crates/report/assets/three.module.min.js (inlined into the pages by
# src/page.rs) from the npm registry. three.js is MIT-licensed; the file keeps its
# licence header and assets/three.LICENSE is the package's LICENSE.
#
# Version: r170 (0.170.0) is the last release whose build/three.module.min.js is one
# self-contained ES module; from r171 on, three.module(.min).js imports ./three.core.js,
# which a single inlined data: module cannot do.
set -euo pipefail
VERSION="${1:-0.170.0}"
cd "$(dirname "$0")/.."
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && npm pack --silent "three@$VERSION" >/dev/null && tar xzf "three-$VERSION.tgz")
src="$tmp/package/build/three.module.min.js"
[ -f "$src" ] || { echo "three@$VERSION has no build/three.module.min.js" >&2; exit 1; }
if grep -q "from\"\./" "$src"; then
  echo "three@$VERSION build/three.module.min.js imports other files: not self-contained" >&2
  exit 1
fi
head -c 200 "$src" | grep -q "@license" || { echo "licence header missing" >&2; exit 1; }
cp "$src" assets/three.module.min.js
cp "$tmp/package/LICENSE" assets/three.LICENSE
echo "assets/three.module.min.js <- three@$VERSION ($(wc -c <assets/three.module.min.js) bytes)"
