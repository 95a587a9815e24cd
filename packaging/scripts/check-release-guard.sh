#!/usr/bin/env bash
# Checks that a package built for another Debian release is refused by apt on
# this one because of its dependencies, before anything is unpacked: a
# bookworm package on trixie must fail at install, not at run time with a
# missing library. Nothing is installed (apt-get --simulate).
#   check-release-guard.sh DEB
set -euo pipefail
deb=${1:?usage: check-release-guard.sh DEB}
fail() { echo "check-release-guard: $*" >&2; exit 1; }
here=$(cd "$(dirname "$0")" && pwd)
release=$("$here/debian-release.sh")
version=$(dpkg-deb -f "$deb" Version)
case $version in
  *"~${release}1") fail "$deb ($version) is built for this release ($release): nothing to check" ;;
esac
[ -n "$(find /var/lib/apt/lists -name '*_Packages' -print -quit 2>/dev/null)" ] || apt-get update -qq
if out=$(apt-get install --simulate --no-install-recommends "$(realpath "$deb")" 2>&1); then
  echo "$out" >&2
  fail "apt would install $deb ($version) on $release: its dependencies do not pin its release"
fi
grep -q 'unmet dependencies' <<<"$out" ||
  { echo "$out" >&2; fail "apt refused $deb, but not for its dependencies"; }
echo "check-release-guard: $deb ($version) refused on $release for its dependencies:"
grep -E '^ *(omegad|Depends)' <<<"$out" | sed 's/^/  /' | head -n 12
