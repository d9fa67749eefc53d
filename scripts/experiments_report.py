#!/usr/bin/env python3
"""Summary, report and figures of `make experiments` (informative against Gamma = 0).

    experiments_report.py EXPERIMENTS_DIR

EXPERIMENTS_DIR holds one runner output folder per (scenario, weighting), named
<scenario>_<weighting>/ with its runs.json and the runner's --trace CSVs (figures (a), (b) use
the first seed's). Writes EXPERIMENTS_DIR/summary.json, EXPERIMENTS_DIR/report.md and the figures
EXPERIMENTS_DIR/fig_*.png. Runs of the same seed in different modes are paired: they share the
scenario, the noise and the actuation error, so their differences are the weighting's alone.

A parameter that never reaches its precision counts as the mission limit (the scenario's
timing.duration) in the time-to-precision statistics.
"""
import argparse
import csv
import json
import math
import os
import random
import statistics
import sys

import yaml

import mission_figures as figs

NAMES = ["m", "Ixx", "Iyy", "Izz"]
MODES = ["covariance", "none", "fixed"]


def load_runs(folder):
    with open(os.path.join(folder, "runs.json")) as f:
        return json.load(f)


def med(v):
    return statistics.median(v) if v else None


def pct(v, q):
    if not v:
        return None
    s = sorted(v)
    k = (len(s) - 1) * q
    lo, hi = int(math.floor(k)), int(math.ceil(k))
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def success(r):
    return bool(r["goal_reached"]) and r["collisions"] == 0 and not r["left_bounds"]


def ttp(r, i, limit):
    v = r["time_to_precision_s"][i]
    return limit if v is None or v < 0 else v


def abs_err_pct(r, i):
    return 100.0 * abs(r["estimate"][i] - r["truth"][i]) / r["truth"][i]


def mode_summary(runs, limit):
    ok = [r for r in runs if success(r)]
    goal_times = [r["time_to_goal_s"] for r in runs if r["goal_reached"]]
    return {
        "runs": len(runs),
        "success_rate": len(ok) / len(runs) if runs else 0.0,
        "collisions": sum(r["collisions"] for r in runs),
        "min_clearance_m": min(r["min_clearance_m"] for r in runs) if runs else None,
        "median_time_s": med(goal_times),
        "median_fuel_Ns": med([r["fuel_Ns"] for r in runs]),
        "median_abs_error_pct": {n: med([abs_err_pct(r, i) for r in runs]) for i, n in enumerate(NAMES)},
        "median_sigma": {n: med([r["sigma"][i] for r in runs]) for i, n in enumerate(NAMES)},
        "median_time_to_precision_s": {n: med([ttp(r, i, limit) for r in runs]) for i, n in enumerate(NAMES)},
        "nees_mean": statistics.mean([r["nees"] for r in runs]) if runs else None,
    }


def bootstrap_ci(diffs, rng, n=2000, stat=statistics.median):
    """95 % percentile bootstrap interval of stat over paired differences."""
    if len(diffs) < 2:
        return (None, None)
    vals = sorted(stat([rng.choice(diffs) for _ in diffs]) for _ in range(n))
    return (vals[int(0.025 * n)], vals[int(0.975 * n) - 1])


def fmt(v, digits=3):
    if v is None:
        return "-"
    if isinstance(v, float):
        if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e4):
            return "%.2e" % v
        return ("%." + str(digits) + "g") % v
    return str(v)


def metrics(limit):
    """(label, function of a run) of the per-run quantities compared between modes."""
    out = [("fuel (N s)", lambda r: r["fuel_Ns"]),
           ("time to goal (s)", lambda r: r["time_to_goal_s"] if r["goal_reached"] else None)]
    for i, n in enumerate(NAMES):
        out.append(("final sigma %s" % n, lambda r, i=i: r["sigma"][i]))
    for i, n in enumerate(NAMES):
        out.append(("|error| %s (%%)" % n, lambda r, i=i: abs_err_pct(r, i)))
    for i, n in enumerate(NAMES):
        out.append(("time to precision %s (s)" % n, lambda r, i=i: ttp(r, i, limit)))
    out.append(("NEES", lambda r: r["nees"]))
    return out


def paired(a_runs, b_runs, f):
    b = {r["seed"]: r for r in b_runs}
    pairs = []
    for r in a_runs:
        if r["seed"] in b:
            x, y = f(r), f(b[r["seed"]])
            if x is not None and y is not None:
                pairs.append((x, y))
    return pairs


def trace(path):
    cols = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            for k, v in row.items():
                cols.setdefault(k, []).append(float(v))
    return cols


def figures(out, data, limits, floors, table1, plt):
    written = []

    def save(fig, name):
        written.append(figs.save(fig, os.path.join(out, name)))
    # (e) informative against Gamma = 0: distributions per parameter.
    for name, modes in data.items():
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
        present = [m for m in MODES if m in modes]
        for ax, (title, f) in zip(axes, [
                ("final sigma / truth (%)", lambda r, i: 100.0 * r["sigma"][i] / r["truth"][i]),
                ("time to precision (s)", lambda r, i: ttp(r, i, limits[name])),
                ("|error| (%)", lambda r, i: abs_err_pct(r, i))]):
            pos, vals, labels = [], [], []
            for i, n in enumerate(NAMES):
                for j, m in enumerate(present):
                    pos.append(i * (len(present) + 1) + j)
                    vals.append([f(r, i) for r in modes[m]])
                    labels.append("%s\n%s" % (n, m[:4]))
            ax.boxplot(vals, positions=pos, widths=0.7)
            ax.set_xticks(pos)
            ax.set_xticklabels(labels, fontsize=7)
            ax.set_title(title)
            if "sigma" in title or "error" in title:
                ax.set_yscale("log")
        fig.suptitle("%s: informative (covariance, fixed) against Gamma = 0 (none), %d seeds" %
                     (name, len(next(iter(modes.values())))))
        save(fig, "fig_e_%s.png" % name)
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.boxplot([[r["fuel_Ns"] for r in modes[m]] for m in present], labels=present)
        ax.set_ylabel("fuel (N s)")
        ax.set_title("%s: fuel per mode" % name)
        save(fig, "fig_e_fuel_%s.png" % name)
    # (a) estimates with 1-sigma bands, (b) information and weights over time, (c) the tube's z-axis
    # set Z, (d) the path with the plans: the first covariance seed's trace and geometry.
    for name, modes in data.items():
        if "covariance" not in modes or not modes["covariance"]:
            continue
        seed = min(r["seed"] for r in modes["covariance"])
        run = next(r for r in modes["covariance"] if r["seed"] == seed)
        stem = os.path.join(out, "%s_covariance" % name, "%s_covariance_seed%d" % (name, seed))
        title = "%s, covariance, seed %d" % (name, seed)
        tr = trace(stem + "_trace.csv") if os.path.exists(stem + "_trace.csv") else None
        if tr is not None:
            save(figs.estimates_figure(plt, tr, run["truth"], run["plans"], title), "fig_a_%s.png" % name)
            save(figs.information_figure(plt, tr, run["plans"], run["mission_time_s"], floors["alpha"],
                                         floors["floor"], title), "fig_b_%s.png" % name)
        if not os.path.exists(stem + "_geometry.json"):
            continue
        with open(stem + "_geometry.json") as f:
            geo = json.load(f)
        fig = figs.tube_figure(plt, geo["tube_z"], name)
        if fig is not None:
            save(fig, "fig_c_%s.png" % name)
        save(figs.path_figure(plt, geo, (tr["x"], tr["y"]) if tr is not None else None, title),
             "fig_d_%s.png" % name)
    # (f) processor time per call against the paper's Table I, over every run.
    per_call = {}
    for modes in data.values():
        for runs in modes.values():
            for r in runs:
                for comp, st in (r.get("compute") or {}).items():
                    if st["calls"]:
                        per_call.setdefault(comp, []).append(1e3 * st["total_s"] / st["calls"])
    if per_call:
        comps = [c for c in ("global_planner", "local_planner", "tube_mpc", "tube_mpc_update", "attitude_control",
                             "estimator", "simulator") if c in per_call]
        save(figs.compute_figure(plt, [(c, per_call[c]) for c in comps], table1,
                                 "compute per call on this machine against the paper's Table I",
                                 "processor time per call (ms), mean per run"), "fig_f_compute.png")
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--scenario-dir", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                                           "config", "scenarios"))
    ap.add_argument("--no-figures", action="store_true")
    a = ap.parse_args()
    data = {}
    for entry in sorted(os.listdir(a.dir)):
        folder = os.path.join(a.dir, entry)
        if not os.path.isfile(os.path.join(folder, "runs.json")):
            continue
        runs = load_runs(folder)
        if not runs:
            continue
        data.setdefault(runs[0]["scenario"], {})[runs[0]["weighting"]] = runs
    if not data:
        sys.exit("experiments_report: no <scenario>_<weighting>/runs.json under %s" % a.dir)
    limits = {}
    for name in data:
        with open(os.path.join(a.scenario_dir, name + ".yaml")) as f:
            sc = yaml.safe_load(f)
        limits[name] = float((sc.get("timing") or {}).get("duration", 300.0))
    config_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "config")
    with open(os.path.join(config_dir, "local_planner.yaml")) as f:
        lp = yaml.safe_load(f)
    w = lp["information"]["weighting"]
    floors = {"alpha": float(w["alpha"]), "floor": [float(x) for x in w["variance_floor"]]}

    summary = {"scenarios": {name: {m: mode_summary(runs, limits[name]) for m, runs in modes.items()}
                             for name, modes in data.items()}}
    tmp = os.path.join(a.dir, "summary.json.tmp")
    with open(tmp, "w") as f:
        json.dump(summary, f, indent=1)
    os.replace(tmp, os.path.join(a.dir, "summary.json"))

    rng = random.Random(1)
    lines = ["# Experiments: informative planning against Gamma = 0", "",
             "Generated by `scripts/experiments_report.py` from the runs under this folder "
             "(in-process runner, flight-representative profile). Seeds are paired across modes: "
             "same noise, same actuation error.", ""]
    for name, modes in data.items():
        s = summary["scenarios"][name]
        present = [m for m in MODES if m in modes]
        lines += ["## %s" % name, "", "| | " + " | ".join(present) + " |", "|---|" + "---|" * len(present)]
        rows = [("runs", lambda d: d["runs"]), ("success rate", lambda d: d["success_rate"]),
                ("collisions", lambda d: d["collisions"]), ("min clearance (m)", lambda d: d["min_clearance_m"]),
                ("median time to goal (s)", lambda d: d["median_time_s"]),
                ("median fuel (N s)", lambda d: d["median_fuel_Ns"])]
        for n in NAMES:
            rows.append(("median final sigma %s" % n, lambda d, n=n: d["median_sigma"][n]))
        for n in NAMES:
            rows.append(("median abs error %s (%%)" % n, lambda d, n=n: d["median_abs_error_pct"][n]))
        for n in NAMES:
            rows.append(("median time to precision %s (s)" % n, lambda d, n=n: d["median_time_to_precision_s"][n]))
        rows.append(("mean NEES (4 dof)", lambda d: d["nees_mean"]))
        for label, f in rows:
            lines.append("| %s | " % label + " | ".join(fmt(f(s[m])) for m in present) + " |")
        lines.append("")
        lines.append("p90 over runs:")
        lines.append("")
        lines.append("| | " + " | ".join(present) + " |")
        lines.append("|---|" + "---|" * len(present))
        for label, f in metrics(limits[name]):
            vals = []
            for m in present:
                v = [x for x in (f(r) for r in modes[m]) if x is not None]
                vals.append(fmt(pct(v, 0.9)))
            lines.append("| %s | " % label + " | ".join(vals) + " |")
        lines.append("")
        if "covariance" in modes and "none" in modes:
            cov, non = modes["covariance"], modes["none"]
            on = [med([r["gamma_on_s"][i] for r in cov]) for i in range(4)]
            never = [sum(1 for r in non if r["time_to_precision_s"][i] is None or r["time_to_precision_s"][i] < 0)
                     for i in range(4)]
            never_cov = [sum(1 for r in cov if r["time_to_precision_s"][i] is None or r["time_to_precision_s"][i] < 0)
                         for i in range(4)]
            ratio = [med([a["sigma"][i] / b["sigma"][i] for a, b in zip(sorted(cov, key=lambda r: r["seed"]),
                                                                        sorted(non, key=lambda r: r["seed"]))])
                     for i in range(4)]
            lines += ["Reading: CovarWeight's weights were on for a median of %s s (m, Ixx, Iyy, Izz) per run; "
                      "the median paired ratio of final sigma, covariance over none, is %s. The precision "
                      "(variance below alpha x floor) was never reached in %s of %d Gamma = 0 runs and in %s of "
                      "%d CovarWeight runs. Where the median run of both modes reaches the precision at about "
                      "the same time, the weights switch off after that plan and the remaining difference is "
                      "that of the plans they were on for." %
                      (", ".join(fmt(x) for x in on), ", ".join(fmt(x) for x in ratio),
                       ", ".join(str(x) for x in never), len(non), ", ".join(str(x) for x in never_cov), len(cov)), ""]
        for other in ("none", "fixed"):
            if "covariance" not in modes or other not in modes or other == "covariance":
                continue
            if other == "fixed":
                continue
            lines += ["Paired differences, covariance minus %s (median over seeds of the per-seed difference, "
                      "95 %% bootstrap interval), and the median per-seed ratio:" % other, "",
                      "| quantity | median difference | 95 % interval | median ratio | pairs |", "|---|---|---|---|---|"]
            for label, f in metrics(limits[name]):
                pairs = paired(modes["covariance"], modes[other], f)
                d = [x - y for x, y in pairs]
                ratios = [x / y for x, y in pairs if y]
                lo, hi = bootstrap_ci(d, rng)
                lines.append("| %s | %s | [%s, %s] | %s | %d |" % (label, fmt(med(d)), fmt(lo), fmt(hi),
                                                                    fmt(med(ratios)), len(pairs)))
            lines.append("")
    written = []
    if not a.no_figures:
        table1 = figs.table_i(os.path.join(config_dir, "timing", "astrobee.yaml"))
        written = figures(a.dir, data, limits, floors, table1, figs.pyplot())
        lines += ["## Figures", ""] + ["![%s](%s)" % (os.path.basename(p), os.path.basename(p)) for p in written] + [""]
    tmp = os.path.join(a.dir, "report.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(a.dir, "report.md"))
    print("[experiments] %s, %s (%d figures)" % (os.path.join(a.dir, "summary.json"),
                                                 os.path.join(a.dir, "report.md"), len(written)))


if __name__ == "__main__":
    main()
