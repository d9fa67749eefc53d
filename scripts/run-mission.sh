#!/usr/bin/env bash
# make mission: runs the in-process mission runner (no ROS) over seeds.
#   run-mission.sh SCENARIO SEEDS WEIGHTING OUT   (WEIGHTING empty: the scenario's own)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
scenario="$1"; seeds="$2"; weighting="$3"; out="$4"
bin="$root/.ws/devel/lib/rattle/rattle_mission"
if [ ! -x "$bin" ]; then echo "[mission] $bin not built"; exit 1; fi
args=(--scenario "$scenario" --seeds "$seeds" --out "$out" --config "$root/config")
if [ -n "$weighting" ]; then args+=(--weighting "$weighting"); fi
"$bin" "${args[@]}" --jobs "$(nproc)"
/usr/bin/python3 "$root/scripts/mission_report.py" "$out" --plot "$out/variances.png"
