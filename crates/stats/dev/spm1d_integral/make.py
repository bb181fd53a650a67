#!/usr/bin/env python3
"""Permutation cluster p-values with the integral metric, from spm1d (dev only; never in CI).

spm1d is GPL-3: it is used here only as an *oracle*; none of its code is copied into
armdyn-stats. The JSON written here holds the inputs and spm1d's outputs only.

Usage (from the repository root):
    python3 -m venv .venv && .venv/bin/pip install spm1d
    .venv/bin/python crates/stats/dev/spm1d_integral/make.py

Writes crates/stats/dev/spm1d_integral/spm1d_integral.json: a list of cohorts, each with
    name, ya, yb            the curves (J x Q), built deterministically (no random numbers)
    alpha, two_tailed
    n_perm                  relabelings spm1d evaluated (all: iterations=-1, so p is exact)
    zstar                   spm1d's permutation threshold
    clusters                [{endpoints, metric_value, p}] with
                            cluster_metric='MaxClusterIntegral' (spm1d's default)
    extent_clusters         the same with cluster_metric='MaxClusterExtent'

One-tailed tests only: spm1d caps a non-parametric cluster p at alpha and, two-tailed,
doubles a p computed from the positive clusters of half the relabelings, which the
two-tailed test in armdyn-stats does not do (it scores |t| clusters of every relabeling
pair); one-tailed the two definitions coincide wherever spm1d's p is below alpha.
"""
import json
import os

import numpy as np
import spm1d

HERE = os.path.dirname(os.path.abspath(__file__))


def base(q):
    x = np.linspace(0.0, 1.0, q)
    return x, 20.0 * np.sin(np.pi * x)


def wiggle(x, k):
    # Subject-specific smooth deviation: no random numbers, so the cohort is reproducible.
    return 1.5 * np.sin(2 * np.pi * x * (1 + 0.37 * k) + 1.3 * k) + 0.8 * np.cos(
        3 * np.pi * x + 0.9 * k
    )


def two_bumps(n_a, n_b, q=101):
    """A large bump at 30 % and a smaller one at 75 % (B above A)."""
    x, y0 = base(q)
    bump = 6.0 * np.exp(-0.5 * ((x - 0.3) / 0.08) ** 2) + 3.2 * np.exp(
        -0.5 * ((x - 0.75) / 0.05) ** 2
    )
    ya = [y0 + wiggle(x, k) for k in range(n_a)]
    yb = [y0 + bump + wiggle(x, k + 17) for k in range(n_b)]
    return np.array(ya), np.array(yb)


def whole_domain(n_a, n_b, q=101):
    """B above A everywhere (the demo's design: a posture difference over the whole movement)."""
    x, y0 = base(q)
    ya = [y0 + 0.4 * wiggle(x, k) for k in range(n_a)]
    yb = [y0 + 8.0 + 0.4 * wiggle(x, k + 5) for k in range(n_b)]
    return np.array(ya), np.array(yb)


def clusters(ti):
    return [
        {
            "endpoints": [float(c.endpoints[0]), float(c.endpoints[1])],
            "metric_value": float(c.metric_value),
            "p": float(c.P),
        }
        for c in ti.clusters
    ]


def cohort(name, ya, yb, alpha=0.05):
    # t = yb - ya as spm1d.stats.nonparam.ttest2(yb, ya): clusters above +t*.
    snpm = spm1d.stats.nonparam.ttest2(yb, ya)
    ti = snpm.inference(alpha, two_tailed=False, iterations=-1, cluster_metric="MaxClusterIntegral")
    snpm_e = spm1d.stats.nonparam.ttest2(yb, ya)
    te = snpm_e.inference(alpha, two_tailed=False, iterations=-1, cluster_metric="MaxClusterExtent")
    d = {
        "name": name,
        "spm1d_version": spm1d.__version__,
        "alpha": alpha,
        "two_tailed": False,
        "ya": yb.tolist(),
        "yb": ya.tolist(),
        "n_perm": int(snpm.mgr.nPermActual),
        "zstar": float(ti.zstar),
        "clusters": clusters(ti),
        "extent_clusters": clusters(te),
    }
    print(
        f"{name}: n_perm={d['n_perm']} zstar={d['zstar']:.6f} integral "
        f"{[(round(c['endpoints'][0], 2), round(c['endpoints'][1], 2), round(c['p'], 5)) for c in d['clusters']]} "
        f"extent {[round(c['p'], 5) for c in d['extent_clusters']]}"
    )
    return d


def main():
    out = [
        cohort("two_bumps_5v5", *two_bumps(5, 5)),
        cohort("two_bumps_5v6", *two_bumps(5, 6)),
        cohort("whole_domain_4v4", *whole_domain(4, 4)),
    ]
    with open(os.path.join(HERE, "spm1d_integral.json"), "w") as f:
        json.dump(out, f, separators=(",", ":"))


if __name__ == "__main__":
    main()
