#!/usr/bin/env bash
# Shows that a refactoring changed no output: builds REV (default: main's merge base) and the
# working tree in release, runs the main jobs, `bench` and `bench-perception` with both, and
# diffs every report, table and summary with the wall-clock fields masked (tools/normalize.py).
#
#   tools/same-output.sh [REV]        # exit 0: byte-identical apart from wall-clock fields
set -euo pipefail
cd "$(dirname "$0")/.."
rev=${1:-$(git merge-base HEAD main 2>/dev/null || git rev-parse HEAD)}
work=$(mktemp -d)
trap 'git worktree remove --force "$work/base" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT

git worktree add --detach "$work/base" "$rev" >/dev/null
# One target dir for both builds: the dependencies are shared, only cylrun rebuilds.
export CARGO_TARGET_DIR="$PWD/target/same-output"
(cd "$work/base" && cargo build --release --quiet) && cp "$CARGO_TARGET_DIR/release/cylrun" "$work/cylrun-base"
cargo build --release --quiet && cp "$CARGO_TARGET_DIR/release/cylrun" "$work/cylrun-new"

# Both binaries write to the same relative folder (reports name their image paths), one after
# the other; each run's files are then moved aside.
run() { # $1: binary, $2: where its outputs go
    local bin=$1 out=target/same-output/out
    rm -rf "$out" && mkdir -p "$out"
    for spec in astm_bottom astm_bottom_a2 astm_bottom_given; do
        "$bin" "specs/$spec.yaml" --out "$out/$spec" >"$out/$spec.stdout" 2>&1 || true
    done
    "$bin" solve specs/astm_bottom_given.yaml --json >"$out/solve.json" 2>/dev/null || true
    "$bin" bench specs/bench_paper.yaml --out "$out/bench" >"$out/bench.stdout" 2>&1 || true
    "$bin" bench-perception --n 70 --out "$out/bench_perception" >"$out/bench_perception.stdout" 2>&1 || true
    mv "$out" "$2"
}
run "$work/cylrun-base" "$work/base-out"
run "$work/cylrun-new" "$work/new-out"
python3 tools/normalize.py "$work/base-out" "$work/base-norm"
python3 tools/normalize.py "$work/new-out" "$work/new-norm"
if diff -r "$work/base-norm" "$work/new-norm"; then
    echo "same output: $(find "$work/new-norm" -type f | wc -l) files identical to $rev apart from wall-clock fields"
else
    echo "outputs differ from $rev (above)"
    exit 1
fi
