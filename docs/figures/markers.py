#!/usr/bin/env python3
"""Marker-placement figures of docs/guide.md, one per recording style.

Writes, into OUT_DIR (default: the folder of this script):

- markers-isb-clusters.svg   the canonical landmarks and clusters (conventions.md §2, §3)
- markers-theia3d.svg        Theia3D's segment poses and their origins (conventions.md §2.1)
- markers-probing.svg        the racing set: clusters, and the probe touching the landmarks
- markers-plug-in-gait-upper.svg  Plug-in Gait's upper-body markers

Usage: python3 docs/figures/markers.py [OUT_DIR]

Standard library only, and deterministic: the test crates/cli/tests/it/guide.rs runs it into a
temporary folder and compares the result with the committed files. The body is a schematic
outline in the anatomical position (palms forward), about 500 px for 1.75 m; front views show
the subject's right arm on the viewer's left, back views on the viewer's right.
"""

import math
import os
import sys

PANEL_H = 392
FONT = 12.0  # labels, px
LINE = 14.5  # the height of one line of a label, px
GAP = 3.0  # the least space between two labels of one column, px
CHAR = 0.58  # a character's mean width, in font sizes (DejaVu Sans)
EDGE = 8.0  # the labels' distance from the panel's edge, px
Y0 = 34.0  # the body's top in the panel
BCX = 220.0  # the body's midline, body coordinates
ARM_REACH = 125.0  # from the midline to an arm's outer edge, body coordinates

SKIN = "#eeeae4"
OUTLINE = "#8c8478"
LANDMARK = "#c62828"
CLUSTER = "#1565c0"
PROBED = "#2e7d32"
UNUSED = "#8a8a8a"
POSE = ["#6a1b9a", "#00838f", "#ef6c00", "#2e7d32"]

# The schematic body, front view, right arm (viewer's left), in body coordinates: the body's
# midline at x = BCX; `Panel.to_panel` scales it into the panel.
SHOULDER = (149.0, 132.0)  # the upper arm's top (GH)
ELBOW = (130.0, 262.0)
WRIST = (114.0, 370.0)
HAND_TIP = (104.0, 432.0)


def mirror(p):
    """The point on the other side of the body's midline."""
    return (2 * BCX - p[0], p[1])





def lerp(a, b, t):
    return (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t)


def offset(a, b, t, d):
    """The point a fraction t from a to b, moved d px across the direction a→b: on the front
    view's right arm (drawn downwards on the viewer's left), negative d is lateral (towards
    the viewer's left), positive medial."""
    x, y = lerp(a, b, t)
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy)
    return (x + dy / n * d, y - dx / n * d)


def esc(text):
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def fmt(v):
    return f"{v:.1f}".rstrip("0").rstrip(".")


class Panel:
    """One view of the body with its markers and labels: `left` and `right` px of label
    columns either side of the body, the body drawn at scale `k`; at horizontal offset x0."""

    def __init__(self, title, view, x0, left=170.0, right=170.0, k=0.75):
        self.title = title
        self.view = view
        self.x0 = x0
        self.k = k
        self.left = left
        self.right = right
        self.cx = left + ARM_REACH * k + 10
        self.width = self.cx + ARM_REACH * k + 10 + right
        self.items = []  # extra SVG drawn over the body, panel coordinates
        self.body_items = []  # extra SVG in body coordinates (scaled with it)
        self.dots = []  # (point, style)
        self.labels = {"left": [], "right": []}

    def to_panel(self, p):
        """A body-coordinate point in panel pixels."""
        return (self.cx + (p[0] - BCX) * self.k, Y0 + p[1] * self.k)

    def place(self, p):
        """A front-view point in this view (the back view shows the right side on the
        viewer's right)."""
        return self.to_panel(mirror(p) if self.view == "back" else p)

    def marker(self, p, text, style="landmark", column=None):
        """A marker at front-view point p, labelled in a column ("left"/"right", by default
        the side the point is on)."""
        q = self.place(p)
        self.dots.append((q, style))
        col = column or ("left" if q[0] < self.cx else "right")
        self.labels[col].append((q, text, style))

    def cluster(self, points, text, column=None):
        """Three (or more) cluster markers labelled once."""
        qs = [self.place(p) for p in points]
        for q in qs:
            self.dots.append((q, "cluster"))
        c = (sum(q[0] for q in qs) / len(qs), sum(q[1] for q in qs) / len(qs))
        col = column or ("left" if c[0] < self.cx else "right")
        self.labels[col].append((c, text, "cluster"))

    def svg(self):
        out = [f'<g transform="translate({fmt(self.x0)},0)">']
        out.append(
            f'<text x="{fmt(self.cx)}" y="20" text-anchor="middle" font-weight="bold" '
            f'font-size="{FONT + 1.5}">{esc(self.title)}</text>'
        )
        k = self.k
        if self.view in ("front", "back"):
            out.append(f'<g transform="matrix({k} 0 0 {k} {fmt(self.cx - BCX * k)} {fmt(Y0)})">')
            out.extend(body(self.view))
            out.extend(self.body_items)
            out.append("</g>")
        out.extend(self.items)
        out.extend(self.leaders_and_labels())
        for q, style in self.dots:
            out.append(dot(q, style))
        out.append("</g>")
        return out

    def leaders_and_labels(self):
        out = []
        for col, x_text, anchor, room in (
            ("left", EDGE, "start", self.left - EDGE),
            ("right", self.width - EDGE, "end", self.right - EDGE),
        ):
            per_line = int(room / (FONT * CHAR))
            # Top to bottom; at one height the dot nearer the column first (no crossing).
            entries = sorted(
                self.labels[col],
                key=lambda e: (round(e[0][1] / 10), e[0][0] if col == "left" else -e[0][0]),
            )
            blocks = [wrap(text, per_line) for _, text, _ in entries]
            heights = [LINE * len(b) for b in blocks]
            # Each label's first line at its dot's height, never over the label above.
            tops = []
            for (q, _, _), h in zip(entries, heights):
                top = q[1] - LINE / 2
                if tops:
                    top = max(top, tops[-1] + heights[len(tops) - 1] + GAP)
                tops.append(top)
            # Keep the column inside the panel: shift it up when it overflows.
            if tops and tops[-1] + heights[-1] > PANEL_H - 4:
                tops[-1] = PANEL_H - 4 - heights[-1]
                for i in range(len(tops) - 2, -1, -1):
                    tops[i] = min(tops[i], tops[i + 1] - heights[i] - GAP)
            # Leaders run level from the label to the column's inner edge, then straight to
            # the dot: from one edge, labels in the dots' order do not cross.
            inner = self.left - 2 if col == "left" else self.width - self.right + 2
            for (q, _, style), block, top in zip(entries, blocks, tops):
                width = len(block[0]) * FONT * CHAR
                xe = x_text + width + 3 if anchor == "start" else x_text - width - 3
                ye = top + LINE / 2
                knee = max(inner, xe) if col == "left" else min(inner, xe)
                out.append(
                    f'<polyline points="{fmt(xe)},{fmt(ye)} {fmt(knee)},{fmt(ye)} {fmt(q[0])},{fmt(q[1])}" '
                    f'fill="none" stroke="#a0a0a0" stroke-width="0.8"/>'
                )
                for i, text in enumerate(block):
                    out.append(label(x_text, top + LINE * i + LINE * 0.75, text, anchor, style, name=i == 0))
        return out


def wrap(text, per_line):
    """A label's lines: "NAME|description" as NAME and the description, wrapped at per_line
    characters (the name in bold on the first line)."""
    name, _, desc = text.partition("|")
    out = []
    cur = name
    for w in desc.split():
        if len(cur) + 1 + len(w) > per_line:
            out.append(cur)
            cur = w
        else:
            cur = f"{cur} {w}"
    out.append(cur)
    return out


def label(x, y, text, anchor, style, name=False):
    """A label line; on the first line (name=True) the first word is the name, in bold and
    in its style's colour."""
    color = {"landmark": LANDMARK, "cluster": CLUSTER, "probed": PROBED, "virtual": "#424242",
             "unused": UNUSED, "pose": "#212121", "probe": "#37474f"}.get(style, "#212121")
    head = f'<text x="{fmt(x)}" y="{fmt(y)}" text-anchor="{anchor}" font-size="{FONT}" fill="#424242">'
    if not name:
        return head + esc(text) + "</text>"
    first, _, rest = text.partition(" ")
    tail = f" {esc(rest)}" if rest else ""
    return head + f'<tspan font-weight="bold" fill="{color}">{esc(first)}</tspan>{tail}</text>'


def dot(q, style):
    x, y = fmt(q[0]), fmt(q[1])
    if style == "landmark":
        return f'<circle cx="{x}" cy="{y}" r="4.6" fill="{LANDMARK}" stroke="white" stroke-width="1"/>'
    if style == "cluster":
        return f'<circle cx="{x}" cy="{y}" r="4.2" fill="{CLUSTER}" stroke="white" stroke-width="1"/>'
    if style == "virtual":
        return f'<circle cx="{x}" cy="{y}" r="4.6" fill="white" stroke="#424242" stroke-width="1.6"/>'
    if style in ("probed", "unused"):
        c = PROBED if style == "probed" else UNUSED
        return (f'<g stroke="{c}" stroke-width="1.6" fill="none"><circle cx="{x}" cy="{y}" r="5.5"/>'
                f'<line x1="{fmt(q[0] - 8)}" y1="{y}" x2="{fmt(q[0] + 8)}" y2="{y}"/>'
                f'<line x1="{x}" y1="{fmt(q[1] - 8)}" x2="{x}" y2="{fmt(q[1] + 8)}"/></g>')
    if style == "probe":
        return f'<circle cx="{x}" cy="{y}" r="3.4" fill="#37474f" stroke="white" stroke-width="0.8"/>'
    if style == "pose":
        return f'<circle cx="{x}" cy="{y}" r="5.2" fill="#212121" stroke="white" stroke-width="1.2"/>'
    raise ValueError(style)


def limb(a, b, width):
    """A limb: a thick rounded stroke with an outline."""
    d = f"M{fmt(a[0])},{fmt(a[1])} L{fmt(b[0])},{fmt(b[1])}"
    return [
        f'<path d="{d}" stroke="{OUTLINE}" stroke-width="{width + 2.4}" stroke-linecap="round"/>',
        f'<path d="{d}" stroke="{SKIN}" stroke-width="{width}" stroke-linecap="round"/>',
    ]


def body(view):
    """The schematic outline (front and back views share it; the back view adds the spine
    line and the scapulae)."""
    out = []
    arms = []
    for side in (lambda p: p, mirror):
        arms.append((side(SHOULDER), side(ELBOW), side(WRIST), side(HAND_TIP)))
    # Arms under the torso's outline.
    for s, e, w, h in arms:
        out += limb(s, e, 30)
        out += limb(e, w, 25)
        out += limb(w, lerp(w, h, 0.75), 20)
    torso = [(148, 118), (292, 118), (278, 320), (162, 320)]
    pelvis = [(162, 318), (278, 318), (290, 360), (150, 360)]
    for poly in (pelvis, torso):
        pts = " ".join(f"{fmt(x)},{fmt(y)}" for x, y in poly)
        out.append(f'<polygon points="{pts}" fill="{SKIN}" stroke="{OUTLINE}" stroke-width="1.2" stroke-linejoin="round"/>')
    # Shoulders rounded over the arms' tops.
    for s in (SHOULDER, mirror(SHOULDER)):
        out.append(f'<circle cx="{fmt(s[0] + (6 if s[0] < BCX else -6))}" cy="{fmt(s[1] - 2)}" r="17" fill="{SKIN}"/>')
    # Legs (stubs).
    for x in (184, 256):
        out += limb((x, 362), (x + (-2 if x < BCX else 2), 450), 34)
    out.append(f'<rect x="{fmt(BCX - 14)}" y="90" width="28" height="30" fill="{SKIN}" stroke="{OUTLINE}" stroke-width="1.2"/>')
    out.append(f'<circle cx="{fmt(BCX)}" cy="64" r="30" fill="{SKIN}" stroke="{OUTLINE}" stroke-width="1.2"/>')
    if view == "front":
        # Clavicles and the sternum.
        for s in (1, -1):
            out.append(f'<path d="M{fmt(BCX + 6 * s)},124 Q{fmt(BCX + 40 * s)},118 {fmt(BCX + 64 * s)},120" fill="none" stroke="{OUTLINE}" stroke-width="1"/>')
        out.append(f'<line x1="{fmt(BCX)}" y1="126" x2="{fmt(BCX)}" y2="204" stroke="{OUTLINE}" stroke-width="1" stroke-dasharray="3,3"/>')
        # Face: nose hint so that front and back differ at a glance.
        out.append(f'<path d="M{fmt(BCX)},60 l-4,12 h8" fill="none" stroke="{OUTLINE}" stroke-width="1"/>')
    else:
        out.append(f'<line x1="{fmt(BCX)}" y1="104" x2="{fmt(BCX)}" y2="316" stroke="{OUTLINE}" stroke-width="1" stroke-dasharray="4,3"/>')
        for s in (1, -1):
            pts = [(BCX + 22 * s, 140), (BCX + 62 * s, 134), (BCX + 36 * s, 214)]
            out.append('<polygon points="' + " ".join(f"{fmt(x)},{fmt(y)}" for x, y in pts)
                       + f'" fill="none" stroke="{OUTLINE}" stroke-width="1"/>')
    return out


def document(panels, legend, height=PANEL_H + 34):
    x = 0.0
    for p in panels:
        p.x0 = x
        x += p.width
    width = x
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{fmt(width)}" height="{fmt(height)}" '
        f'viewBox="0 0 {fmt(width)} {fmt(height)}" font-family="DejaVu Sans, Verdana, sans-serif">',
        f'<rect width="{fmt(width)}" height="{fmt(height)}" fill="white"/>',
    ]
    for p in panels:
        out += p.svg()
        if p is not panels[-1]:
            xs = fmt(p.x0 + p.width)
            out.append(f'<line x1="{xs}" y1="8" x2="{xs}" y2="{fmt(PANEL_H)}" stroke="#dddddd"/>')
    x = 14.0
    y = height - 12
    for style, text in legend:
        out.append(dot((x, y - 4), style))
        out.append(label(x + 10, y, text, "start", "pose"))
        x += 30 + len(text) * FONT * CHAR
    out.append("</svg>")
    return "\n".join(out) + "\n"


# Points on the front view's right arm: lateral is negative, medial positive.
def on_upper_arm(t, d):
    return offset(SHOULDER, ELBOW, t, d)


def on_forearm(t, d):
    return offset(ELBOW, WRIST, t, d)


def on_hand(t, d):
    return offset(WRIST, HAND_TIP, t, d)


# Landmarks of the front view (right side).
IJ = (BCX, 122.0)
PX = (BCX, 204.0)
SC = (BCX - 12, 126.0)
AC = (157.0, 119.0)
EL = on_forearm(0.0, -13)
EM = on_forearm(0.0, 14)
RS = on_forearm(1.0, -11)
US = on_forearm(1.0, 11)
MH2 = on_hand(0.62, -9)
MH5 = on_hand(0.62, 9)
C7 = (BCX, 106.0)
T8 = (BCX, 196.0)


def isb_clusters():
    front = Panel("Front", "front", 0, left=195, right=122)
    front.marker(IJ, "IJ|jugular notch", column="right")
    front.marker(PX, "PX|xiphoid process", column="right")
    front.marker(SC, "RSC|sternoclavicular joint", column="left")
    front.marker(AC, "RAC|acromioclavicular joint")
    front.cluster([(176, 128), (186, 124), (182, 133)], "RCL1…|clavicle cluster")
    front.marker(on_upper_arm(0.07, -1), "RGH|shoulder centre: a marker, SHA/SHP or SCoRE", style="virtual")
    front.marker(on_upper_arm(0.12, 10), "RSHA|shoulder, anterior")
    front.cluster([on_upper_arm(0.45, -8), on_upper_arm(0.6, -9), on_upper_arm(0.52, 1)], "RUA1…|upper-arm cluster")
    front.marker(EL, "REL|lateral epicondyle")
    front.marker(EM, "REM|medial epicondyle")
    front.cluster([on_forearm(0.45, -6), on_forearm(0.6, -7), on_forearm(0.53, 3)], "RFA1…|forearm cluster")
    front.marker(RS, "RRS|radial styloid")
    front.marker(US, "RUS|ulnar styloid")
    front.marker(MH2, "RMH2|2nd metacarpal head")
    front.marker(MH5, "RMH5|5th metacarpal head")
    back = Panel("Back", "back", 0, left=10, right=162)
    back.marker(C7, "C7|7th cervical vertebra", column="right")
    back.marker(T8, "T8|8th thoracic vertebra", column="right")
    back.cluster([(BCX + 22, 232), (BCX + 40, 236), (BCX + 30, 252)], "TH1…|thorax cluster (here, or on the sternum)", column="right")
    back.marker(on_upper_arm(0.12, 8), "RSHP|shoulder, posterior")
    back.cluster([on_hand(0.3, -5), on_hand(0.45, 4), on_hand(0.2, 6)], "RHA1…|hand cluster")
    return document(
        [front, back],
        [("landmark", "landmark marker"), ("cluster", "cluster marker (3 or more per segment)"),
         ("virtual", "joint centre, computed")],
    )


def line(a, b, color, width, opacity=1.0, cap="round", extra=""):
    return (f'<line x1="{fmt(a[0])}" y1="{fmt(a[1])}" x2="{fmt(b[0])}" y2="{fmt(b[1])}" '
            f'stroke="{color}" stroke-width="{width}" stroke-opacity="{opacity}" '
            f'stroke-linecap="{cap}"{extra}/>')


def theia3d():
    front = Panel("Theia3D poses (front)", "front", 0, left=150, right=172)
    neck = (BCX, 112.0)
    for side in (lambda p: p, mirror):
        for (a, b), c in zip(((SHOULDER, ELBOW), (ELBOW, WRIST), (WRIST, lerp(WRIST, HAND_TIP, 0.75))), POSE[:3]):
            front.body_items.append(line(side(a), side(b), c, 8, 0.75))
        front.body_items.append(line(neck, (side(SHOULDER)[0], 122.0), POSE[3], 8, 0.6))
    front.body_items.append(line(neck, (BCX, 300.0), POSE[3], 8, 0.6))
    for p, text, col in [
        (neck, "torso_4X4|and r_/l_clavicle_4X4: at the base of the neck (orientations only)", "right"),
        (SHOULDER, "r_uarm_4X4|origin at the shoulder: GH", "left"),
        (ELBOW, "r_larm_4X4|origin at the elbow: EJC", "left"),
        (WRIST, "r_hand_4X4|origin at the wrist: WJC", "left"),
        (mirror(SHOULDER), "l_uarm_4X4|GH", "right"),
        (mirror(ELBOW), "l_larm_4X4|EJC", "right"),
        (mirror(WRIST), "l_hand_4X4|WJC", "right"),
    ]:
        front.marker(p, text, style="pose", column=col)
    # The right upper arm, enlarged, with its local axes at its origin.
    axes = Panel("Axes of r_uarm_4X4", "none", 0, left=0, right=0)
    axes.width = 330.0
    o = (132.0, 120.0)
    e = (118.0, 330.0)
    axes.items += limb(o, e, 56)
    axes.items.append(line(o, e, POSE[0], 8, 0.75))
    axes.items.append('<defs><marker id="ah" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" '
                      'markerHeight="7" orient="auto"><path d="M0,0 L10,5 L0,10 z" fill="#212121"/></marker></defs>')
    dz = (o[0] - e[0], o[1] - e[1])
    n = math.hypot(*dz)
    z_tip = (o[0] + dz[0] / n * 70, o[1] + dz[1] / n * 70)
    x_tip = (o[0] - 100, o[1] - 6)
    arrow = ' marker-end="url(#ah)"'
    axes.items.append(line(o, z_tip, "#212121", 2, extra=arrow))
    axes.items.append(line(o, x_tip, "#212121", 2, extra=arrow))
    axes.items.append(label(z_tip[0] + 8, z_tip[1] + 6, "Z proximal (ISB Y)", "start", "pose", name=True))
    axes.items.append(label(x_tip[0] - 16, x_tip[1] + 22, "X subject's right", "start", "pose", name=True))
    axes.items.append(label(x_tip[0] - 16, x_tip[1] + 22 + LINE, "(ISB Z)", "start", "pose"))
    y_at = (o[0] + 30, o[1] + 34)
    axes.items.append(f'<circle cx="{fmt(y_at[0])}" cy="{fmt(y_at[1])}" r="7" fill="white" stroke="#212121" stroke-width="1.6"/>')
    axes.items.append(f'<circle cx="{fmt(y_at[0])}" cy="{fmt(y_at[1])}" r="2" fill="#212121"/>')
    axes.items.append(label(y_at[0] + 12, y_at[1] + 4, "Y anterior, towards you", "start", "pose", name=True))
    axes.items.append(label(y_at[0] + 12, y_at[1] + 4 + LINE, "(ISB X)", "start", "pose"))
    axes.items.append(label(o[0] + 12, o[1] + 4, "origin GH", "start", "pose", name=True))
    axes.items.append(f'<circle cx="{fmt(e[0])}" cy="{fmt(e[1])}" r="4" fill="white" stroke="#212121" stroke-width="1.4"/>')
    axes.items.append(label(e[0] + 36, e[1] - 6, "distal end", "start", "pose", name=True))
    axes.items.append(label(e[0] + 36, e[1] - 6 + LINE, "(0, 0, −length)", "start", "pose"))
    axes.dots.append((o, "pose"))
    return document([front, axes], [("pose", "pose origin: the segment's proximal joint centre")])


def probe(panel, tip, angle_deg, used=True):
    """The racing set's digitising probe touching `tip` (panel coordinates), its shaft at
    `angle_deg` from +x (screen, y down): markers at 86, 131 and 175 mm from the tip, two rows
    16 mm either side of the shaft (kineticstoolkit's geometry), drawn twice the body's scale
    (the body is about 0.29 px/mm before its panel's scale) to be seen."""
    a = math.radians(angle_deg)
    u = (math.cos(a), math.sin(a))
    v = (-u[1], u[0])
    scale = 2 * 0.29 * panel.k
    end = (tip[0] + u[0] * 190 * scale, tip[1] + u[1] * 190 * scale)
    color = "#37474f" if used else UNUSED
    panel.items.append(line(tip, end, color, 3))
    for along in (86.4, 130.9, 175.4):
        for across in (-15.8, 15.9):
            p = (tip[0] + (u[0] * along + v[0] * across) * scale, tip[1] + (u[1] * along + v[1] * across) * scale)
            q = (tip[0] + u[0] * along * scale, tip[1] + u[1] * along * scale)
            panel.items.append(line(q, p, color, 1.2))
            panel.dots.append((p, "probe"))
    return end


def probing():
    front = Panel("Front", "front", 0, left=208, right=150)
    front.marker(AC, "AcromionR|→ RGH, probed; stands in for the shoulder centre", style="probed")
    front.cluster([on_upper_arm(0.45, -8), on_upper_arm(0.6, -9), on_upper_arm(0.52, 1)], "ArmR1–3|→ RUA1–3, upper-arm cluster")
    front.marker(EL, "LateralEpicondyleR|→ REL, a marker of the static trial")
    front.marker(EM, "MedialEpicondyleR|→ REM, probed", style="probed")
    front.cluster([on_forearm(0.45, -6), on_forearm(0.6, -7), on_forearm(0.53, 3)], "ForearmR1–3|→ RFA1–3, forearm cluster")
    front.marker(RS, "RadialStyloidR|→ RRS, probed", style="probed")
    front.marker(US, "UlnarStyloidR|→ RUS, probed", style="probed")
    end = probe(front, front.to_panel(EM), -30)
    front.labels["right"].append((end, "Probe1–6|the probe (ktk-racing, drawn twice its size), its tip on the landmark", "probe"))
    back = Panel("Back", "back", 0, left=10, right=190)
    ole = offset(ELBOW, WRIST, 0.06, 0)
    back.marker(ole, "OlecraneR|the olecranon: not a landmark of the model, left out", style="unused")
    back.cluster([on_hand(0.3, -5), on_hand(0.45, 4), on_hand(0.2, 6)], "GloveR1–3|→ RHA1–3, hand cluster; not used (no MH2/MH5)")
    probe(back, back.place(ole), 205, used=False)
    return document(
        [front, back],
        [("probed", "landmark from its probing trial"), ("landmark", "marker"),
         ("cluster", "cluster marker"), ("probe", "probe marker")],
    )


def plug_in_gait():
    front = Panel("Front", "front", 0, left=200, right=122)
    front.marker(IJ, "CLAV|jugular notch", column="right")
    front.marker(PX, "STRN|xiphoid process", column="right")
    front.marker(AC, "RSHO|acromioclavicular joint")
    front.marker(on_upper_arm(0.5, -15), "RUPA|upper arm, lateral, between shoulder and elbow")
    front.marker(EL, "RELB|lateral epicondyle")
    front.marker(on_forearm(0.5, -12), "RFRM|forearm")
    front.marker(RS, "RWRA|wrist bar, thumb side (radial styloid)")
    front.marker(US, "RWRB|wrist bar, little-finger side (ulnar styloid)")
    back = Panel("Back", "back", 0, left=10, right=170)
    back.marker(C7, "C7|7th cervical vertebra", column="right")
    back.marker((BCX, 222.0), "T10|10th thoracic vertebra", column="right")
    back.marker((BCX - 36, 172.0), "RBAK|right scapula (asymmetric: there is no LBAK)")
    back.marker(on_hand(0.48, -6), "RFIN|just proximal to the 2nd metacarpal head")
    return document(
        [front, back],
        [("landmark", "marker; the left side has the same with L (LSHO, LUPA, …)")],
    )


FIGURES = {
    "markers-isb-clusters.svg": isb_clusters,
    "markers-theia3d.svg": theia3d,
    "markers-probing.svg": probing,
    "markers-plug-in-gait-upper.svg": plug_in_gait,
}


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    os.makedirs(out, exist_ok=True)
    for name, make in FIGURES.items():
        with open(os.path.join(out, name), "w", encoding="utf-8", newline="\n") as f:
            f.write(make())


if __name__ == "__main__":
    main()
