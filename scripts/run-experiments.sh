#!/usr/bin/env bash
# make experiments: the in-process runner over seeds x weighting {covariance, none, fixed} x the
# shipped ISS scenarios, then results/experiments/{summary.json,report.md,fig_*.png}.
#   run-experiments.sh [SEEDS (default 1-50)] [OUT (default results/experiments)] [SCENARIOS...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seeds="${1:-1-50}"
out="${2:-$root/results/experiments}"
shift 2 2>/dev/null || shift $# 
scenarios=("$@")
if [ ${#scenarios[@]} -eq 0 ]; then scenarios=(iss_two_walls iss_astronaut_replan iss_payload); fi
# RATTLE_MISSION_BIN: another build's runner (make sanitize sets its own); default make build's.
bin="${RATTLE_MISSION_BIN:-$root/.ws/devel/lib/rattle/rattle_mission}"
if [ ! -x "$bin" ]; then echo "[experiments] $bin not built"; exit 1; fi
mkdir -p "$out"
start=$(date +%s)
n=0; total=$(( ${#scenarios[@]} * 3 ))
for sc in "${scenarios[@]}"; do
  for mode in covariance none fixed; do
    n=$((n + 1))
    echo "[experiments] ($n/$total) $sc, weighting $mode, seeds $seeds ($(( $(date +%s) - start )) s so far)"
    "$bin" --scenario "$root/config/scenarios/$sc.yaml" --config "$root/config" --seeds "$seeds" \
      --weighting "$mode" --out "$out/${sc}_${mode}" --trace-seeds "${seeds%%[-,]*}" --jobs "$(nproc)"
  done
done
echo "[experiments] runs done in $(( $(date +%s) - start )) s"
/usr/bin/python3 "$root/scripts/experiments_report.py" "$out" --scenario-dir "$root/config/scenarios"
