#!/usr/bin/env bash
# Prints the Debian release this machine runs (its codename: bookworm,
# trixie), read from /etc/os-release; Raspberry Pi OS gives the codename of
# the Debian release it is built on. With --check it also fails, naming the
# supported releases, when this one is not among them.
#   debian-release.sh [--check]
set -euo pipefail
supported="bookworm trixie"
codename=$( (. /etc/os-release 2>/dev/null && echo "${VERSION_CODENAME:-}") || true)
if [ -z "$codename" ]; then
  echo "debian-release.sh: /etc/os-release names no VERSION_CODENAME: this is not a Debian system;" \
       "omegad builds on Debian 12 (bookworm) and 13 (trixie) and their Raspberry Pi OS" >&2
  exit 1
fi
if [ "${1:-}" = --check ] && ! [[ " $supported " == *" $codename "* ]]; then
  echo "debian-release.sh: this machine runs '$codename'; omegad is built and tested on Debian 12" \
       "(bookworm) and 13 (trixie) and their Raspberry Pi OS (docs/install.md)" >&2
  exit 1
fi
echo "$codename"
