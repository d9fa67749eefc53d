#!/usr/bin/env bash
# make sanitize: the whole package (cores, nodes, gtests) built with AddressSanitizer and
# UndefinedBehaviorSanitizer in its own catkin workspace .ws/sanitize (never the one of
# `make build`), then every gtest and rostest run on it; the last line is `N passed, M failed` as
# for `make test`, counting every sanitizer report as one more failure.
#
# Practical on a loaded 2-core machine: -O1 -g1 (about half the compile time of -O3 -g, the
# sanitizers' usual optimisation level), only what the tests run (nodes, gtests, the runner,
# messages; no benchmark), a persistent build directory (a second run recompiles only what
# changed) and ccache when installed. RATTLE_SANITIZE_JOBS compile jobs (default 1).
#
# Reports: every instrumented process (gtest, node, runner) writes its ASan / LSan report to
# .ws/sanitize/reports/<tool>.<pid> (a node's report never reaches rostest otherwise: it is
# printed when roslaunch stops the node, after the test has passed); UBSan reports go to stderr
# and are collected from the test log, the gtest logs and the nodes' logs (.ws/sanitize/ros_home). halt_on_error ends the
# process at its first report, so a gtest with a report has no result file or a failed one.
# RATTLE_SANITIZE_TESTS=gtest runs only the gtests.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
export PATH="/usr/bin:$PATH"
ws="$root/.ws/sanitize"
reports="$ws/reports"
jobs="${RATTLE_SANITIZE_JOBS:-1}"
what="${RATTLE_SANITIZE_TESTS:-all}"
start=$(date +%s)
mkdir -p "$ws/src"
if [ ! -e "$ws/src/rattle" ]; then ln -s "$root" "$ws/src/rattle"; fi
# shellcheck disable=SC1091
source /usr/share/catkin/setup.bash 2>/dev/null || true

# EIGEN_MALLOC_ALREADY_ALIGNED=1: Eigen allocates with plain malloc, as it does in every library of
# the system built without AddressSanitizer (glibc's malloc is 16-byte aligned on x86-64 and
# aarch64); under -fsanitize=address Eigen would switch to its own aligned allocator. Measured
# without it: liborocos-kdl (loaded with tf2) exports its own, uninstrumented instantiation of
# VectorXd's assignment, the dynamic linker bound the local planner's calls to it, and the vectors
# it allocated with malloc were freed by our instrumented code with Eigen's handmade aligned free:
# 17 heap-buffer-overflow reports from the local planner node, all at that free.
san="-fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=undefined -fno-omit-frame-pointer -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi
cmake_args=(-DCMAKE_BUILD_TYPE=Sanitize -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON
  "-DCMAKE_CXX_FLAGS_SANITIZE=-O1 -g1 $san" "-DCMAKE_C_FLAGS_SANITIZE=-O1 -g1 $san"
  "-DCMAKE_EXE_LINKER_FLAGS_SANITIZE=-fsanitize=address,undefined"
  "-DCMAKE_SHARED_LINKER_FLAGS_SANITIZE=-fsanitize=address,undefined" "${launcher[@]}")

cd "$ws"
echo "[sanitize] configuring $ws (ASan + UBSan, -O1 -g1${launcher:+, ccache})"
if [ ! -e "$ws/src/CMakeLists.txt" ]; then ln -s /usr/share/catkin/cmake/toplevel.cmake "$ws/src/CMakeLists.txt"; fi
if ! cmake -S "$ws/src" -B "$ws/build" "${cmake_args[@]}" -DCATKIN_DEVEL_PREFIX="$ws/devel" \
     -DCMAKE_INSTALL_PREFIX="$ws/install" -G "Unix Makefiles" > "$ws/configure.log" 2>&1; then
  echo "[sanitize] configure failed (see $ws/configure.log)"; echo "0 passed, 1 failed"; exit 1
fi
# What the tests run: the nodes the launch files start, the runner, every gtest, the messages and
# the dynamic_reconfigure modules for the Python test nodes. No benchmark.
nodes=$(grep -ho 'type="rattle_[a-z_]*_node"' "$root"/launch/*.launch "$root"/test/*.test "$root"/test/*.launch \
  | sed 's/type="\(.*\)"/\1/' | sort -u)
targets=(rattle_generate_messages rattle_gencfg $nodes rattle_mission_app tests)
echo "[sanitize] building ${targets[*]} (-j$jobs)"
bstart=$(date +%s)
if ! make -C "$ws/build" -j"$jobs" "${targets[@]}" > "$ws/build.log" 2>&1; then
  echo "[sanitize] build failed (see $ws/build.log)"; echo "0 passed, 1 failed"; exit 1
fi
echo "[sanitize] built in $(( $(date +%s) - bstart )) s"
# Configure again now that the devel space has its Python modules: catkin's env cache
# (build/catkin_generated/setup_cached.sh, which `make run_tests` runs every test under) is a
# snapshot taken at configure time, and the first configure saw no devel/lib/python3: its
# PYTHONPATH='' hid the generated rattle.msg from every Python test node (measured: 19 rostests
# failed with "No module named 'rattle'"). catkin_make does this itself in make test.
if ! cmake -S "$ws/src" -B "$ws/build" "${cmake_args[@]}" -DCATKIN_DEVEL_PREFIX="$ws/devel" \
     -DCMAKE_INSTALL_PREFIX="$ws/install" -G "Unix Makefiles" >> "$ws/configure.log" 2>&1; then
  echo "[sanitize] configure failed (see $ws/configure.log)"; echo "0 passed, 1 failed"; exit 1
fi

# shellcheck disable=SC1091
set +u; source "$ws/devel/setup.bash"; set -u
results="$ws/build/test_results"
rm -rf "$results" "$reports"
mkdir -p "$results" "$reports"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1:log_path=$reports/asan"
# UBSan in this combined build ignores log_path (measured with GCC 12: the report goes to stderr
# whatever UBSAN_OPTIONS or ASAN_OPTIONS say), so its reports are collected from the logs below.
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The nodes' logs (their stderr) in a folder of this run, searched for UBSan reports afterwards.
export ROS_HOME="$ws/ros_home"
rm -rf "$ROS_HOME"
mkdir -p "$ROS_HOME"
export LSAN_OPTIONS="log_path=$reports/lsan:suppressions=$root/scripts/sanitize/lsan.supp"
export RATTLE_SOURCE_DIR="$root"
# The in-process runner the experiments test starts (scripts/run-experiments.sh): this build's.
export RATTLE_MISSION_BIN="$ws/devel/lib/rattle/rattle_mission"
# The devel space the demo test's scripts/run-demo.sh sources: this build's.
export RATTLE_DEVEL="$ws/devel"
tstart=$(date +%s)
if [ "$what" = gtest ]; then
  echo "[sanitize] running the gtests"
  for t in "$ws"/devel/lib/rattle/*_test; do
    n=$(basename "$t")
    "$t" --gtest_output="xml:$results/gtest-$n.xml" > "$ws/gtest-$n.log" 2>&1 || echo "FAILED $n (see $ws/gtest-$n.log)"
  done
else
  echo "[sanitize] running the gtests and rostests"
  if ! make -C "$ws/build" run_tests -j1 > "$ws/test.log" 2>&1; then
    echo "[sanitize] 'make run_tests' reported an error (see $ws/test.log)"
  fi
  grep -E '^\[ROSTEST\]|^\[Testcase|SUMMARY|^ \* RESULT' "$ws/test.log" | tail -n 200
fi
echo "[sanitize] tests ran in $(( $(date +%s) - tstart )) s"
# One failure per process that reported an error (the files are named <tool>.<pid>); a file with
# only LSan's list of the suppressions it used is not one.
extra=0
for f in "$reports"/*; do
  [ -s "$f" ] || continue
  if ! grep -q -E 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$f"; then
    echo "sanitizer note $f: $(grep -c -E '^ +[0-9]+ +[0-9]+ ' "$f") suppression(s) used, no error"
    continue
  fi
  extra=$((extra + 1))
  echo "SANITIZER REPORT $f: $(grep -m1 -E 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$f")"
  grep -m3 -E '^ +#[0-9]+ 0x[0-9a-f]+ in .*rattle' "$f" | sed 's/^/    /'
done
# UBSan reports (stderr): in the gtest and rostest logs and the nodes' logs; one failure each.
while IFS= read -r line; do
  [ -n "$line" ] || continue
  extra=$((extra + 1))
  echo "SANITIZER REPORT (UBSan) $line"
done < <(grep -rH "runtime error:" "$ws"/test.log "$ws"/gtest-*.log "$ROS_HOME" 2>/dev/null | sort -u)
echo "[sanitize] finished in $(( $(date +%s) - start )) s (logs: $ws/*.log, reports: $reports)"
python3 "$root/scripts/count_tests.py" "$results" --extra-failures "$extra"
