#!/usr/bin/env bash
# fuzz/run.sh: builds the fuzz targets with libFuzzer (libfuzzer-sys) on the installed
# stable toolchain and runs each for SECONDS (default 60), from a seed corpus made of the
# shipped studies (fuzz/seeds.sh). Exit status non-zero on the first crash, leak of a
# timeout or out-of-memory; the offending input is left in fuzz/artifacts/<target>/.
#
# Coverage comes from rustc's SanitizerCoverage pass (-C passes=sancov-module with
# libFuzzer's inline 8-bit counters, PC table and comparison tracing), the flags
# cargo-fuzz passes, minus -Zsanitizer: the library forbids unsafe code, so AddressSanitizer
# would find nothing that a panic does not show, and stable rustc has no -Z flags.
# RUSTFLAGS reach only the target crates because --target is explicit (build scripts and
# proc macros are built without them).
#
# Usage: fuzz/run.sh [SECONDS] [TARGET...]   (targets: scenario fis csv_road)
#   e.g. fuzz/run.sh 60                    the CI run
#        fuzz/run.sh 3600 scenario         a long local run
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-60}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(scenario fis csv_road); fi
triple=$(rustc -vV | sed -n 's/^host: //p')
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
export CARGO_TARGET_DIR="$PWD/target"
cargo build --release --locked --target "$triple" --bins
bin="$CARGO_TARGET_DIR/$triple/release"
./seeds.sh corpus
status=0
for t in "${targets[@]}"; do
  mkdir -p "artifacts/$t" "corpus/$t"
  echo "== fuzz $t for ${seconds} s"
  # -timeout: one input taking 30 s is a hang (the scenario target cuts runs to 50 ms;
  # an accepted input at the size limits, such as a road of 16 million grid points,
  # takes about 3 s in release and over 10 s in this instrumented build);
  # -rss_limit_mb: growing past 2 GiB is an allocation the input should have been
  # refused for.
  if ! "$bin/$t" "corpus/$t" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 \
      -artifact_prefix="artifacts/$t/" -print_final_stats=1 2> "artifacts/$t.log"; then
    echo "fuzz $t: FAILED; the input is in fuzz/artifacts/$t/, the log in fuzz/artifacts/$t.log"
    tail -40 "artifacts/$t.log"
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "artifacts/$t.log" | sed "s/^/  $t /" || true
done
exit $status
