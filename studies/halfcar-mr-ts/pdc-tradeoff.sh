#!/usr/bin/env bash
# Study 000's comfort-travel trade-off: H-infinity PDC designs over the travel weight
# (the comfort weights on body heave and pitch acceleration stay 1), run with the passive
# family (passive-family.toml) on model.toml's bump and sine. Writes OUT/tradeoff.csv:
# one row per (test, design): r.m.s. body heave acceleration (m/s^2), the mean of the
# front and rear r.m.s. travel (m), gamma for the PDC designs.
# Run from the repository root: studies/halfcar-mr-ts/pdc-tradeoff.sh OUT [RIDELAB]
set -euo pipefail
out=${1:?usage: pdc-tradeoff.sh OUT [RIDELAB]}
ridelab=${2:-ridelab}
here=studies/halfcar-mr-ts
mkdir -p "$out"
"$ridelab" compare "$here/passive-family.toml" --out "$out/passive-family" --force
for w in 1 10 100 1000 10000 100000; do
  "$ridelab" ts synthesize "$here/model.toml" --out "$out/pdc-travel-$w" --force \
    --set "synthesis.performance[2].weight=$w" --set "synthesis.performance[3].weight=$w"
done
# Columns by name, so that added metrics do not shift them.
col() { head -1 "$1" | tr ',' '\n' | grep -nx "$2" | cut -d: -f1; }
csv="$out/tradeoff.csv"
echo "test,design,travel_weight,gamma,body.heave_acc.rms,mean_travel.rms" > "$csv"
cmp="$out/passive-family/comparison.csv"
a=$(col "$cmp" body.heave_acc.rms); f=$(col "$cmp" front.travel.rms); r=$(col "$cmp" rear.travel.rms)
tail -n +2 "$cmp" | awk -F, -v a="$a" -v f="$f" -v r="$r" '{
  split($1, p, "-"); printf "%s,passive %s,,,%s,%.17g\n", p[1], p[2], $a, ($f + $r) / 2 }' >> "$csv"
for w in 1 10 100 1000 10000 100000; do
  d="$out/pdc-travel-$w"
  g=$(grep -m1 '"gamma"' "$d/controller.json" | tr -dc '0-9.e+-')
  cl="$d/closed_loop.csv"
  a=$(col "$cl" rms.body.heave_acc); f=$(col "$cl" rms.front.travel); r=$(col "$cl" rms.rear.travel)
  awk -F, -v a="$a" -v f="$f" -v r="$r" -v w="$w" -v g="$g" \
    '$2 == "pdc" && $3 == "nonlinear" { printf "%s,pdc w=%s,%s,%s,%s,%.17g\n", $1, w, w, g, $a, ($f + $r) / 2 }' \
    "$cl" >> "$csv"
done
echo "wrote $csv"
