#!/usr/bin/env bash
# Runs an aarch64 program of the cross-build under qemu-user (see scripts/qemu-run.sh):
#   scripts/qemu-aarch64-run.sh [--sysroot=<dir>] <program> [args...]
exec "$(cd "$(dirname "$0")" && pwd)/qemu-run.sh" arm64 "$@"
