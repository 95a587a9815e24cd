#!/usr/bin/env bash
# Builds and runs every test in the given build directory (default: build).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:-build}
shift || true
"$here/build.sh" "$dir" "$@"
ctest --test-dir "$dir" --output-on-failure -j"$(nproc)"
