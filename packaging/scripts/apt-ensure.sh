#!/usr/bin/env bash
# Installs, with apt, those of the given Debian packages that are not yet
# installed, with sudo when not root. Safe to run again: with everything
# present it does nothing. WHAT names the need in its messages.
#   apt-ensure.sh WHAT PACKAGE...
set -euo pipefail
what=${1:?usage: apt-ensure.sh WHAT PACKAGE...}
shift
missing=()
for pkg in "$@"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || missing+=("$pkg")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "$what: all $# packages present"
  exit 0
fi
echo "$what: installing ${missing[*]}"
as_root=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "error: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2; exit 1; }
  as_root=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
