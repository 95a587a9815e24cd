#!/usr/bin/env bash
# Builds the Debian package from a built tree and checks it the way a user
# would meet it: the control data, an install with apt, the installed
# binaries, and systemd's own checks of the installed units.
# Usage: check-package.sh BUILD_DIR [--install]
#   --install: install the package on this machine (CI does; it needs root).
set -euo pipefail
build=${1:?usage: check-package.sh BUILD_DIR [--install]}
install=${2:-}
fail() { echo "check-package: $*" >&2; exit 1; }

# CPack's DEB generator runs dpkg-shlibdeps, and needs file(1) to find what to run it on.
"$(dirname "$0")/apt-ensure.sh" "packaging" file dpkg-dev
cpack_log=$(cd "$build" && cpack -G DEB 2>&1) || { echo "$cpack_log" >&2; fail "cpack failed"; }
deb=$(ls -t "$build"/omegad_*.deb | head -1)
arch=$(dpkg-deb -f "$deb" Architecture)
depends=$(dpkg-deb -f "$deb" Depends)
version=$(dpkg-deb -f "$deb" Version)
echo "check-package: $deb: Version $version; Architecture $arch; Depends $depends"
cache=$(cmake -L -N "$build" 2>/dev/null)
expected=$(sed -n 's/^OMEGA_DEB_ARCH:STRING=//p' <<<"$cache")
[ -z "$expected" ] || [ "$arch" = "$expected" ] || fail "$deb is labelled $arch, built for $expected"
# The release its dependencies were resolved against is in the version.
release=$(sed -n 's/^OMEGA_DEB_RELEASE:STRING=//p' <<<"$cache")
[ -z "$release" ] || [[ $version == *"~${release}1" ]] ||
  fail "$deb has version $version, which does not name the release it was built on ($release)"
for lib in libgpiod libi2c libspdlog libsystemd libtomlplusplus; do
  case $depends in *"$lib"*) ;; *) fail "Depends lacks $lib (dpkg-shlibdeps did not run?): $depends" ;; esac
done
# Listed first, then searched: under pipefail, grep -q leaving early can
# kill tar with SIGPIPE mid-listing and fail the pipeline on a good package.
control_files=$(dpkg-deb --ctrl-tarfile "$deb" | tar -tf -)
grep -qx './conffiles' <<<"$control_files" || fail "no conffiles: /etc/omegad/omegad.toml would be overwritten on upgrade"

[ "$install" = --install ] || exit 0
[ "$arch" = "$(dpkg --print-architecture)" ] || fail "cannot install a $arch package on $(dpkg --print-architecture)"
here_release=$("$(dirname "$0")/debian-release.sh")
[ -z "$release" ] || [ "$release" = "$here_release" ] ||
  fail "cannot install a package built for $release on $here_release: build it there"
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$(realpath "$deb")" >/dev/null
/usr/bin/omegad --version
/usr/bin/omegactl --help >/dev/null
/usr/bin/omegad --check-config /etc/omegad/omegad.toml
id -nG omegad | grep -qw i2c || fail "user omegad is not in group i2c"
id -nG omegad | grep -qw gpio || fail "user omegad is not in group gpio"

# systemd-analyze verify exits 0 even on errors: any output is a failure.
units=(/lib/systemd/system/omegad.service /lib/systemd/system/omegad.socket)
out=$(systemd-analyze verify --man=no "${units[@]}" 2>&1) || true
[ -z "$out" ] || fail "systemd-analyze verify: $out"
exposure=$(systemd-analyze security --offline=true /lib/systemd/system/omegad.service 2>&1 |
           sed -n 's/.*Overall exposure level for omegad.service: \([0-9.]*\).*/\1/p')
[ -n "$exposure" ] || fail "systemd-analyze security printed no exposure level"
awk -v e="$exposure" 'BEGIN { exit !(e <= 2.0) }' || fail "exposure $exposure > 2.0"
echo "check-package: installed; units verify clean; exposure $exposure (at most 2.0)"
