"""The paper's figures of one mission (matplotlib, PNG), shared by the demo's report (mission_monitor.py,
from the graph's topics) and the experiments' report (experiments_report.py, from the in-process
runner's trace and geometry files):

  (a) estimates_figure    estimates with 1-sigma bands and truth, where each weight switches off
  (b) information_figure  information 1/var per parameter and its weight gamma over time
  (c) tube_figure         the tube's set Z of the z axis in its phase plane as sigma_m falls
  (d) path_figure         obstacles, global plans (before and after a replan), local plans, flight
  (f) compute_figure      compute time per node against the paper's Table I

Inputs are plain data:
  series    {"t": [s], "m_hat", "Ixx_hat", ..., "var_m", "var_Ixx", ...: [per t]} (the runner's trace
            columns; the monitor builds the same from rattle/estimate)
  plans     [{"t": s, "gamma": [4]}] (summary "plans")
  geometry  {"obstacles": [{"t", "id", "center", "semi_axes"}], "global_plans": [{"t", "points"}],
             "local_plans": [{"t", "points"}], "tube_z": [{"t", "mass_sigma_kg", "vertices"}]}
            (the runner's <stem>_geometry.json; the monitor writes geometry.json)
Each function returns a figure; save() writes it (temporary name, then rename) and closes it.
"""
import math
import os

import yaml

NAMES = ["m", "Ixx", "Iyy", "Izz"]
ESTIMATE_KEYS = [("m_hat", "var_m"), ("Ixx_hat", "var_Ixx"), ("Iyy_hat", "var_Iyy"), ("Izz_hat", "var_Izz")]
UNITS = ["kg", "kg m^2", "kg m^2", "kg m^2"]


def pyplot():
    """matplotlib's pyplot on the non-interactive backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, path, dpi=90):
    """Writes the figure to path atomically and closes it; returns path."""
    import matplotlib.pyplot as plt
    fig.tight_layout()
    tmp = "%s.tmp.%d.png" % (path[:-4], os.getpid())
    fig.savefig(tmp, dpi=dpi)
    os.replace(tmp, path)
    plt.close(fig)
    return path


def load_profile(path):
    """A timing profile (config/timing/*.yaml) as a dict."""
    with open(path) as f:
        return yaml.safe_load(f) or {}


def table_i(prof):
    """{node: (low s, high s)}: the paper's Table I compute times, from a timing profile's `table_i`
    entries (config/timing/astrobee.yaml holds them); prof: the profile's dict or its path."""
    if isinstance(prof, str):
        prof = load_profile(prof)
    out = {}
    for node, entry in (prof.get("nodes") or {}).items():
        t1 = (entry or {}).get("table_i") or {}
        if t1.get("compute"):
            out[node] = tuple(float(v) for v in t1["compute"])
    return out


def weight_off_time(plans, i):
    """Mission time of the first plan with gamma_i = 0 after the last with gamma_i > 0 (None: never on
    or never off)."""
    on = [p["t"] for p in plans if p["gamma"][i] > 0.0]
    if not on:
        return None
    off = [p["t"] for p in plans if p["gamma"][i] == 0.0 and p["t"] > max(on)]
    return min(off) if off else None


def estimates_figure(plt, series, truth, plans, title):
    """(a) estimate, 1-sigma band and truth per parameter; a red line where its weight switches off."""
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    t = series["t"]
    for i, (ax, (k, v)) in enumerate(zip(axes, ESTIMATE_KEYS)):
        est = series[k]
        sd = [math.sqrt(max(x, 0.0)) for x in series[v]]
        ax.fill_between(t, [e - s for e, s in zip(est, sd)], [e + s for e, s in zip(est, sd)], alpha=0.3,
                        label="1 sigma")
        ax.plot(t, est, label="estimate")
        ax.axhline(truth[i], color="k", ls="--", label="truth")
        off = weight_off_time(plans, i)
        if off is not None:
            ax.axvline(off, color="r", label="weight off")
        ax.set_ylabel("%s (%s)" % (NAMES[i], UNITS[i]))
        if est:  # the prior's first seconds would flatten the rest: scale to the last 90 %
            tail = est[len(est) // 10:] or est
            lo, hi = min(tail), max(tail)
            pad = 0.5 * (hi - lo) + 0.1 * abs(truth[i])
            ax.set_ylim(min(lo, truth[i]) - pad, max(hi, truth[i]) + pad)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("mission time (s)")
    fig.suptitle("(a) %s: estimates, 1-sigma bands, truth" % title)
    return fig


def information_figure(plt, series, plans, mission_time_s, alpha, floor, title):
    """(b) information 1/var per parameter (log) with its precision line, and the weight gamma (right axis)."""
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ts = [p["t"] for p in plans]
    for i, (ax, (_, v)) in enumerate(zip(axes, ESTIMATE_KEYS)):
        pairs = [(t, 1.0 / x) for t, x in zip(series["t"], series[v]) if x > 0.0]
        ax.plot([p[0] for p in pairs], [p[1] for p in pairs], "k", label="information 1/var")
        ax.set_yscale("log")
        ax.axhline(1.0 / (alpha * floor[i]), color="gray", ls=":", label="precision 1/(alpha floor)")
        ax.set_ylabel("%s info" % NAMES[i])
        ax2 = ax.twinx()
        if ts:
            gs = [p["gamma"][i] for p in plans]
            ax2.step(ts + [max(mission_time_s or ts[-1], ts[-1])], gs + [gs[-1]], "r", where="post")
        ax2.set_ylabel("gamma", color="r")
    axes[0].legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("mission time (s)")
    fig.suptitle("(b) %s: information per parameter and its weight" % title)
    return fig


def tube_figure(plt, sets, title):
    """(c) Z of the z axis (position error, velocity error) at four times, as sigma_m falls; None without sets."""
    sets = [s for s in sets if s.get("vertices")]
    if not sets:
        return None
    fig, ax = plt.subplots(figsize=(6, 5))
    first = sets[0]
    # The prior's set is orders of magnitude larger than the later ones: it is named in the title only.
    rest = [s for s in sets[1:] if s["mass_sigma_kg"] < 0.1 * first["mass_sigma_kg"]] or sets
    pick = sorted(set([0, len(rest) // 4, len(rest) // 2, len(rest) - 1]))
    cmap = plt.get_cmap("viridis")
    for j, i in enumerate(pick):
        v = rest[i]["vertices"]
        ax.plot([p[0] * 1e3 for p in v] + [v[0][0] * 1e3], [p[1] * 1e3 for p in v] + [v[0][1] * 1e3],
                color=cmap(j / max(1, len(pick) - 1)),
                label="t %.0f s, sigma_m %.3f kg" % (rest[i]["t"], rest[i]["mass_sigma_kg"]))
    ax.set_xlabel("z position error (mm)")
    ax.set_ylabel("z velocity error (mm/s)")
    ax.legend(fontsize=8)
    ext = max(abs(p[0]) for p in first["vertices"]) * 1e3
    ax.set_title("(c) %s: mRPI set Z of the z axis as sigma_m falls\n(first set, t %.0f s, sigma_m %.2f kg: "
                 "+-%.1f mm)" % (title, first["t"], first["mass_sigma_kg"], ext), fontsize=9)
    return fig


def path_figure(plt, geometry, flown_xy, title, bounds=None):
    """(d) top view: obstacles (inserted ones in red), every global plan, the local plans, the flight."""
    import matplotlib.patches as mpatches
    fig, ax = plt.subplots(figsize=(7, 6))
    if bounds is not None:
        lo, hi = bounds
        ax.add_patch(mpatches.Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, ls=":",
                                        color="gray", label="bounds"))
    for o in geometry.get("obstacles", []):
        c, a = o["center"], o["semi_axes"]
        ax.add_patch(mpatches.Ellipse((c[0], c[1]), 2 * a[0], 2 * a[1], alpha=0.3,
                                      color="r" if o["t"] > 0 else "gray",
                                      label="%s (t %.0f s)" % (o["id"], o["t"]) if o["t"] > 0 else None))
    for k, g in enumerate(geometry.get("global_plans", [])):
        pts = g["points"]
        ax.plot([q[0] for q in pts], [q[1] for q in pts], "--", lw=1.5,
                label="global plan %d (t %.0f s)" % (k + 1, g["t"]))
    for k, lp in enumerate(geometry.get("local_plans", [])):
        pts = lp["points"]
        ax.plot([q[0] for q in pts], [q[1] for q in pts], "-", color="tab:green", lw=0.8, alpha=0.7,
                label="local plans" if k == 0 else None)
    if flown_xy and flown_xy[0]:
        ax.plot(flown_xy[0], flown_xy[1], "k", lw=1, label="flown")
    ax.set_aspect("equal")
    ax.set_xlabel("x world (m)")
    ax.set_ylabel("y world (m)")
    ax.legend(fontsize=7, loc="best")
    ax.set_title("(d) %s: obstacles, global plans, local plans, flight (top view)" % title, fontsize=9)
    return fig


def compute_figure(plt, per_component, table, title, ylabel, markers=None):
    """(f) compute time per component (ms, log) beside the paper's Table I band (orange).

    per_component: [(name, [ms values])]. With `markers` (one label per value, e.g. measured mean and
    max) each value is a marker of its own; otherwise the values of a component make a box plot."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    comps = [c for c, v in per_component if v]
    vals = [[x for x in v] for c, v in per_component if v]
    if markers:
        styles = ["o", "v", "s", "D"]
        for j, label in enumerate(markers):
            # (a log axis: a zero, e.g. a node that reported no cycle, is left out)
            xs = [i + 1 for i, v in enumerate(vals) if j < len(v) and v[j] is not None and v[j] > 0.0]
            ys = [v[j] for v in vals if j < len(v) and v[j] is not None and v[j] > 0.0]
            ax.plot(xs, ys, styles[j % len(styles)], ls="none", label=label)
        ax.set_xticks(range(1, len(comps) + 1))
        ax.set_xticklabels([c.replace("_", "\n") for c in comps])
    else:
        ax.boxplot(vals, labels=[c.replace("_", "\n") for c in comps])
    first = True
    for i, c in enumerate(comps):
        if c in table:
            lo, hi = table[c]
            ax.fill_between([i + 0.6, i + 1.4], 1e3 * lo, 1e3 * hi, color="orange", alpha=0.3,
                            label="paper Table I (Astrobee, on orbit)" if first else None)
            first = False
    ax.set_yscale("log")
    ax.set_ylabel(ylabel)
    ax.set_title("(f) %s" % title, fontsize=9)
    ax.legend(fontsize=8)
    return fig
