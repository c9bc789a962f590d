#!/bin/sh
# AUTO-07p (Debian package auto-07p, with gfortran) on the flanged worn-profile wheelset, in a
# scratch directory: benches/auto/run.sh [NTST] (default 160: fewer intervals fail at the contact). Prints AUTO's Hopf point, fold and timings.
set -e
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here/flange.f90" "$here/c.flange" "$here/flange.auto" "$work/"
cd "$work"
if [ -n "$1" ]; then sed -i "s/NTST = 160/NTST = $1/" c.flange; fi
auto-07p flange.auto 2>&1 | grep -E '^AUTO|rror'
