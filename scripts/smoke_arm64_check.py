#!/usr/bin/python3
"""Checks a graph of cross-built nodes run under qemu (scripts/smoke-arm64.sh).

  smoke_arm64_check.py <mission seconds> <wall timeout s> <node status names, comma-separated>
                       [pid file: "<status name> <pid>" per line]

Waits until the sim's /clock has advanced <mission seconds> past its first stamp (or the wall
timeout), then checks: ground truth, odometry and IMU keep coming from the sim; the estimator
publishes a finite, positive estimate; the tube MPC publishes finite wrench commands; with the
planners, a global plan and a local plan arrived; every listed node's status topic reports cycles and
no ERROR level. Prints one line per check, the nodes' peak resident memory (VmHWM of each qemu
process: emulator plus guest), and PASS or FAIL last; exit code 0 on PASS.
"""
import math
import sys
import threading
import time

import rospy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from rattle.msg import NodeStatus, ParameterEstimate, Trajectory
from sensor_msgs.msg import Imu


def vm_hwm_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def main():
    mission_s = float(sys.argv[1])
    wall_timeout = float(sys.argv[2])
    nodes = [n for n in sys.argv[3].split(",") if n]
    pid_file = sys.argv[4] if len(sys.argv) > 4 else None
    rospy.init_node("smoke_arm64_check", anonymous=True, disable_signals=True)
    lock = threading.Lock()
    counts = {}
    last = {}
    clock = {"first": None, "last": None}
    status = {}
    hwm = {}

    def count(name):
        def cb(msg):
            with lock:
                counts[name] = counts.get(name, 0) + 1
                last[name] = msg
        return cb

    def on_clock(msg):
        t = msg.clock.to_sec()
        with lock:
            if clock["first"] is None:
                clock["first"] = t
            clock["last"] = t

    def on_status(msg):
        with lock:
            status[msg.node] = msg

    subs = [
        rospy.Subscriber("/clock", Clock, on_clock),
        rospy.Subscriber("/rattle/ground_truth", Odometry, count("ground_truth")),
        rospy.Subscriber("/rattle/odom", Odometry, count("odom")),
        rospy.Subscriber("/rattle/imu", Imu, count("imu")),
        rospy.Subscriber("/rattle/estimate", ParameterEstimate, count("estimate")),
        rospy.Subscriber("/rattle/wrench_cmd", WrenchStamped, count("wrench_cmd")),
        rospy.Subscriber("/rattle/global_plan", Trajectory, count("global_plan")),
        rospy.Subscriber("/rattle/local_plan", Trajectory, count("local_plan")),
    ]
    for n in nodes:
        subs.append(rospy.Subscriber("/rattle/status/" + n, NodeStatus, on_status))

    pids = {}
    start = time.time()
    while time.time() - start < wall_timeout:
        time.sleep(1.0)
        if pid_file:
            try:
                with open(pid_file) as f:
                    for line in f:
                        name, pid = line.split()
                        pids[name] = int(pid)
            except OSError:
                pass
        for name, pid in pids.items():
            v = vm_hwm_kb(pid)
            if v is not None:
                hwm[name] = max(hwm.get(name, 0), v)
        with lock:
            if clock["first"] is not None and clock["last"] - clock["first"] >= mission_s:
                break
    wall = time.time() - start
    ok = True

    def check(cond, text):
        nonlocal ok
        ok = ok and bool(cond)
        print(("ok   " if cond else "FAIL ") + text, flush=True)

    with lock:
        span = (clock["last"] - clock["first"]) if clock["first"] is not None else 0.0
        check(span >= mission_s, f"/clock advanced {span:.1f} s of mission in {wall:.0f} s wall (want {mission_s:.0f})")
        for topic in ("ground_truth", "odom", "imu"):
            n = counts.get(topic, 0)
            check(n >= 10 * mission_s, f"sim: {n} /rattle/{topic} messages")
        if "estimator" in nodes:
            e = last.get("estimate")
            good = e is not None and all(math.isfinite(v) and v > 0 for v in [e.mass] + list(e.inertia))
            check(good, "estimator: {} estimates, last m {} I {}".format(
                counts.get("estimate", 0), None if e is None else round(e.mass, 3),
                None if e is None else [round(v, 4) for v in e.inertia]))
        if "tube_mpc" in nodes:
            w = last.get("wrench_cmd")
            good = w is not None and all(math.isfinite(v) for v in (
                w.wrench.force.x, w.wrench.force.y, w.wrench.force.z,
                w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z))
            check(good and counts.get("wrench_cmd", 0) >= 10 * mission_s,
                  f"tube MPC: {counts.get('wrench_cmd', 0)} finite wrench commands")
        if "global_planner" in nodes:
            check(counts.get("global_plan", 0) >= 1, f"global planner: {counts.get('global_plan', 0)} global plans")
        if "local_planner" in nodes:
            check(counts.get("local_plan", 0) >= 1, f"local planner: {counts.get('local_plan', 0)} local plans")
        for n in nodes:
            s = status.get(n)
            check(s is not None and s.cycles > 0 and s.level != NodeStatus.ERROR,
                  f"status/{n}: " + ("none" if s is None else
                  f"level {s.level} '{s.status}' cycles {s.cycles} compute mean {s.compute_mean_ms:.2f} ms "
                  f"max {s.compute_max_ms:.2f} ms deadline misses {s.deadline_misses}"))
    for name in sorted(hwm):
        print(f"rss  {name}: VmHWM {hwm[name] / 1024.0:.1f} MiB (qemu process: emulator + arm64 guest)")
    print("PASS" if ok else "FAIL", flush=True)
    rospy.signal_shutdown("done")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
