#!/usr/bin/env bash
# Runs omegad on simulated sensors (config/sim.toml) in the background and
# omegactl's live view in the foreground. Ctrl-C stops both; the socket is
# removed. Usage: run-sim.sh [BUILD_DIR] [extra omegactl watch options...]
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-build}
shift || true
case $build in /*) ;; *) build=$PWD/$build ;; esac

omegad=$build/services/omegad
omegactl=$build/services/omegactl
for binary in "$omegad" "$omegactl"; do
  if [ ! -x "$binary" ]; then
    echo "run-sim.sh: $binary not found; build first: packaging/scripts/build.sh $build" >&2
    exit 1
  fi
done

run_dir=${XDG_RUNTIME_DIR:-${TMPDIR:-/tmp}}
socket=$run_dir/omegad-sim.$$.sock
log=$build/omegad-sim.log
daemon_pid=

cleanup() {
  trap - INT TERM EXIT
  if [ -n "$daemon_pid" ] && kill -0 "$daemon_pid" 2>/dev/null; then
    kill -TERM "$daemon_pid" 2>/dev/null || true
  fi
  if [ -n "$daemon_pid" ]; then
    wait "$daemon_pid" 2>/dev/null || true
  fi
  rm -f "$socket"
}
trap cleanup EXIT
trap 'cleanup; exit 130' INT
trap 'cleanup; exit 143' TERM

# omegad refuses root unless told; simulated sensors touch no hardware.
allow_root=()
[ "$(id -u)" -ne 0 ] || allow_root=(--allow-root)
"$omegad" --config "$src/config/sim.toml" --socket "$socket" --foreground "${allow_root[@]}" >"$log" 2>&1 &
daemon_pid=$!

# Wait for the socket (bring-up takes well under a second; allow a slow machine).
for _ in $(seq 1 300); do
  [ -S "$socket" ] && break
  if ! kill -0 "$daemon_pid" 2>/dev/null; then
    echo "run-sim.sh: omegad exited during start-up; its log ($log):" >&2
    cat "$log" >&2
    exit 1
  fi
  sleep 0.1
done
if [ ! -S "$socket" ]; then
  echo "run-sim.sh: omegad did not create $socket within 30 s; its log: $log" >&2
  exit 1
fi

echo "omegad runs on simulated sensors (the article's pendulum); log: $log"
echo "socket: $socket; Ctrl-C stops both"
"$omegactl" --socket "$socket" watch --rate 20 "$@" || true
