#!/usr/bin/env bash
# fuzz/seeds.sh DIR: writes the seed corpus of every target under DIR/<target>/ from what
# ships: every studies/**/*.toml with a [vehicle] (scenario, prefixed with its directory
# so relative files resolve, and once more with a few --set lines), every FIS file (fis),
# and the CSV roads under studies/ and crates/ridelab/tests/fixtures/ plus the hand-made
# edge cases in fuzz/seeds/csv_road/ (csv_road).
set -euo pipefail
cd "$(dirname "$0")"
out=$1
mkdir -p "$out/scenario" "$out/fis" "$out/csv_road"
n=0
while IFS= read -r f; do
  rel=${f#../}
  dir=$(dirname "$rel")
  name=$(echo "$rel" | tr '/' '_')
  if grep -q '^\[\[inputs\]\]' "$f" && grep -q '^\[\[outputs\]\]' "$f"; then
    cp "$f" "$out/fis/$name"
  elif grep -q '^\[vehicle' "$f"; then
    { echo "#%dir $dir"; cat "$f"; } > "$out/scenario/$name"
    { echo "#%dir $dir"; cat "$f"; printf '\n#%%set\nsimulation.duration=0.2\nvehicle.corner_defaults.tire.damping=0\nroad.speed=7\n'; } > "$out/scenario/set_$name"
    n=$((n + 1))
  fi
done < <(find ../studies ../crates/ridelab/tests/fixtures/fuzzy -name '*.toml' | sort)
find ../studies ../crates/ridelab/tests/fixtures -name '*.csv' -size -64k 2>/dev/null | sort | while IFS= read -r f; do
  cp "$f" "$out/csv_road/$(echo "${f#../}" | tr '/' '_')"
done
cp seeds/csv_road/* "$out/csv_road/"
echo "seeds: $n scenarios, $(ls "$out/fis" | wc -l) FIS files, $(ls "$out/csv_road" | wc -l) CSV roads"
