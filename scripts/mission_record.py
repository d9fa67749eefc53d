"""The record of one mission run (no ROS): fed with time-stamped samples by the mission monitor
node (mission_monitor.py) or by a test, it keeps what the summary, the report and the figures need
and summarises the run with the names of the in-process runner's RunSummary and PlanRecord."""
import bisect
import math
import os
import time

from mission_world import NAMES, finite_or_none, scenario_obstacles, solve

MAX_PATH_POINTS = 400


def _thin(points):
    """At most MAX_PATH_POINTS of the points (the first and the last kept), as lists."""
    step = max(1, int(math.ceil(len(points) / float(MAX_PATH_POINTS))))
    out = [list(map(float, p)) for p in points[::step]]
    if (len(points) - 1) % step:
        out.append(list(map(float, points[-1])))
    return out

# ---------------------------------------------------------------------------------------------
# The record of one run (no ROS: fed by the node below, or by a test)


class MissionRecord:
    """Accumulates the run from time-stamped samples (absolute stamps, seconds) and summarises it."""

    def __init__(self, sc, lp_settings, seed=None, weighting=None, scenario_file="", time_origin="auto"):
        self.sc = sc
        self.time_origin = time_origin
        self.hold_s = float((sc.get("timing") or {}).get("hold_before_plan", 20.0))
        self.first_sample = None
        self.scenario_file = scenario_file
        self.seed = int(sc.get("seed", 1)) if seed is None else int(seed)
        iw = sc.get("information_weighting") or {}
        self.weighting = str(iw.get("mode", "covariance")) if weighting is None else str(weighting)
        self.alpha = lp_settings["alpha"]
        self.floor = lp_settings["variance_floor"]
        self.horizon_s = lp_settings["horizon_s"]
        self.goal = [float(v) for v in sc["goal"]["position"]]
        self.goal_tol = float(sc["goal"]["position_tolerance"])
        self.vel_tol = float(sc["goal"].get("velocity_tolerance", 0.02))
        b = sc["world"]["bounds"]
        self.bounds_min = [float(v) for v in b["min"]]
        self.bounds_max = [float(v) for v in b["max"]]
        self.radius = sc["_radius"]
        self.truth = sc["_truth_theta"]
        self.obstacles = scenario_obstacles(sc)  # [(time relative to t0, Ellipsoid)]
        self.wall0 = time.monotonic()
        # ground truth
        self.t0 = None
        self.t_last = None
        self.samples = []  # (t_rel, x, y, z, vx, vy, vz) at >= 0.1 s spacing, for the plots
        self.length = 0.0
        self.last_p = None
        self.min_clearance = math.inf
        self.min_clearance_at = None  # (mission time, position) of the closest approach
        self.collisions = 0
        self.in_collision = False
        self.left_bounds = False
        self.max_excursion = 0.0
        self.max_excursion_t = 0.0
        self.goal_time = None
        self.at_rest_since = None
        # estimates: (t_abs, theta[4], covariance 4x4)
        self.estimates = []
        self.estimate_times = []
        self.precision_time = [None] * 4
        # applied wrench
        self.wrench_last = None  # (t, |F|, |tau|)
        self.wrench_count = 0
        self.fuel = 0.0
        self.torque_impulse = 0.0
        self.wrench_dt = 1.0 / float((sc.get("sensor_noise") or {}).get("rate_hz", 62.5))
        # plans
        self.global_ids = set()
        self.global_end = None  # absolute end time of the latest global plan
        self.plans = []  # dicts, absolute t
        self.local_ids = set()
        self.z_extent = None
        self.max_z_extent = None
        self.status = {}
        # geometry for the figures (mission_figures.py): plans' paths and the tube's z-axis sets, with
        # absolute stamps (they may come before the first ground-truth sample sets mission time 0)
        self.global_paths = []  # {"t": stamp, "points": [[x, y, z]]}
        self.local_paths = []
        self.tube_sets = []     # {"t": stamp, "mass_sigma_kg", "vertices": [[m, m/s]]}

    # ---- inputs

    def origin(self, first_stamp):
        """The stamp of mission time 0 given the first ground-truth stamp received."""
        o = self.time_origin
        if o in (None, "", "auto"):
            # rattle_sim's clock starts at 0 with the mission: a first sample within the start hold
            # means the monitor joined late, and mission time is the sim's; else (another clock) the
            # first sample starts the mission.
            return 0.0 if 0.0 <= first_stamp < self.hold_s else first_stamp
        if o == "first_sample":
            return first_stamp
        return float(o)

    def rel(self, t):
        return t - (self.t0 if self.t0 is not None else t)

    def add_obstacles(self, t, obstacles):
        """Obstacles of a full set published at t (absolute): those the scenario does not name count from t."""
        known = {o.id for _, o in self.obstacles}
        for o in obstacles:
            if o.id not in known:
                self.obstacles.append((max(0.0, self.rel(t)), o))
                known.add(o.id)

    def clearance(self, p, t_rel):
        """Smallest sphere clearance to the obstacles present at t_rel (+inf with none)."""
        c = math.inf
        for t_in, o in self.obstacles:
            if t_in > t_rel:
                continue
            lb = o.box_distance(p) - self.radius
            if lb > 0.0 and lb >= min(c, self.min_clearance):
                # Clear of it (lb > 0) and not closer than the minimum so far: the bound stands in
                # for the exact value, which could change neither the minimum nor a collision.
                c = min(c, lb)
                continue
            c = min(c, o.signed_distance(p) - self.radius)
        return c

    def add_truth(self, t, p, v):
        if self.t0 is None:
            self.t0 = self.origin(t)
            self.first_sample = t
            self.wall0 = time.monotonic()  # the run's wall clock starts with the sim
        self.t_last = t
        rel = t - self.t0
        if self.last_p is not None:
            self.length += math.dist(p, self.last_p)
        self.last_p = p
        if not self.samples or rel - self.samples[-1][0] >= 0.1:
            self.samples.append((rel,) + tuple(p) + tuple(v))
        c = self.clearance(p, rel)
        if c < self.min_clearance:
            self.min_clearance_at = (rel, tuple(p))
        self.min_clearance = min(self.min_clearance, c)
        if c < 0.0 and not self.in_collision:
            self.collisions += 1
        self.in_collision = c < 0.0
        ex = max(max(self.bounds_min[i] - p[i], p[i] - self.bounds_max[i]) for i in range(3))
        if ex > 0.0:
            self.left_bounds = True
            if ex > self.max_excursion:
                self.max_excursion, self.max_excursion_t = ex, rel
        in_goal = math.dist(p, self.goal) <= self.goal_tol
        if in_goal and self.goal_time is None:
            self.goal_time = rel
        speed = math.sqrt(sum(x * x for x in v))
        if in_goal and speed <= self.vel_tol and self.global_end is not None and t >= self.global_end:
            if self.at_rest_since is None:
                self.at_rest_since = rel
        else:
            self.at_rest_since = None

    def add_estimate(self, t, theta, cov16):
        P = [[float(cov16[4 * i + j]) for j in range(4)] for i in range(4)]
        if self.estimate_times and t < self.estimate_times[-1]:
            return  # out of order (e.g. a latched repeat)
        self.estimates.append((t, [float(x) for x in theta], P))
        self.estimate_times.append(t)
        for i in range(4):
            if self.precision_time[i] is None and P[i][i] <= self.alpha * self.floor[i]:
                self.precision_time[i] = t

    def add_wrench(self, t, f, tau):
        fn = math.sqrt(sum(x * x for x in f))
        tn = math.sqrt(sum(x * x for x in tau))
        if self.wrench_last is not None:
            dt = t - self.wrench_last[0]
            if dt <= 0.0:
                return
            # each applied wrench holds until the next one
            self.fuel += self.wrench_last[1] * dt
            self.torque_impulse += self.wrench_last[2] * dt
        self.wrench_last = (t, fn, tn)
        self.wrench_count += 1

    def add_global_plan(self, t, plan_id, duration_s, points=None):
        """A global plan stamped t (absolute) lasting duration_s; points: its positions, for the figures."""
        if plan_id in self.global_ids:
            return
        self.global_ids.add(plan_id)
        self.global_end = t + duration_s
        if points:
            self.global_paths.append({"t": t, "points": _thin(points)})

    def add_local_path(self, t, points):
        """The positions of a flown local plan stamped t (absolute), for the figures."""
        if points:
            self.local_paths.append({"t": t, "points": _thin(points)})

    def add_tube(self, z_position, t=None, mass_sigma_kg=None, z_polygon=None):
        """The tube's status: Z's position half-widths; with t, sigma_m and the z axis' polygon of Z
        ([[position error, velocity error]]) a new set is kept each time sigma_m changes."""
        self.z_extent = math.sqrt(sum(float(x) ** 2 for x in z_position))
        if t is None or not z_polygon or mass_sigma_kg is None:
            return
        if not self.tube_sets or self.tube_sets[-1]["mass_sigma_kg"] != mass_sigma_kg:
            self.tube_sets.append({"t": t, "mass_sigma_kg": float(mass_sigma_kg),
                                   "vertices": [[float(a), float(b)] for a, b in z_polygon]})

    def add_local_plan_info(self, t, plan_id, source, status, gamma, prior, predicted, iterations=None,
                            solve_time_ms=None):
        if plan_id in self.local_ids:
            return
        self.local_ids.add(plan_id)
        if self.z_extent is not None:
            self.max_z_extent = max(self.max_z_extent or 0.0, self.z_extent)
        self.plans.append({"t": t, "source": source, "status": status, "gamma": [float(x) for x in gamma],
                           "prior_variance": [float(x) for x in prior],
                           "predicted_variance": [float(x) for x in predicted],
                           "iterations": iterations,
                           "solve_time_s": None if solve_time_ms is None else 1e-3 * solve_time_ms})

    def add_status(self, node, d):
        self.status[node] = d

    # ---- queries

    def geometry(self):
        """The run's geometry in the in-process runner's format (<stem>_geometry.json)."""
        return finite_or_none({
            "obstacles": [{"t": t_in, "id": o.id, "center": list(o.center), "semi_axes": list(o.semi_axes)}
                          for t_in, o in self.obstacles],
            "global_plans": [dict(g, t=self.rel(g["t"])) for g in self.global_paths],
            "local_plans": [dict(g, t=self.rel(g["t"])) for g in self.local_paths],
            "tube_z": [dict(z, t=self.rel(z["t"])) for z in self.tube_sets]})

    def series(self, spacing_s=0.1):
        """The estimates as the runner's trace columns (t, m_hat, var_m, ...), one row per spacing_s,
        and the flown path (x, y) of the ground-truth samples."""
        cols = {k: [] for k in ("t", "m_hat", "Ixx_hat", "Iyy_hat", "Izz_hat", "var_m", "var_Ixx", "var_Iyy",
                                "var_Izz")}
        for t, th, P in self.estimates:
            rel = self.rel(t)
            if cols["t"] and rel - cols["t"][-1] < spacing_s:
                continue
            cols["t"].append(rel)
            for i, n in enumerate(NAMES):
                cols[n + "_hat"].append(th[i])
                cols["var_" + n].append(P[i][i])
        cols["x"] = [s[1] for s in self.samples]
        cols["y"] = [s[2] for s in self.samples]
        return cols

    def elapsed(self):
        return 0.0 if self.t_last is None else self.t_last - self.t0

    def at_rest_in_goal_for(self):
        """Seconds the robot has been at rest in the goal region after the global plan's end (runner's stop)."""
        return None if self.at_rest_since is None else self.elapsed() - self.at_rest_since

    def failure(self):
        """Why the mission failed (a collision, or out of bounds by more than the robot's radius), or None."""
        if self.collisions > 0:
            return "collision with an obstacle (clearance %.3f m)" % self.min_clearance
        if self.max_excursion > self.radius:
            return "left the bounds by %.3f m at t = %.1f s" % (self.max_excursion, self.max_excursion_t)
        return None

    def estimate_at(self, t):
        """The latest estimate stamped at or before t (absolute), or None."""
        i = bisect.bisect_right(self.estimate_times, t + 1e-6)
        return self.estimates[i - 1] if i > 0 else None

    def summary(self, extra=None):
        rel = self.rel
        have_truth = self.t0 is not None
        mission_end = self.t_last
        s = {
            "scenario": self.sc.get("name"),
            "seed": self.seed,
            "runner": "ros",
            "weighting": self.weighting,
            "goal_reached": self.goal_time is not None,
            "time_to_goal_s": self.goal_time,
            "final_position_error_m": math.dist(self.last_p, self.goal) if have_truth else None,
            "min_clearance_m": self.min_clearance if have_truth else None,
            "collisions": self.collisions if have_truth else None,
            "left_bounds": self.left_bounds if have_truth else None,
            "global_plans": len(self.global_ids),
            "local_plans": len(self.plans),
        }
        counts = {}
        for p in self.plans:
            counts[p["status"]] = counts.get(p["status"], 0) + 1
        s["local_plan_status"] = dict(sorted(counts.items()))
        if self.wrench_last is not None:  # the last wrench holds for one step
            s["fuel_Ns"] = self.fuel + self.wrench_last[1] * self.wrench_dt
            s["torque_impulse_Nms"] = self.torque_impulse + self.wrench_last[2] * self.wrench_dt
        else:
            s["fuel_Ns"] = s["torque_impulse_Nms"] = None
        s["truth"] = list(self.truth)
        if self.estimates:
            _, th, P = self.estimates[-1]
            s["estimate"] = th
            s["sigma"] = [math.sqrt(max(0.0, P[i][i])) for i in range(4)]
            err = [th[i] - self.truth[i] for i in range(4)]
            x = solve(P, err)
            s["nees"] = None if x is None else sum(err[i] * x[i] for i in range(4))
        else:
            s["estimate"] = s["sigma"] = s["nees"] = None
        s["time_to_precision_s"] = [None if t is None else rel(t) for t in self.precision_time]
        # Each plan's Gamma holds until the next plan (the last one until the end of the mission).
        gamma_on = [0.0] * 4
        records = []
        for k, p in enumerate(self.plans):
            next_t = self.plans[k + 1]["t"] if k + 1 < len(self.plans) else None
            until = next_t if next_t is not None else (mission_end if mission_end is not None else p["t"])
            for i in range(4):
                if p["gamma"][i] > 0.0:
                    gamma_on[i] += max(0.0, until - p["t"])
            r = {"t": rel(p["t"]), "status": p["status"], "gamma": p["gamma"], "prior_variance": p["prior_variance"],
                 "predicted_variance": p["predicted_variance"], "achieved_variance": None, "achieved_at_s": None,
                 "complete": False}
            if p["source"] == "local":  # a flown plan (a fallback has no prediction to check)
                end = p["t"] + self.horizon_s
                stop = min(x for x in (end, next_t, mission_end) if x is not None)
                est = self.estimate_at(stop)
                if est is not None:
                    r["achieved_variance"] = [est[2][i][i] for i in range(4)]
                    r["achieved_at_s"] = rel(est[0])
                r["complete"] = stop >= end - 1e-9
            r["source"] = p["source"]
            r["iterations"] = p["iterations"]
            r["solve_time_s"] = p["solve_time_s"]
            records.append(r)
        s["gamma_on_s"] = gamma_on
        s["mission_time_s"] = self.elapsed() if have_truth else None
        s["first_sample_s"] = rel(self.first_sample) if have_truth else None
        s["wall_time_s"] = time.monotonic() - self.wall0
        s["max_z_extent_m"] = self.max_z_extent
        s["max_bound_excursion_m"] = self.max_excursion if have_truth else None
        s["max_bound_excursion_t_s"] = self.max_excursion_t if have_truth else None
        # Beyond the runner's fields
        s["scenario_file"] = os.path.abspath(self.scenario_file) if self.scenario_file else None
        s["true_trajectory_length_m"] = self.length if have_truth else None
        s["final_position_m"] = list(self.last_p) if have_truth else None
        s["estimate_relative_error"] = (None if not self.estimates else
                                        [(s["estimate"][i] - self.truth[i]) / self.truth[i] for i in range(4)])
        s["min_clearance_t_s"] = self.min_clearance_at[0] if self.min_clearance_at else None
        s["min_clearance_position_m"] = list(self.min_clearance_at[1]) if self.min_clearance_at else None
        s["node_status"] = dict(self.status)
        if extra:
            s.update(extra)
        s["plans"] = records
        return finite_or_none(s)
