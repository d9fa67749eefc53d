#!/usr/bin/python3
"""Mission monitor: watches a RATTLE run and writes results/<run>/summary.json and plots.

The summary has the names of the in-process runner's (rattle_mission/include/rattle/mission/runner.h,
RunSummary and PlanRecord; vectors in the order [m, Ixx, Iyy, Izz]) with "runner": "ros", computed
from the graph's topics:

  rattle/ground_truth     path, goal, clearance to the scenario's obstacles (timed insertions from
                          their time; obstacles published on rattle/obstacles are added), bounds
  rattle/estimate         estimate, sigma, NEES, time to precision, each plan's achieved variance
  rattle/wrench_applied   fuel (integral of |F| dt) and torque impulse
  rattle/local_plan_info  local plans: status, Gamma, prior and predicted variance, solver figures
  rattle/global_plan      global plans (distinct plan ids) and their paths
  rattle/local_plan       the local plans' paths
  rattle/tube_mpc/status  tube position extent at each local plan; the z axis' set Z as sigma_m falls
  rattle/status/<node>    every node's last status

Times are seconds of mission time: since the first ground-truth sample, or since the sim's clock
started at 0 when the monitor joined later, during the start hold (`~time_origin`; on a loaded
machine a Python node can come up seconds of sim time after the sim; `first_sample_s` tells). A topic that never arrives leaves its
fields null (counts stay 0). After `~duration` seconds of simulated time (0: the scenario's), when
the goal is reached and held at rest as the runner stops (`~stop_at_goal`), after `~wall_timeout`
seconds of wall clock (0: none) or at shutdown it writes the summary, the report (report.md, the
timing table timing.md, the paper's figures (a)-(d), (f) of the run and geometry.json: run_report.py)
and shuts the launch down (run it with required="true").

The summary's "status" says how the run ended: "succeeded" (at rest in the goal region, as the runner
stops), "failed" (a collision, or out of the scenario's bounds by more than the robot's radius:
`~stop_on_failure` ends the run then), "limit" (the duration or the wall-clock limit), "interrupted"
(shut down from outside, e.g. Ctrl-C) or, while the run goes on, "running": the summary is rewritten
atomically every `~checkpoint_period` wall seconds (default 10), so a killed monitor leaves the last one.

Parameters: ~scenario, ~output_dir, ~duration, ~stop_at_goal, ~stop_on_failure, ~wall_timeout, ~checkpoint_period,
~local_planner_config (default <scenario dir>/../local_planner.yaml: alpha, variance_floor and the
horizon N dt), ~time_origin (auto | first_sample | a stamp in s; default auto), ~seed and ~weighting (default: the scenario's `seed` and
`information_weighting.mode`; set them only when the nodes were given the same overrides),
~timing_profile (the nodes' timing profile file: its name and Table I in the timing table that goes to
summary.json "timing" and timing.md).
"""
import os
import sys
import threading
import time

import yaml

import mission_figures
import run_report
from mission_record import MissionRecord
from mission_world import Ellipsoid, load_local_planner_settings, load_scenario

# ---------------------------------------------------------------------------------------------
# The node


def positions(traj):
    """[[x, y, z]] of a rattle/Trajectory's points."""
    return [[p.position.x, p.position.y, p.position.z] for p in traj.points]


class Monitor:
    def __init__(self):
        import rospy
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rattle.msg import (EllipsoidObstacleArray, LocalPlanInfo, NodeStatus, ParameterEstimate, TubeStatus,
                                Trajectory)
        self.scenario_path = rospy.get_param("~scenario")
        self.output_dir = rospy.get_param("~output_dir")
        self.duration = float(rospy.get_param("~duration", 0.0))
        self.stop_at_goal = bool(rospy.get_param("~stop_at_goal", False))
        self.stop_on_failure = bool(rospy.get_param("~stop_on_failure", False))
        self.checkpoint_period = float(rospy.get_param("~checkpoint_period", 10.0))
        self.wall_timeout = float(rospy.get_param("~wall_timeout", 0.0))
        self.timing_profile = rospy.get_param("~timing_profile", "")
        # The paper's Table I for figure (f): config/timing/astrobee.yaml keeps it.
        self.reference_profile = {}
        try:
            self.reference_profile = mission_figures.load_profile(os.path.join(
                os.path.dirname(os.path.abspath(__file__)), "..", "config", "timing", "astrobee.yaml"))
        except (OSError, yaml.YAMLError) as e:
            rospy.logwarn("mission_monitor: no Table I for the compute figure: %s", e)
        sc = load_scenario(self.scenario_path)
        lp_path = rospy.get_param("~local_planner_config", "") or os.path.join(
            os.path.dirname(os.path.dirname(os.path.abspath(self.scenario_path))), "local_planner.yaml")
        seed = rospy.get_param("~seed", "")
        weighting = rospy.get_param("~weighting", "")
        self.record = MissionRecord(sc, load_local_planner_settings(lp_path),
                                    seed=None if seed in ("", None) else int(seed),
                                    weighting=None if weighting in ("", None) else weighting,
                                    scenario_file=self.scenario_path,
                                    time_origin=str(rospy.get_param("~time_origin", "auto")))
        if self.duration <= 0.0:
            self.duration = float((sc.get("timing") or {}).get("duration", 300.0))
        self.lock = threading.Lock()
        r = self.record
        sub = rospy.Subscriber
        sub("rattle/ground_truth", Odometry, self.locked(lambda m: r.add_truth(
            m.header.stamp.to_sec(), (m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z),
            (m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z))),
            queue_size=2000, tcp_nodelay=True)
        sub("rattle/wrench_applied", WrenchStamped, self.locked(lambda m: r.add_wrench(
            m.header.stamp.to_sec(), (m.wrench.force.x, m.wrench.force.y, m.wrench.force.z),
            (m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z))), queue_size=2000, tcp_nodelay=True)
        sub("rattle/estimate", ParameterEstimate, self.locked(lambda m: r.add_estimate(
            m.header.stamp.to_sec(), [m.mass] + list(m.inertia), m.covariance)), queue_size=1000)
        sub("rattle/local_plan_info", LocalPlanInfo, self.locked(lambda m: r.add_local_plan_info(
            m.header.stamp.to_sec(), m.plan_id, m.source, m.status, m.gamma, m.prior_variance,
            m.predicted_variance, m.iterations, m.solve_time_ms)), queue_size=50)
        sub("rattle/global_plan", Trajectory, self.locked(lambda m: r.add_global_plan(
            m.header.stamp.to_sec(), m.plan_id, m.points[-1].time_from_start.to_sec() if m.points else 0.0,
            positions(m))), queue_size=10)
        sub("rattle/local_plan", Trajectory, self.locked(
            lambda m: r.add_local_path(m.header.stamp.to_sec(), positions(m)) if m.source == "local" else None),
            queue_size=10)
        sub("rattle/tube_mpc/status", TubeStatus, self.locked(lambda m: r.add_tube(
            m.z_position, m.header.stamp.to_sec(), m.mass_sigma,
            list(zip(m.z_polygon[2].position, m.z_polygon[2].velocity)))), queue_size=10)
        sub("rattle/obstacles", EllipsoidObstacleArray, self.locked(lambda m: r.add_obstacles(
            m.header.stamp.to_sec(),
            [Ellipsoid(o.id, (o.center.x, o.center.y, o.center.z), (o.semi_axes.x, o.semi_axes.y, o.semi_axes.z),
                       (o.orientation.x, o.orientation.y, o.orientation.z, o.orientation.w) if
                       any((o.orientation.x, o.orientation.y, o.orientation.z, o.orientation.w)) else
                       (0.0, 0.0, 0.0, 1.0)) for o in m.obstacles])), queue_size=10)
        for n in ["sim", "estimator", "global_planner", "local_planner", "tube_mpc"]:
            sub("rattle/status/" + n, NodeStatus, self.locked(lambda m: r.add_status(m.node, {
                "status": m.status, "reason": m.reason, "compute_mean_ms": m.compute_mean_ms,
                "compute_max_ms": m.compute_max_ms, "deadline_misses": m.deadline_misses,
                "inputs_rejected": m.inputs_rejected, "cycles": m.cycles, "computer": m.computer,
                "compute_factor": m.compute_factor, "host_compute_mean_ms": m.host_compute_mean_ms,
                "host_compute_max_ms": m.host_compute_max_ms, "period_mean_ms": m.period_mean_ms,
                "deadline_ms": m.deadline_ms, "overrun_max_ms": m.overrun_max_ms,
                "late_results": m.late_results, "late_max_ms": m.late_max_ms})), queue_size=10)

    def locked(self, f):
        def cb(m):
            with self.lock:
                try:
                    f(m)
                except Exception as e:  # one bad message must not stop the record
                    import rospy
                    rospy.logwarn_throttle(5.0, "mission_monitor: message ignored: %s" % e)
        return cb

    def elapsed(self):
        with self.lock:
            return self.record.elapsed()

    def finished(self):
        """(status, reason) once the run is over, else None."""
        with self.lock:
            r = self.record
            rest = r.at_rest_in_goal_for()
            if self.stop_at_goal and rest is not None and rest >= 1.0:
                return "succeeded", "at rest in the goal region for %.1f s" % rest
            why = r.failure()
            if self.stop_on_failure and why is not None:
                return "failed", why
            if r.elapsed() >= self.duration:
                return "limit", "mission time limit of %.0f s reached" % self.duration
            return None

    def checkpoint(self):
        """The summary so far (status "running"), replaced atomically."""
        os.makedirs(self.output_dir, exist_ok=True)
        with self.lock:
            s = self.record.summary({"status": "running", "status_reason": "the run is going on"})
        run_report.write_json_atomically(os.path.join(self.output_dir, "summary.json"), s)

    def write(self, status="limit", reason=""):
        import rospy
        os.makedirs(self.output_dir, exist_ok=True)
        with self.lock:
            s = self.record.summary({"status": status, "status_reason": reason})
        profile = None
        if self.timing_profile:
            try:
                with open(self.timing_profile) as f:
                    profile = yaml.safe_load(f)
            except (OSError, yaml.YAMLError) as e:
                rospy.logwarn("mission_monitor: timing profile %s unreadable: %s", self.timing_profile, e)
        s["timing_profile"] = (profile or {}).get("profile", "desktop" if not self.timing_profile else None)
        s["timing"] = run_report.timing_table(s.get("node_status") or {}, profile, self.reference_profile)
        run_report.write_json_atomically(os.path.join(self.output_dir, "summary.json"), s)
        rospy.loginfo("mission_monitor: run %s (%s)", status, reason)
        if status == "interrupted":
            return  # shutting down: the summary is what counts, the report would only delay the shutdown
        table = run_report.timing_markdown(s["timing"], s["timing_profile"])
        run_report.write_text_atomically(os.path.join(self.output_dir, "timing.md"), table)
        rospy.loginfo("mission_monitor: %s", table)
        with self.lock:
            run_report.write_json_atomically(os.path.join(self.output_dir, "geometry.json"), self.record.geometry())
        with self.lock:
            written, failed = run_report.run_figures(self.record, s, self.output_dir,
                                                     mission_figures.table_i(self.reference_profile))
        for name, why in failed:
            rospy.logwarn("mission_monitor: figure %s not drawn: %s", name, why)
        run_report.write_text_atomically(os.path.join(self.output_dir, "report.md"),
                                         run_report.report_markdown(s, written, table))
        rospy.loginfo("mission_monitor: wrote %s/summary.json and report.md (mission %s s, goal reached: %s, "
                      "%d local plans, %d figures)", self.output_dir, s["mission_time_s"], s["goal_reached"],
                      s["local_plans"], len(written))


def main():
    import rospy
    rospy.init_node("mission_monitor")
    mon = Monitor()
    rate = rospy.Rate(2.0)
    last_report = -1e9
    wall0 = time.monotonic()
    last_checkpoint = wall0
    warned_late = False
    ended = None
    while not rospy.is_shutdown():
        el = mon.elapsed()
        with mon.lock:
            first = mon.record.first_sample
            late = None if first is None else mon.record.rel(first)
        if not warned_late and late is not None and late > 1.0:
            rospy.logwarn("mission_monitor: first ground-truth sample at mission time %.2f s: the summary misses "
                          "what happened before (fuel, path, estimates)", late)
            warned_late = True
        if el - last_report >= 10.0:
            rospy.loginfo("mission_monitor: t = %.0f / %.0f s, path %.2f m", el, mon.duration, mon.record.length)
            last_report = el
        ended = mon.finished()
        if ended is not None:
            break
        if mon.wall_timeout > 0.0 and time.monotonic() - wall0 >= mon.wall_timeout:
            rospy.logwarn("mission_monitor: wall-clock limit of %.0f s reached at mission time %.1f s",
                          mon.wall_timeout, el)
            ended = ("limit", "wall-clock limit of %.0f s reached at mission time %.1f s" % (mon.wall_timeout, el))
            break
        if mon.checkpoint_period > 0.0 and time.monotonic() - last_checkpoint >= mon.checkpoint_period:
            last_checkpoint = time.monotonic()
            try:
                mon.checkpoint()
            except OSError as e:
                rospy.logwarn_throttle(60.0, "mission_monitor: cannot write the running summary: %s" % e)
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break
    if ended is None:  # shut down from outside before the mission ended
        ended = ("interrupted", "shut down at mission time %.1f s before the mission ended" % mon.elapsed())
    mon.write(*ended)
    rospy.signal_shutdown("mission " + ended[0])


if __name__ == "__main__":
    sys.exit(main())
