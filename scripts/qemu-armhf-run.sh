#!/usr/bin/env bash
# Runs an armhf program of the cross-build under qemu-user (see scripts/qemu-run.sh):
#   scripts/qemu-armhf-run.sh [--sysroot=<dir>] <program> [args...]
exec "$(cd "$(dirname "$0")" && pwd)/qemu-run.sh" armhf "$@"
