#!/usr/bin/env bash
# regress.sh: proves that the outputs of every shipped study are unchanged between a base
# commit and the current working tree.
#
# It builds `ridelab` twice (release, feature `lmi`): once from BASE_COMMIT, checked out
# with `git worktree add --detach` into a temporary directory (removed at exit, also on
# failure) and built with CARGO_TARGET_DIR=<repo>/target/regress-base (kept, so a second
# call rebuilds incrementally), and once from the working tree (normal target dir). Both
# binaries are copied to OUT_DIR/bin, so a build by someone else during the runs cannot
# swap them. Then it runs every studies/**/*.toml with the command(s) that read it, with
# both binaries, from the repo root, and compares the outputs.
#
# Usage:
#   scripts/regress.sh [--only PATTERN] [--skip-slow] BASE_COMMIT [OUT_DIR]
#   scripts/regress.sh --compare-only [--only PATTERN] [BASE_COMMIT] [OUT_DIR]
#     OUT_DIR        default target/regress
#     --only PATTERN run only studies whose path contains PATTERN (or matches it as a glob,
#                    if it has * ? or [), e.g. --only model-comparison/quarter
#     --skip-slow    skip the long runs (most of the run time, not of the builds): `train nn`,
#                    `tune pid`, the half car's `ts synthesize` (H-infinity LMIs with a
#                    gamma bisection, ~45 s), and any run, compare or sweep whose scenario
#                    uses the MPC controller (a QP per sample)
#     --compare-only no build, no runs: compare what OUT_DIR already holds (plan.tsv,
#                    logs/, base/, new/ from an earlier call)
#   Exit status: 0 only if every (study, command) is the same; 1 if anything differs or
#   fails on one side; 2 for a usage or setup error.
#
# Which command reads a file is decided by its content (tomllib, scripts/regress_diff.py):
#   [[config]] -> compare; [optimize] + [[parameter]] -> optimize; runs + scenario ->
#   montecarlo; [[parameter]] -> sweep; [damper] + [test] -> characterize;
#   [[inputs]] + [[outputs]] (a FIS) -> fis surface (needs exactly two inputs);
#   [model] + [[tests]] (a T-S study) -> ts build, ts validate, and ts synthesize if it
#   has [synthesis]; [[case]] + [network] + [training] -> train nn; [[case]] + [pid] +
#   [tuning] -> tune pid; [vehicle] + [road] + [simulation] (a scenario) -> run,
#   linear --json (stdout saved as linear.json), freq, and design lqr --json (saved as
#   design-lqr.json) if it has [design.lqr]. Anything else is printed as skipped with
#   the reason. Scenarios that other studies include are run on their own as well.
#
# Layout: OUT_DIR/{base,new}/<study path with / as __>/<command>/ hold the outputs
# (`--force`, so reruns replace them); OUT_DIR/logs/{base,new}/<study>/<command>.{rc,
# stdout,stderr,time} the exit status, streams and wall time (ms) of each run.
#
# Compared: every output file byte for byte, and stdout (with the output path replaced),
# except what docs/outputs.md "Determinism" says is not deterministic:
#   * in every JSON file the values of wall_time_s, real_time_factor (metrics.json run.*),
#     mean_solve_time_s, max_solve_time_s (metrics.json controller.*, the MPC) and
#     solve_time (controller.json of ts synthesize): they are wall-clock timings;
#   * in report.html the "generated" timestamp and the "wall time", "real-time factor",
#     "timing" rows, the seconds of the "solve" row (ts synthesize) and the "simulated in
#     X ms (real-time factor Y)" part of compare's per-configuration lines. A report.html
#     that still differs is listed as "differs (report only)", apart from data files;
#   * the hidden marker files .ridelab-output* (newer binaries add one to every output);
#   * stderr (progress and timing lines): only the exit status, and for a failed run its
#     first stderr line, are compared. Both sides failing with the same first line is
#     "same (both fail)"; failing on one side only is a difference.
set -euo pipefail

SELF=$(realpath "${BASH_SOURCE[0]}")
SCRIPTS=$(dirname "$SELF")

die() {
    echo "regress.sh: $*" >&2
    exit 2
}

usage() {
    sed -n '2,/^set -euo/p' "$SELF" | sed '$d' | sed 's/^# \{0,1\}//'
}

# One run: --run-one SIDE KEY COMMAND STUDY. Needs OUT_DIR and BIN_BASE / BIN_NEW in the
# environment. Always exits 0; the run's exit status goes to logs/.../COMMAND.rc.
run_one() {
    local side=$1 key=$2 cmd=$3 study=$4
    local bin out logs stdout_to
    case $side in
        base) bin=$BIN_BASE ;;
        new) bin=$BIN_NEW ;;
        *) die "--run-one: bad side $side" ;;
    esac
    out="$OUT_DIR/$side/$key/$cmd"
    logs="$OUT_DIR/logs/$side/$key"
    mkdir -p "$logs"
    rm -f "$logs/$cmd".{rc,stdout,stderr,time}
    stdout_to="$logs/$cmd.stdout"
    local -a args
    case $cmd in
        run | freq | compare | sweep | characterize | optimize | montecarlo) args=("$cmd" "$study" --out "$out" --force) ;;
        fis-surface) args=(fis surface "$study" --out "$out" --force) ;;
        ts-build) args=(ts build "$study" --out "$out" --force) ;;
        ts-validate) args=(ts validate "$study" --out "$out" --force) ;;
        ts-synthesize) args=(ts synthesize "$study" --out "$out" --force) ;;
        train-nn) args=(train nn "$study" --out "$out" --force) ;;
        tune-pid) args=(tune pid "$study" --out "$out" --force) ;;
        linear | design-lqr)
            if [[ $cmd == linear ]]; then args=(linear "$study" --json); else args=(design lqr "$study" --json); fi
            rm -rf "$out"
            mkdir -p "$out"
            stdout_to="$out/$cmd.json"
            ;;
        *) die "--run-one: unknown command $cmd" ;;
    esac
    local start end rc=0
    start=$(date +%s%N)
    "$bin" "${args[@]}" >"$stdout_to" 2>"$logs/$cmd.stderr" </dev/null || rc=$?
    end=$(date +%s%N)
    echo $(((end - start) / 1000000)) >"$logs/$cmd.time"
    echo "$rc" >"$logs/$cmd.rc"
    printf '  %-4s %-55s %-14s exit %d, %d ms\n' "$side" "$study" "$cmd" "$rc" $(((end - start) / 1000000))
}

if [[ ${1-} == --run-one ]]; then
    shift
    [[ $# -eq 4 ]] || die "--run-one needs SIDE KEY COMMAND STUDY"
    run_one "$@"
    exit 0
fi

# ---------------------------------------------------------------- arguments
ONLY=""
SKIP_SLOW=0
COMPARE_ONLY=0
POS=()
while [[ $# -gt 0 ]]; do
    case $1 in
        --only)
            [[ $# -ge 2 ]] || die "--only needs a PATTERN"
            ONLY=$2
            shift 2
            ;;
        --only=*)
            ONLY=${1#--only=}
            shift
            ;;
        --skip-slow)
            SKIP_SLOW=1
            shift
            ;;
        --compare-only)
            COMPARE_ONLY=1
            shift
            ;;
        -h | --help)
            usage
            exit 0
            ;;
        --)
            shift
            POS+=("$@")
            break
            ;;
        -*) die "unknown option $1 (see --help)" ;;
        *)
            POS+=("$1")
            shift
            ;;
    esac
done

CALLER_PWD=$PWD
ROOT=$(git -C "$SCRIPTS" rev-parse --show-toplevel)
cd "$ROOT"

BASE=""
OUT_ARG=$ROOT/target/regress
if [[ $COMPARE_ONLY -eq 1 ]]; then
    # [BASE_COMMIT] [OUT_DIR]; a single argument that is an earlier OUT_DIR is OUT_DIR.
    if [[ ${#POS[@]} -eq 1 && -f $(cd "$CALLER_PWD" && realpath -m "${POS[0]}")/plan.tsv ]]; then
        OUT_ARG=${POS[0]}
    elif [[ ${#POS[@]} -ge 1 ]]; then
        BASE=${POS[0]}
        [[ ${#POS[@]} -ge 2 ]] && OUT_ARG=${POS[1]}
    fi
    [[ ${#POS[@]} -le 2 ]] || die "too many arguments (see --help)"
else
    [[ ${#POS[@]} -ge 1 && ${#POS[@]} -le 2 ]] || {
        usage >&2
        exit 2
    }
    BASE=${POS[0]}
    [[ ${#POS[@]} -eq 2 ]] && OUT_ARG=${POS[1]}
fi
OUT_DIR=$(cd "$CALLER_PWD" && realpath -m "$OUT_ARG") # relative to the caller's directory
export OUT_DIR
case "$ROOT/" in
    "$OUT_DIR"/*) die "OUT_DIR $OUT_DIR contains the repository" ;;
esac

command -v python3 >/dev/null || die "python3 (3.11 or later, for tomllib) is needed"
python3 -c 'import sys, tomllib; sys.exit(sys.version_info < (3, 11))' 2>/dev/null ||
    die "python3 is older than 3.11 (no tomllib)"

compare_step() {
    local -a only_args=()
    [[ -n $ONLY ]] && only_args=(--only "$ONLY")
    echo
    echo "== compare: $OUT_DIR/base against $OUT_DIR/new"
    [[ -f $OUT_DIR/info.txt ]] && sed 's/^/   /' "$OUT_DIR/info.txt"
    python3 "$SCRIPTS/regress_diff.py" compare "$OUT_DIR" "$OUT_DIR/plan.tsv" "${only_args[@]}"
}

if [[ $COMPARE_ONLY -eq 1 ]]; then
    [[ -f $OUT_DIR/plan.tsv ]] || die "$OUT_DIR/plan.tsv not found: run without --compare-only first"
    if [[ -n $BASE && -f $OUT_DIR/info.txt ]]; then
        sha=$(git rev-parse --verify --quiet "$BASE^{commit}" || true)
        grep -q "^base: ${sha:-none}" "$OUT_DIR/info.txt" ||
            echo "regress.sh: warning: $OUT_DIR was made with another base than $BASE" >&2
    fi
    rc=0
    compare_step || rc=$?
    exit "$rc"
fi

T0=$(date +%s)
BASE_SHA=$(git rev-parse --verify --quiet "$BASE^{commit}") || die "not a commit: $BASE"

# ---------------------------------------------------------------- prerequisites
command -v cargo >/dev/null || die "cargo not found"
if command -v dpkg >/dev/null; then
    missing=()
    for p in libopenblas-dev libgfortran-12-dev; do
        dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
    done
    if [[ ${#missing[@]} -gt 0 ]]; then
        die "the lmi feature needs Debian packages that are not installed: ${missing[*]}
  install them with: sudo apt-get install ${missing[*]}"
    fi
else
    echo "regress.sh: warning: no dpkg; cannot check for libopenblas-dev and libgfortran-12-dev (needed by --features lmi)" >&2
fi

# ---------------------------------------------------------------- plan
mkdir -p "$OUT_DIR/bin" "$OUT_DIR/logs"
plan_args=()
[[ -n $ONLY ]] && plan_args+=(--only "$ONLY")
[[ $SKIP_SLOW -eq 1 ]] && plan_args+=(--skip-slow)
python3 "$SCRIPTS/regress_diff.py" plan "$ROOT" "${plan_args[@]}" >"$OUT_DIR/plan.tsv.tmp"
mv "$OUT_DIR/plan.tsv.tmp" "$OUT_DIR/plan.tsv"
npairs=$(grep -vc '^#skip' "$OUT_DIR/plan.tsv" || true)
[[ $npairs -gt 0 ]] || die "no (study, command) to run${ONLY:+ for --only $ONLY}"
echo "== plan: $npairs (study, command) pairs, $(grep -c '^#skip' "$OUT_DIR/plan.tsv" || true) skipped (see $OUT_DIR/plan.tsv)"

# ---------------------------------------------------------------- builds
BUILD=(nice -n 10 cargo build --release -p ridelab-cli --features lmi)
WT_PARENT=""
WT=""
cleanup() {
    if [[ -n $WT ]]; then
        git -C "$ROOT" worktree remove --force "$WT" >/dev/null 2>&1 || true
        WT=""
    fi
    if [[ -n $WT_PARENT ]]; then
        rm -rf "$WT_PARENT"
        WT_PARENT=""
    fi
    git -C "$ROOT" worktree prune 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP

echo "== build base $BASE_SHA (target/regress-base)"
tb=$(date +%s)
WT_PARENT=$(mktemp -d "${TMPDIR:-/tmp}/ridelab-regress.XXXXXX")
WT="$WT_PARENT/base"
git worktree add --quiet --detach "$WT" "$BASE_SHA"
(cd "$WT" && CARGO_TARGET_DIR="$ROOT/target/regress-base" "${BUILD[@]}") ||
    die "the build of the base commit failed"
cp "$ROOT/target/regress-base/release/ridelab" "$OUT_DIR/bin/ridelab-base"
cleanup
echo "   $(($(date +%s) - tb)) s"

echo "== build the working tree (target/release)"
tb=$(date +%s)
NEW_DESC="working tree at $(git rev-parse --short HEAD)"
changes=$(git diff --shortstat HEAD 2>/dev/null || true)
changes=${changes# }
untracked=$(git ls-files --others --exclude-standard | wc -l)
[[ -n $changes ]] && NEW_DESC+=" with uncommitted changes ($changes, $untracked untracked files)"
(cd "$ROOT" && "${BUILD[@]}") ||
    die "the build of the working tree failed (if someone is editing, retry in a few minutes)"
cp "$ROOT/target/release/ridelab" "$OUT_DIR/bin/ridelab-new"
echo "   $(($(date +%s) - tb)) s"

export BIN_BASE="$OUT_DIR/bin/ridelab-base" BIN_NEW="$OUT_DIR/bin/ridelab-new"
{
    echo "base: $BASE_SHA ($(git log -1 --format='%h %s' "$BASE_SHA"))"
    echo "new:  $NEW_DESC"
    echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)${ONLY:+, --only $ONLY}$([[ $SKIP_SLOW -eq 1 ]] && echo ', --skip-slow')"
} >"$OUT_DIR/info.txt"

# ---------------------------------------------------------------- runs
# Slow commands first, so that the two job slots finish at about the same time.
jobs_for() {
    local side=$1
    awk -F'\t' -v side="$side" '$1 != "#skip" { print $4 "\t" side "\t" $1 "\t" $3 "\t" $2 }' "$OUT_DIR/plan.tsv" |
        sort -t$'\t' -k1,1nr -s | cut -f2- | tr '\t\n' '\0\0'
}
for side in base new; do
    echo "== runs with the $side binary (2 jobs)"
    ts=$(date +%s)
    jobs_for "$side" | xargs -0 -n 4 -P 2 "$SELF" --run-one
    echo "   $side: $(($(date +%s) - ts)) s"
done

rc=0
compare_step || rc=$?
echo "total time $(($(date +%s) - T0)) s"
exit "$rc"
