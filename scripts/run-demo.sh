#!/usr/bin/env bash
# Runs the main mission in simulation until it is done (at rest in the goal region, failed, or the
# scenario's time limit) and writes results/<UTC time stamp>/{summary.json,report.md,geometry.json,
# mission.bag,fig_*.png} (report and figures: scripts/run_report.py);
# results/latest points at the newest run. No earlier run is ever deleted.
#   scripts/run-demo.sh [scenario.yaml] [--rviz] [extra roslaunch args, e.g. real_time_factor:=5]
# Ctrl-C ends the run cleanly: the bag is closed (or re-indexed) and summary.json says "interrupted".
# RATTLE_RESULTS_DIR replaces <repository>/results (e.g. for tests).
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
export PATH="/usr/bin:$PATH"
scenario="${1:-$root/config/scenarios/iss_astronaut_replan.yaml}"
shift || true
scenario="$(realpath "$scenario")"
args=()
rviz=false
for a in "$@"; do
  if [ "$a" = "--rviz" ]; then rviz=true; else args+=("$a"); fi
done
results="${RATTLE_RESULTS_DIR:-$root/results}"
mkdir -p "$results"
# A results/latest left as a folder by an older version is kept under its own time stamp.
if [ -d "$results/latest" ] && [ ! -L "$results/latest" ]; then
  old="$results/$(date -u -r "$results/latest" +%Y%m%dT%H%M%SZ)-previous"
  mv "$results/latest" "$old" && echo "[demo] kept the previous results/latest as $old"
fi
stamp="$(date -u +%Y%m%dT%H%M%SZ)"
run="$stamp"; n=1
while ! mkdir "$results/$run" 2>/dev/null; do n=$((n + 1)); run="$stamp-$n"; done
out="$results/$run"
# results/latest -> this run, replaced atomically (a new link under a temporary name, then rename).
ln -sfn "$run" "$results/.latest.$$" && mv -Tf "$results/.latest.$$" "$results/latest"

# RATTLE_DEVEL: another build's devel space (make sanitize sets its own); default make build's.
set +u; source "${RATTLE_DEVEL:-$root/.ws/devel}/setup.bash"; set -u
export ROS_HOME="$root/.ws/ros_home"
export ROS_LOG_DIR="$ROS_HOME/log"
mkdir -p "$ROS_LOG_DIR"
# A private master port so that the demo never collides with another roscore on this machine.
export ROS_MASTER_URI="http://localhost:${RATTLE_MASTER_PORT:-11411}"
echo "[demo] scenario $scenario -> $out"
launch=(roslaunch --wait rattle demo.launch "scenario:=$scenario" "output_dir:=$out" "rviz:=$rviz" "${args[@]}")
roscore -p "${ROS_MASTER_URI##*:}" > "$ROS_HOME/roscore.log" 2>&1 &
core=$!
interrupted=false
# Ctrl-C reaches roslaunch too (same process group), which stops every node with SIGINT; the
# script itself only notes it and goes on to close the run.
trap 'interrupted=true' INT TERM
trap 'kill $core 2>/dev/null; wait $core 2>/dev/null' EXIT
if [ "$rviz" = true ] && [ -z "${DISPLAY:-}" ]; then
  xvfb-run -a "${launch[@]}"
else
  "${launch[@]}"
fi
rc=$?
# A bag still .active (its recorder was killed before closing it) is re-indexed into mission.bag.
if [ -f "$out/mission.bag.active" ]; then
  echo "[demo] re-indexing the unclosed bag"
  rosbag reindex "$out/mission.bag.active" > /dev/null 2>&1 &&
    mv -f "$out/mission.bag.active" "$out/mission.bag"
  rm -f "$out/mission.bag.orig.active"
fi
# summary.json: the monitor's; a run stopped before the monitor could finish keeps its last
# checkpoint ("running") marked interrupted, or gets a minimal one.
python3 - "$out/summary.json" "$interrupted" "$rc" "$scenario" <<'EOF'
import json, os, sys
path, interrupted, rc, scenario = sys.argv[1], sys.argv[2] == "true", int(sys.argv[3]), sys.argv[4]
try:
    with open(path) as f:
        s = json.load(f)
except (OSError, ValueError):
    s = {"scenario_file": scenario, "status": "running", "status_reason": "the monitor wrote no summary"}
if s.get("status") in (None, "running"):
    # Ctrl-C (or a kill) before the monitor's final summary: "interrupted"; a launch that failed: "error".
    s["status"] = "interrupted" if interrupted or rc == 0 else "error"
    s["status_reason"] = ("stopped (%s) before the monitor's final summary; the figures are the last "
                          "checkpoint's" % ("Ctrl-C" if interrupted else "roslaunch exit %d" % rc))
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(s, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)
EOF
echo "[demo] summary:"; cat "$out/summary.json"
ls -la "$out"
status="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1])).get("status"))' "$out/summary.json")"
echo "[demo] $status: $out (results/latest)"
[ "$status" = succeeded ] || exit 1
