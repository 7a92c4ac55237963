#!/usr/bin/env bash
# Batch speed-up: `mmm batch convert` with 2 jobs vs 1 on a batch of many files.
#
#   cargo build --release && benches/batch/bench.sh [../shared/corpus]
#
# Two batches, each timed with hyperfine (apt-get install hyperfine):
#   corpus: every file of the shared corpus to CSV (mixed formats and sizes, broken files included);
#   kitml:  200 copies of the KIT legacy motion to joint-position CSV (forward kinematics per frame).
set -euo pipefail
cd "$(dirname "$0")/../.."
corpus=${1:-../shared/corpus}
mmm=${MMM:-target/release/mmm}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

mkdir -p "$work/kitml"
for i in $(seq -w 1 200); do
  cp "$corpus/mmm/legacy_kitml/00001_mmm.xml" "$work/kitml/motion_$i.xml"
done

uptime
for batch in corpus kitml; do
  case $batch in
    corpus) inputs=$corpus; options="--format csv" ;;
    kitml) inputs=$work/kitml; options="--format csv --csv joint-positions" ;;
  esac
  hyperfine --warmup 1 --runs "${RUNS:-5}" -i \
    --prepare "rm -rf $work/out" \
    --export-markdown "$work/$batch.md" \
    -n "$batch, 1 job" "$mmm batch convert $inputs -o $work/out $options -q -j 1" \
    -n "$batch, 2 jobs" "$mmm batch convert $inputs -o $work/out $options -q -j 2"
  cat "$work/$batch.md"
done
uptime
