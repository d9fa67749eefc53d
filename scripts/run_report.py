"""The report of one mission run of the ROS graph (no ROS): the timing table beside the paper's Table I,
report.md with the run's numbers and tables, and the paper's figures (a)-(d), (f) for that run
(mission_figures.py). Written by the mission monitor (mission_monitor.py) at the end of a run."""
import json
import os

import mission_figures as figs
from mission_world import NAMES

TIMING_NODES = ["estimator", "global_planner", "local_planner", "tube_mpc", "sim"]


def timing_table(status, profile, reference=None):
    """Rows of the demo's timing table: per node the computer, compute time measured here, emulated
    (factor x measured), measured period, deadline and misses, beside the paper's Table I from the
    timing profile (config/timing/*.yaml `table_i`; a profile without it, such as desktop, takes the
    `reference` profile's, the Astrobee one). `status` is summary["node_status"]."""
    nodes = (profile or {}).get("nodes") or {}
    ref = (reference or {}).get("nodes") or {}
    rows = []
    for n in TIMING_NODES:
        st = status.get(n)
        if st is None:
            continue
        t1 = (nodes.get(n) or {}).get("table_i") or (ref.get(n) or {}).get("table_i") or {}
        rows.append({
            # a node outside the profile's emulation (the sim) reports "host": the profile names its role
            "node": n, "computer": (st.get("computer") if st.get("computer") not in (None, "", "host") else
                                    (nodes.get(n) or {}).get("computer", "host")),
            "factor": st.get("compute_factor"),
            "host_mean_ms": st.get("host_compute_mean_ms"), "host_max_ms": st.get("host_compute_max_ms"),
            "emulated_mean_ms": st.get("compute_mean_ms"), "emulated_max_ms": st.get("compute_max_ms"),
            "period_mean_ms": st.get("period_mean_ms"), "deadline_ms": st.get("deadline_ms"),
            "cycles": st.get("cycles"), "deadline_misses": st.get("deadline_misses"),
            "overrun_max_ms": st.get("overrun_max_ms"), "late_results": st.get("late_results"),
            "table_i_period_s": t1.get("period"), "table_i_compute_s": t1.get("compute")})
    return rows


def timing_markdown(rows, profile_name):
    def f(v, d=3):
        return "-" if v is None else ("%.*g" % (d, v))
    out = ["Timing (profile %s): compute per cycle measured here and emulated on the node's computer "
           "(factor x measured), mean mission time between cycles; Table I: the paper's on-orbit values." % profile_name,
           "",
           "| node | computer | factor | measured mean / max (ms) | emulated mean / max (ms) | period (ms) | "
           "deadline (ms) | misses / cycles (largest overrun ms) | late | Table I period (s) | Table I compute (s) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t1c = r["table_i_compute_s"]
        out.append("| %s | %s | %s | %s / %s | %s / %s | %s | %s | %s / %s (%s) | %s | %s | %s |" % (
            r["node"], r["computer"], f(r["factor"]), f(r["host_mean_ms"]), f(r["host_max_ms"]),
            f(r["emulated_mean_ms"]), f(r["emulated_max_ms"]), f(r["period_mean_ms"], 4), f(r["deadline_ms"], 4),
            r["deadline_misses"], r["cycles"], f(r["overrun_max_ms"]), r["late_results"],
            "as needed" if r["table_i_period_s"] is None and t1c else f(r["table_i_period_s"]),
            "%g-%g" % tuple(t1c) if t1c else "-"))
    return "\n".join(out) + "\n"


def write_json_atomically(path, obj):
    """Writes a temporary file next to path, flushes it to disk and renames it over path."""
    tmp = "%s.tmp.%d" % (path, os.getpid())
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2, allow_nan=False)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_text_atomically(path, text):
    tmp = "%s.tmp.%d" % (path, os.getpid())
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def run_figures(record, summary, output_dir, table1):
    """The paper's figures (a)-(d), (f) of this run into output_dir, each on its own (one that cannot be
    drawn does not stop the others). Returns (paths written, [(figure, why it failed)])."""
    plt = figs.pyplot()
    title = "%s, %s, seed %s" % (summary.get("scenario"), summary.get("weighting"), summary.get("seed"))
    plans = summary.get("plans") or []
    series = record.series()
    geo = record.geometry()
    rows = [r for r in summary.get("timing") or [] if (r.get("host_mean_ms") or 0.0) > 0.0]
    emulated = any(r.get("factor") not in (None, 1.0) for r in rows)

    def compute():
        markers = ["measured mean", "measured max"] + (["emulated mean"] if emulated else [])
        per = [(r["node"], [r["host_mean_ms"], r["host_max_ms"]] + ([r["emulated_mean_ms"]] if emulated else []))
               for r in rows]
        return figs.compute_figure(plt, per, table1, "compute per cycle, timing profile %s, against the paper's "
                                   "Table I" % summary.get("timing_profile"), "compute per cycle (ms)",
                                   markers=markers)
    todo = [
        ("fig_a_estimates.png", series["t"], lambda: figs.estimates_figure(plt, series, record.truth, plans, title)),
        ("fig_b_information.png", series["t"], lambda: figs.information_figure(
            plt, series, plans, summary.get("mission_time_s"), record.alpha, record.floor, title)),
        ("fig_c_tube.png", [z for z in geo["tube_z"] if z["vertices"]], lambda: figs.tube_figure(plt, geo["tube_z"], title)),
        ("fig_d_path.png", True, lambda: figs.path_figure(plt, geo, (series["x"], series["y"]), title,
                                                          bounds=(record.bounds_min, record.bounds_max))),
        ("fig_f_compute.png", rows, compute)]
    written, failed = [], []
    for name, have_data, make in todo:
        if not have_data:
            continue  # e.g. no estimate or no tube status arrived
        try:
            written.append(figs.save(make(), os.path.join(output_dir, name)))
        except Exception as e:  # a figure is a convenience: say which and why, go on
            plt.close("all")
            failed.append((name, str(e)))
    return written, failed


def _f(v, digits=3):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return "%.*g" % (digits, v)
    return str(v)


def report_markdown(summary, figures, timing_md):
    """report.md of one run: outcome, estimates against truth, the local plans, timing, figures."""
    s = summary
    L = ["# Mission %s (%s)" % (s.get("scenario"), s.get("status")), "",
         "%s. Weighting %s, seed %s, timing profile %s. Scenario file: %s." % (
             s.get("status_reason") or s.get("status"), s.get("weighting"), s.get("seed"),
             s.get("timing_profile"), s.get("scenario_file")), "",
         "| goal reached | time to goal (s) | mission time (s) | final position error (m) | min clearance (m) | "
         "collisions | fuel (N s) | global plans | local plans |",
         "|---|---|---|---|---|---|---|---|---|",
         "| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % tuple(_f(s.get(k)) for k in (
             "goal_reached", "time_to_goal_s", "mission_time_s", "final_position_error_m", "min_clearance_m",
             "collisions", "fuel_Ns", "global_plans", "local_plans")), "",
         "## Estimates at the end (NEES %s)" % _f(s.get("nees")), "",
         "| parameter | truth | estimate | error (%) | sigma | time to precision (s) | weight on (s) |",
         "|---|---|---|---|---|---|---|"]
    truth, est, sig = s.get("truth") or [None] * 4, s.get("estimate") or [None] * 4, s.get("sigma") or [None] * 4
    ttp, on = s.get("time_to_precision_s") or [None] * 4, s.get("gamma_on_s") or [None] * 4
    for i, n in enumerate(NAMES):
        err = None if est[i] is None or not truth[i] else 100.0 * (est[i] - truth[i]) / truth[i]
        L.append("| %s | %s | %s | %s | %s | %s | %s |" % (n, _f(truth[i], 4), _f(est[i], 4), _f(err), _f(sig[i]),
                                                          _f(ttp[i]), _f(on[i])))
    L += ["", "## Local plans", "",
          "Gamma is the information weight of each plan; the variances are [m, Ixx, Iyy, Izz] before the "
          "plan (prior), as the plan predicted at its end, and as the estimator achieved then.", "",
          "| t (s) | source | status | Gamma | prior variance | predicted | achieved | iterations | solve (s) |",
          "|---|---|---|---|---|---|---|---|---|"]

    def vec(v):
        return "-" if v is None else ", ".join(_f(x, 2) for x in v)
    for p in s.get("plans") or []:
        L.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            _f(p.get("t"), 4), p.get("source"), p.get("status"), vec(p.get("gamma")), vec(p.get("prior_variance")),
            vec(p.get("predicted_variance")), vec(p.get("achieved_variance")), _f(p.get("iterations")),
            _f(p.get("solve_time_s"))))
    L += ["", "## Timing", "", timing_md.rstrip(), "", "## Figures", ""]
    L += ["![%s](%s)" % (os.path.basename(p), os.path.basename(p)) for p in figures]
    return "\n".join(L) + "\n"
