#!/usr/bin/env bash
# The private arm64 sysroot (kept for its callers): scripts/fetch-sysroot.sh arm64 [dir].
exec "$(cd "$(dirname "$0")" && pwd)/fetch-sysroot.sh" arm64 "$@"
