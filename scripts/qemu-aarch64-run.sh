#!/usr/bin/env bash
# Runs an aarch64 program of the cross-built cores under qemu-user:
#   scripts/qemu-aarch64-run.sh [--sysroot=<dir>] <program> [args...]
# The dynamic loader, libc and libstdc++ come from the cross toolchain (/usr/aarch64-linux-gnu);
# every other shared library from the private sysroot (default <repo>/.ws/sysroot-arm64, or
# $RATTLE_ARM64_SYSROOT). These timings are emulated, not those of an ARM computer.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
sysroot="${RATTLE_ARM64_SYSROOT:-$root/.ws/sysroot-arm64}"
case "${1:-}" in --sysroot=*) sysroot="${1#--sysroot=}"; shift ;; esac
[ $# -ge 1 ] || { echo "usage: $0 [--sysroot=<dir>] <aarch64 program> [args...]" >&2; exit 2; }
qemu="$(command -v qemu-aarch64-static || command -v qemu-aarch64 || true)"
[ -n "$qemu" ] || { echo "qemu-aarch64-static not found (apt-get install qemu-user-static)" >&2; exit 2; }
toolchain_libs=/usr/aarch64-linux-gnu
[ -e "$toolchain_libs/lib/ld-linux-aarch64.so.1" ] ||
  { echo "$toolchain_libs/lib/ld-linux-aarch64.so.1 not found (apt-get install g++-aarch64-linux-gnu)" >&2; exit 2; }
lib="$sysroot/usr/lib/aarch64-linux-gnu"
export QEMU_LD_PREFIX="$toolchain_libs"
# Guest's library path (qemu passes the environment through; host programs are not affected
# because qemu-aarch64-static is static).
# Debian 12 still ships some libraries under /lib/<triplet> (zlib1g: /lib/aarch64-linux-gnu/libz.so.1),
# which on a machine without arm64 packages exist only in the sysroot's /lib.
export LD_LIBRARY_PATH="$lib:$lib/blas:$lib/lapack:$sysroot/lib/aarch64-linux-gnu:$sysroot/usr/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
exec "$qemu" "$@"
