#!/usr/bin/env bash
# Headless screenshot of the demo in rviz: docs/rviz.png after SECONDS s of wall clock (default 90).
#   scripts/rviz-screenshot.sh [seconds] [output.png]
# Runs scripts/run-demo.sh --rviz on a private virtual X server (Xvfb, 1400x900), grabs the screen
# with ImageMagick's `import`, then stops the demo.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
wait_s="${1:-90}"
out="${2:-$root/docs/rviz.png}"
display=":$((90 + RANDOM % 100))"
Xvfb "$display" -screen 0 1400x900x24 -nolisten tcp > /dev/null 2>&1 &
xvfb=$!
sleep 2
DISPLAY="$display" setsid "$root/scripts/run-demo.sh" "$root/config/scenarios/iss_astronaut_replan.yaml" --rviz \
  > "$root/.ws/rviz-screenshot.log" 2>&1 &
demo=$!
cleanup() {
  kill -INT -- "-$demo" 2>/dev/null
  sleep 5
  kill -- "-$demo" 2>/dev/null
  kill "$xvfb" 2>/dev/null
}
trap cleanup EXIT
sleep "$wait_s"
DISPLAY="$display" import -window root "$out" && echo "[rviz] screenshot $out"
