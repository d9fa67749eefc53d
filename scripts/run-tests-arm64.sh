#!/usr/bin/env bash
# Runs every gtest of the arm64 cross-build (.ws/cores-arm64, made by `make cores-arm64`) under
# qemu-user through scripts/qemu-aarch64-run.sh; the last line is `N passed, M failed` as for
# `make test`. Wall times are those of the emulation, not of an ARM computer. The cross-build registers
# one ctest entry per gtest case (cmake/rattle_helpers.cmake), so the timeout bounds one case.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${RATTLE_ARM64_BUILD:-$root/.ws/cores-arm64}"
results="$build/test_results"
if [ ! -f "$build/CTestTestfile.cmake" ]; then
  echo "[test-arm64] no cross-build in $build (run make cores-arm64)"
  echo "0 passed, 1 failed"
  exit 1
fi
rm -rf "$results"
mkdir -p "$results"
start=$(date +%s)
echo "[test-arm64] running the core gtests under qemu-aarch64 (emulated timings)"
ctest --test-dir "$build" --timeout "${RATTLE_ARM64_TEST_TIMEOUT:-900}" -j "${RATTLE_ARM64_TEST_JOBS:-1}" --output-on-failure 2>&1 |
  tee "$build/test.log" | grep --line-buffered -E '^ *[0-9]+/[0-9]+ Test|tests passed|tests failed'
# A test that crashed or timed out leaves no XML: count it as a failure.
extra=0
for t in $(ctest --test-dir "$build" -N | sed -n 's/^ *Test *#[0-9]*: *//p'); do
  if [ ! -s "$results/$t.xml" ]; then
    echo "FAILED $t: no result file (crash or timeout, see $build/test.log)"
    extra=$((extra + 1))
  fi
done
echo "[test-arm64] finished in $(( $(date +%s) - start )) s (log: $build/test.log)"
python3 "$root/scripts/count_tests.py" "$results" --extra-failures "$extra"
