#!/usr/bin/env python3
"""The browser test's accessibility check (.ci/browser-test.sh).

inject PAGE COPY: writes COPY, the page with axe-core (.axe.min.js beside it) run after load;
    the result goes into the DOM: <pre id="axe-result"> (the violations as JSON) and, on
    <body>, data-axe="done" and data-overflow-px (how far the page overflows sideways).
judge DOM OUT NAME WIDTH: reads the dumped DOM, writes the violations to OUT, prints them, and
    exits non-zero on any serious or critical violation, or at 420 px or less on any sideways
    overflow.
"""
import html
import json
import re
import sys

INJECT = """<script src=".axe.min.js"></script>
<script>
window.addEventListener('load', function () {
  setTimeout(function () {
    var de = document.documentElement;
    document.body.dataset.overflowPx = String(Math.max(0, de.scrollWidth - de.clientWidth));
    axe.run(document, { resultTypes: ['violations'] }).then(function (r) {
      var el = document.createElement('pre');
      el.id = 'axe-result';
      el.textContent = JSON.stringify(r.violations.map(function (v) {
        return { id: v.id, impact: v.impact, help: v.help, nodes: v.nodes.length,
          targets: v.nodes.slice(0, 5).map(function (n) { return n.target.join(' '); }) };
      }));
      document.body.appendChild(el);
      document.body.dataset.axe = 'done';
    }).catch(function (e) { document.body.dataset.axe = 'error: ' + e.message; });
  }, 300);
});
</script>
"""


def inject(page, copy):
    s = open(page, encoding="utf-8").read()
    i = s.rindex("</body>")
    open(copy, "w", encoding="utf-8").write(s[:i] + INJECT + s[i:])


def judge(dom, out, name, width):
    s = open(dom, encoding="utf-8").read()
    m = re.search(r"<body[^>]*>", s)
    body = m.group(0) if m else ""
    if 'data-axe="done"' not in body:
        print(f"   axe did not run in {name}: {body or 'no <body>'}", file=sys.stderr)
        return 1
    m = re.search(r'<pre id="axe-result">(.*?)</pre>', s, re.S)
    violations = json.loads(html.unescape(m.group(1)))
    with open(out, "w", encoding="utf-8") as f:
        json.dump(violations, f, indent=1)
    overflow = int(re.search(r'data-overflow-px="(\d+)"', body).group(1))
    counts = {}
    for v in violations:
        counts[v["impact"]] = counts.get(v["impact"], 0) + 1
    shown = ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) or "none"
    print(f"   {name} at {width} px: rules violated: {shown}; sideways overflow {overflow} px")
    for v in violations:
        print(f"     {v['impact']}: {v['id']} ({v['nodes']} node(s)): {v['help']}; e.g. {v['targets'][:2]}")
    bad = [v for v in violations if v["impact"] in ("serious", "critical")]
    if int(width) <= 420 and overflow > 0:
        print(f"   {name} overflows sideways by {overflow} px at {width} px", file=sys.stderr)
        return 1
    return 1 if bad else 0


if __name__ == "__main__":
    if sys.argv[1] == "inject":
        inject(sys.argv[2], sys.argv[3])
    elif sys.argv[1] == "judge":
        sys.exit(judge(*sys.argv[2:6]))
    else:
        sys.exit(f"unknown command {sys.argv[1]}")
