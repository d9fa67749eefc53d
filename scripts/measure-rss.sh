#!/usr/bin/env bash
# Peak resident memory of each node during a demo mission: runs scripts/run-demo.sh (arguments
# passed on, e.g. real_time_factor:=1 stop_at_goal:=true) and samples /proc/<pid>/status of every
# rattle_*_node process every second; VmHWM is the kernel's peak RSS of the process, read until it
# exits. Prints one line per node: `rss <node> VmHWM <MiB> VmRSS-last <MiB>`.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${RATTLE_RSS_OUT:-$root/results/rss}"
mkdir -p "$out"
"$root/scripts/run-demo.sh" "$@" > "$out/demo.log" 2>&1 &
demo=$!
declare -A hwm rss
while kill -0 "$demo" 2>/dev/null; do
  for d in /proc/[0-9]*; do
    cmd="$( { tr '\0' ' ' < "$d/cmdline"; } 2>/dev/null)" || continue
    case "$cmd" in
      *"$root/.ws/devel/lib/rattle/rattle_"*_node*)
        n="$(basename "${cmd%% *}")"
        h="$(awk '/^VmHWM:/ {print $2}' "$d/status" 2>/dev/null)"
        r="$(awk '/^VmRSS:/ {print $2}' "$d/status" 2>/dev/null)"
        [ -n "$h" ] || continue
        [ "${hwm[$n]:-0}" -ge "$h" ] || hwm[$n]=$h
        rss[$n]=$r ;;
    esac
  done
  sleep 1
done
wait "$demo"
rc=$?
grep -E '"goal_reached"|"time_to_goal_s"|"mission_time_s"' "$root/results/latest/summary.json" 2>/dev/null | tr -d ' ,' | tr '\n' ' '
echo "(demo exit $rc, log $out/demo.log)"
for n in "${!hwm[@]}"; do
  awk -v n="$n" -v h="${hwm[$n]}" -v r="${rss[$n]:-0}" 'BEGIN {printf "rss %-28s VmHWM %6.1f MiB  VmRSS-last %6.1f MiB\n", n, h/1024, r/1024}'
done | sort | tee "$out/rss.txt"
