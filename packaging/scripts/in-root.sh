#!/usr/bin/env bash
# Runs a command inside a root made by make-root.sh, as root, with this
# repository bound read-only at /mnt/omegad-src (clone it from there: a
# fresh clone, as CI has). systemd-nspawn, not chroot: it mounts /proc, /sys
# and /dev for the command and removes them after, also on failure.
#   in-root.sh DIR COMMAND [ARG...]
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
dir=${1:?usage: in-root.sh DIR COMMAND [ARG...]}
shift
[ $# -gt 0 ] || { echo "usage: in-root.sh DIR COMMAND [ARG...]" >&2; exit 1; }
# --register=no --keep-unit: no machined is needed (a CI machine may have no
# system bus). --pipe: the command's output is CI's, not a console's.
exec systemd-nspawn --quiet --register=no --keep-unit --pipe --directory="$dir" \
  --bind-ro="$src:/mnt/omegad-src" --setenv=CI="${CI:-}" --setenv=TERM=dumb \
  --chdir=/root "$@"
