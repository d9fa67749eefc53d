#!/usr/bin/env bash
# Runs a cross-built program under qemu-user:
#   scripts/qemu-run.sh <arm64|armhf> [--sysroot=<dir>] <program> [args...]
# The dynamic loader, libc and libstdc++ come from the cross toolchain (/usr/<triplet>); every other
# shared library from the private sysroot (default <repo>/.ws/sysroot-<arch>, or $RATTLE_ARM64_SYSROOT /
# $RATTLE_ARMHF_SYSROOT), then from the caller's LD_LIBRARY_PATH (e.g. a cross-built install space).
# These timings are emulated, not those of an ARM computer.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
arch="${1:-}"; shift || true
case "$arch" in
  arm64) triplet=aarch64-linux-gnu; qemu_name=qemu-aarch64; loader=ld-linux-aarch64.so.1; gxx=g++-aarch64-linux-gnu
         sysroot="${RATTLE_ARM64_SYSROOT:-$root/.ws/sysroot-arm64}" ;;
  armhf) triplet=arm-linux-gnueabihf; qemu_name=qemu-arm; loader=ld-linux-armhf.so.3; gxx=g++-arm-linux-gnueabihf
         sysroot="${RATTLE_ARMHF_SYSROOT:-$root/.ws/sysroot-armhf}" ;;
  *) echo "usage: $0 <arm64|armhf> [--sysroot=<dir>] <program> [args...]" >&2; exit 2 ;;
esac
case "${1:-}" in --sysroot=*) sysroot="${1#--sysroot=}"; shift ;; esac
[ $# -ge 1 ] || { echo "usage: $0 $arch [--sysroot=<dir>] <program> [args...]" >&2; exit 2; }
qemu="$(command -v "$qemu_name-static" || command -v "$qemu_name" || true)"
[ -n "$qemu" ] || { echo "$qemu_name-static not found (apt-get install qemu-user-static)" >&2; exit 2; }
toolchain_libs=/usr/$triplet
[ -e "$toolchain_libs/lib/$loader" ] ||
  { echo "$toolchain_libs/lib/$loader not found (apt-get install $gxx)" >&2; exit 2; }
lib="$sysroot/usr/lib/$triplet"
export QEMU_LD_PREFIX="$toolchain_libs"
# Guest's library path (qemu passes the environment through; host programs are not affected
# because qemu-*-static is static). Debian 12 still ships some libraries under /lib/<triplet>
# (zlib1g: libz.so.1), which on a machine without packages of that architecture exist only in the
# sysroot's /lib.
export LD_LIBRARY_PATH="$lib:$lib/blas:$lib/lapack:$sysroot/lib/$triplet:$sysroot/usr/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
exec "$qemu" "$@"
