#!/usr/bin/env bash
# Configures and builds into the given directory (default: build).
# Usage: build.sh [BUILD_DIR] [extra cmake -D options...]
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
dir=${1:-build}
shift || true
cmake -S "$src" -B "$dir" -G Ninja "$@" >/dev/null
cmake --build "$dir" -j"$(nproc)"
