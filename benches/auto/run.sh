#!/bin/sh
# AUTO-07p (Debian package auto-07p, with gfortran) on the flanged worn-profile wheelset, in a
# scratch directory, side by side with hopf-wheelset on the same model in the same run:
#   benches/auto/run.sh [NTST]     (default 160: fewer intervals fail at the contact)
# Prints AUTO's Hopf point, fold and timings, then the same from
# `hopf-wheelset critical-speeds --params params/flange_worn.yaml` (built by
# `cargo build --release`), with each one's wall time.
set -e
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here/flange.f90" "$here/c.flange" "$here/flange.auto" "$work/"
cd "$work"
if [ -n "$1" ]; then sed -i "s/NTST = 160/NTST = $1/" c.flange; fi
now() { date +%s.%N; }
t0=$(now)
auto-07p flange.auto 2>&1 | grep -E '^AUTO|rror' || true
t1=$(now)
echo "AUTO-07p wall time: $(echo "$t1 - $t0" | bc) s (NTST = ${1:-160}, compile included)"
bin="$root/target/release/hopf-wheelset"
if [ -x "$bin" ]; then
  t0=$(now)
  "$bin" critical-speeds --params "$root/params/flange_worn.yaml"
  t1=$(now)
  echo "hopf-wheelset critical-speeds wall time: $(echo "$t1 - $t0" | bc) s"
else
  echo "no $bin: cargo build --release first for the side-by-side" >&2
fi
