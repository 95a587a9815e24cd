#!/usr/bin/env bash
# Installs the Debian packages listed in build-deps.txt that are not yet
# installed. Safe to run again: with everything present it does nothing.
# The list serves Debian 12 (bookworm) and 13 (trixie) alike: the package
# names are the same on both (their versions differ; README's library table).
# On another release it says so and tries the same list.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if release=$("$here/debian-release.sh" --check 2>&1); then
  echo "build dependencies: for Debian $release"
else
  echo "warning: $release; trying the same packages" >&2
fi
mapfile -t wanted < <(grep -Ev '^\s*(#|$)' "$here/build-deps.txt")
exec "$here/apt-ensure.sh" "build dependencies" "${wanted[@]}"
