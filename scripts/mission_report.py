#!/usr/bin/env python3
"""Summarises runs.json files of the mission runner (or the ROS demo's summary.json files).

    mission_report.py DIR_OR_RUNS_JSON [...] [--plot OUT.png]

Prints, per (scenario, weighting): goal rate, closest approach of the robot's sphere to an
obstacle, collisions and bound excursions, final estimate errors and sigmas, fuel, and the ratio of
the estimator's achieved variance to the local planner's predicted variance diag((P^-1 + F)^-1),
median over the plans flown over their whole horizon while that parameter's weight was on.
With --plot, a figure of achieved against predicted variance per parameter.
"""
import argparse
import json
import math
import os
import statistics
import sys

NAMES = ["m", "Ixx", "Iyy", "Izz"]


def load(paths):
    runs = []
    for p in paths:
        if os.path.isdir(p):
            p = os.path.join(p, "runs.json")
        with open(p) as f:
            d = json.load(f)
        runs.extend(d if isinstance(d, list) else [d])
    return runs


def med(v):
    return statistics.median(v) if v else float("nan")


def ratios(runs, weighted_only=True, num="achieved_variance", den="predicted_variance"):
    """num / den per parameter over the plans (with the weight on, if weighted_only): a complete plan
    over its horizon; a plan replaced before its horizon ended (overlapping replans) over the part
    flown, where the plan's prediction is its predicted_part_variance (its first flown_steps steps)."""
    out = [[] for _ in range(4)]
    pairs = [[] for _ in range(4)]
    for r in runs:
        for p in r.get("plans", []):
            d = den
            if not p.get("complete"):
                if not p.get("flown_steps") or "predicted_part_variance" not in p:
                    continue
                if den == "predicted_variance":
                    d = "predicted_part_variance"
            if num not in p or d not in p:
                continue
            for i in range(4):
                pv, av = p[d][i], p[num][i]
                if pv is None or av is None or not pv > 0 or not av > 0:
                    continue
                if weighted_only and not p["gamma"][i] > 0:
                    continue
                out[i].append(av / pv)
                pairs[i].append((pv, av))
    return out, pairs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--plot")
    a = ap.parse_args()
    try:
        runs = load(a.inputs)
    except (OSError, ValueError) as e:
        sys.exit("mission_report: %s" % e)
    groups = {}
    for r in runs:
        groups.setdefault((r["scenario"], r["weighting"]), []).append(r)
    for (sc, w), rs in sorted(groups.items()):
        n = len(rs)
        goal = sum(1 for r in rs if r["goal_reached"])
        clear = [r["min_clearance_m"] for r in rs if r["min_clearance_m"] is not None]
        print("%s, weighting %s: %d runs" % (sc, w, n))
        print("  goal reached %d/%d, time to goal median %.1f s; collisions %d, runs outside the bounds %d" % (
            goal, n, med([r["time_to_goal_s"] for r in rs if r["time_to_goal_s"] is not None]),
            sum(r["collisions"] for r in rs), sum(1 for r in rs if r["left_bounds"])))
        print("  closest approach of the robot's sphere: min %.4f m, median %.4f m" % (min(clear), med(clear)))
        print("  fuel median %.2f N s, torque impulse median %.3f N m s, local plans %d (%s)" % (
            med([r["fuel_Ns"] for r in rs]), med([r["torque_impulse_Nms"] for r in rs]),
            sum(r["local_plans"] for r in rs),
            ", ".join("%s %d" % (k, sum(r["local_plan_status"].get(k, 0) for r in rs))
                      for k in sorted({k for r in rs for k in r["local_plan_status"]}))))
        for i, nm in enumerate(NAMES):
            err = [abs(r["estimate"][i] - r["truth"][i]) / r["truth"][i] for r in rs]
            sig = [r["sigma"][i] / r["truth"][i] for r in rs]
            ttp = [r["time_to_precision_s"][i] for r in rs if r["time_to_precision_s"][i] is not None]
            print("  %-3s |error| median %.2f %% (max %.2f %%), sigma median %.2f %%, precision reached %d/%d, "
                  "weight on median %.0f s" % (nm, 100 * med(err), 100 * max(err), 100 * med(sig), len(ttp), n,
                                              med([r["gamma_on_s"][i] for r in rs])))
        rw, _ = ratios(rs, True)
        ra, _ = ratios(rs, False)
        print("  achieved/predicted variance, median (plans): weight on " +
              ", ".join("%s %.2f (%d)" % (NAMES[i], med(rw[i]), len(rw[i])) for i in range(4)) +
              "; all plans " + ", ".join("%s %.2f (%d)" % (NAMES[i], med(ra[i]), len(ra[i])) for i in range(4)))
        # Where the gap is: the plan against its flight (the information model on the motion as
        # flown), and the flight against the estimator.
        fp, _ = ratios(rs, True, "flown_variance", "predicted_variance")
        af, _ = ratios(rs, True, "achieved_variance", "flown_variance")
        print("  weight on, median: flown/predicted " + ", ".join("%s %.2f" % (NAMES[i], med(fp[i])) for i in range(4)) +
              "; achieved/flown " + ", ".join("%s %.2f" % (NAMES[i], med(af[i])) for i in range(4)))
        print("  NEES median %.2f (4 parameters: 3.36 expected)" % med([r["nees"] for r in rs]))
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axs = plt.subplots(1, 4, figsize=(16, 4))
        for (sc, w), rs in sorted(groups.items()):
            _, pairs = ratios(rs, False)
            for i in range(4):
                if pairs[i]:
                    axs[i].loglog([p for p, _ in pairs[i]], [q for _, q in pairs[i]], ".", label="%s %s" % (sc, w))
        for i in range(4):
            lo, hi = axs[i].get_xlim()
            xs = [lo, hi]
            axs[i].plot(xs, xs, "k-", lw=0.8, label="achieved = predicted")
            axs[i].plot(xs, [2 * x for x in xs], "k:", lw=0.8)
            axs[i].plot(xs, [0.5 * x for x in xs], "k:", lw=0.8, label="factor 2")
            axs[i].set_title(NAMES[i])
            axs[i].set_xlabel("predicted variance at the plan's end")
        axs[0].set_ylabel("estimator's variance at the plan's end")
        axs[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=90)
        print("wrote", a.plot)


if __name__ == "__main__":
    main()
