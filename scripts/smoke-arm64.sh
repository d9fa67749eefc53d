#!/usr/bin/env bash
# Smoke test of the arm64 nodes: runs the cross-built node binaries of the arm64 install space
# (.ws/install-arm64, made by `make nodes-arm64`) under qemu-user against a roscore on this host and
# checks the graph with scripts/smoke_arm64_check.py (a host rospy node).
#   scripts/smoke-arm64.sh [core|all] [mission seconds (default 20 core, 45 all)]
# core: sim, estimator and tube MPC (the tube holds the start without plans); all: the whole graph
# of launch/rattle.launch. The launch files and settings are those of the arm64 install space; each
# node executable roslaunch finds is a host wrapper that execs qemu on the arm64 binary (so the
# launch files are unchanged). Last line PASS or FAIL. Emulated timings: the planners' wall-clock
# budgets are 10-50x too short under qemu, so their plans may time out; the check asks for a plan.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
export PATH="/usr/bin:$PATH"
which="${1:-all}"
# Default mission seconds: 20 for the core graph; 45 for the whole graph, whose scenario holds 20 s
# before the first global plan and then waits for the local planner's first plan.
mission_s="${2:-}"
[ -n "$mission_s" ] || { [ "$which" = core ] && mission_s=20 || mission_s=45; }
install="${RATTLE_ARM64_INSTALL:-$root/.ws/install-arm64}"
sysroot="${RATTLE_ARM64_SYSROOT:-$root/.ws/sysroot-arm64}"
rtf="${SMOKE_RTF:-1.0}"
run="$root/.ws/smoke-arm64"
fail() { echo "[smoke-arm64] $*"; echo "FAIL"; exit 1; }
for n in rattle_sim_node rattle_estimator_node rattle_tube_mpc_node rattle_global_planner_node rattle_local_planner_node; do
  [ -x "$install/lib/rattle/$n" ] || fail "$install/lib/rattle/$n missing (run make nodes-arm64)"
  file -L "$install/lib/rattle/$n" | grep -q 'ARM aarch64' || fail "$install/lib/rattle/$n is not an aarch64 program"
done
case "$which" in
  core) nodes="sim,estimator,tube_mpc"; launches="sim estimator tube_mpc" ;;
  all) nodes="sim,estimator,tube_mpc,global_planner,local_planner"; launches="" ;;
  *) fail "usage: $0 [core|all] [mission seconds]" ;;
esac
rm -rf "$run"
mkdir -p "$run/shim/lib/rattle" "$run/ros_home/log"
# The shim prefix: a catkin workspace marker and one host wrapper per node that records its pid
# (exec keeps it: the qemu process) and runs the arm64 binary under qemu.
touch "$run/shim/.catkin"
pids="$run/pids"
: > "$pids"
for n in sim estimator tube_mpc global_planner local_planner; do
  cat > "$run/shim/lib/rattle/rattle_${n}_node" <<WRAP
#!/usr/bin/env bash
echo "$n \$\$" >> "$pids"
exec "$root/scripts/qemu-aarch64-run.sh" --sysroot="$sysroot" "$install/lib/rattle/rattle_${n}_node" "\$@"
WRAP
  chmod +x "$run/shim/lib/rattle/rattle_${n}_node"
done
# The arm64 install space's environment (its generated Python messages serve the host checker),
# with the shim first so that roslaunch starts the wrappers.
set +u; source "$install/setup.bash"; set -u
export CMAKE_PREFIX_PATH="$run/shim:$install${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export ROS_PACKAGE_PATH="$install/share:/usr/share"
export ROS_HOME="$run/ros_home"
export ROS_LOG_DIR="$ROS_HOME/log"
export ROS_MASTER_URI="http://localhost:${RATTLE_MASTER_PORT:-11431}"
scenario="$install/share/rattle/config/scenarios/iss_astronaut_replan.yaml"
if [ "$which" = all ]; then
  launch_file="$install/share/rattle/launch/rattle.launch"
  launch_args=("scenario:=$scenario" "real_time_factor:=$rtf")
else
  launch_file="$run/smoke.launch"
  {
    echo "<launch>"
    for l in $launches; do
      echo "  <include file=\"\$(find rattle)/launch/$l.launch\"><arg name=\"scenario\" value=\"$scenario\"/>"
      [ "$l" = sim ] && echo "    <arg name=\"real_time_factor\" value=\"$rtf\"/>"
      echo "  </include>"
    done
    echo "</launch>"
  } > "$launch_file"
  launch_args=()
fi
echo "[smoke-arm64] roscore on $ROS_MASTER_URI; arm64 nodes under qemu: $nodes; $mission_s s of mission"
roscore -p "${ROS_MASTER_URI##*:}" > "$run/roscore.log" 2>&1 &
core=$!
launch_pid=""
cleanup() {
  [ -n "$launch_pid" ] && kill -INT "$launch_pid" 2>/dev/null && wait "$launch_pid" 2>/dev/null
  kill "$core" 2>/dev/null; wait "$core" 2>/dev/null
}
trap cleanup EXIT
for _ in $(seq 1 60); do rostopic list > /dev/null 2>&1 && break; sleep 1; done
roslaunch "$launch_file" "${launch_args[@]}" > "$run/roslaunch.log" 2>&1 &
launch_pid=$!
# Wall timeout: start-up under qemu takes tens of seconds, then the sim runs at about rtf.
timeout_s=$(python3 -c "print(int(120 + 4 * $mission_s / max($rtf, 0.05)))")
/usr/bin/python3 "$root/scripts/smoke_arm64_check.py" "$mission_s" "$timeout_s" "$nodes" "$pids" > "$run/check.log" 2>&1 &
check=$!
# roslaunch ends when a required node dies (e.g. a missing library): stop the check then.
while kill -0 "$check" 2>/dev/null; do
  if ! kill -0 "$launch_pid" 2>/dev/null; then
    echo "[smoke-arm64] roslaunch exited early: $(grep -m1 -E 'error while loading|REQUIRED process|died' "$run/roslaunch.log")"
    kill "$check" 2>/dev/null
    launch_pid=""
    break
  fi
  sleep 2
done
wait "$check"
rc=$?
cat "$run/check.log"
echo "[smoke-arm64] node processes:"
while read -r name pid; do
  echo "  $name pid $pid: $(readlink /proc/"$pid"/exe 2>/dev/null || echo exited) $(tr '\0' ' ' < /proc/"$pid"/cmdline 2>/dev/null | cut -c1-120)"
done < "$pids"
echo "[smoke-arm64] logs: $run (roslaunch.log, ros_home/log)"
[ "$rc" -eq 0 ] || { echo "FAIL"; exit 1; }
echo "PASS"
