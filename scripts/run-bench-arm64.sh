#!/usr/bin/env bash
# Runs the benchmark programs of the arm64 cross-build under qemu-user and merges their results
# into results/bench-arm64/bench.json: `scripts/run-bench-arm64.sh [rattle_bench_<name> ...]`
# (default: all). The timings are EMULATED (qemu on the build host), for scale only: they say
# nothing precise about an ARM computer.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${RATTLE_ARM64_BUILD:-$root/.ws/cores-arm64}/rattle_bench"
out="$root/results/bench-arm64"
mkdir -p "$out"
cd "$root"
if [ $# -gt 0 ]; then progs=("${@/#/$bin/}"); else shopt -s nullglob; progs=("$bin"/rattle_bench_*); fi
if [ ${#progs[@]} -eq 0 ]; then echo "[bench-arm64] no benchmark programs in $bin (run make cores-arm64)"; exit 1; fi
status=0
for p in "${progs[@]}"; do
  echo "[bench-arm64] $(basename "$p") (under qemu: emulated timings)"
  start=$(date +%s)
  if ! RATTLE_BENCH_DIR="$out" "$root/scripts/qemu-aarch64-run.sh" "$p"; then
    echo "[bench-arm64] $(basename "$p") FAILED"; status=1
  fi
  echo "[bench-arm64] $(basename "$p") took $(( $(date +%s) - start )) s"
done
python3 "$root/scripts/merge_bench.py" "$out" "$out/bench.json" || status=1
exit $status
