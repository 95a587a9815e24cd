#!/usr/bin/env bash
# Installs the Debian packages listed in build-deps.txt that are not yet
# installed. Safe to run again: with everything present it does nothing.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
mapfile -t wanted < <(grep -Ev '^\s*(#|$)' "$here/build-deps.txt")
exec "$here/apt-ensure.sh" "build dependencies" "${wanted[@]}"
