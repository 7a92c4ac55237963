#!/usr/bin/env bash
# Our retargeter and PyPI mink (differential IK, as GMR drives it) side by side on the G1 MJCF, on
# the same targets, scored by one evaluator (benches/peers/mink_g1.py). Both on one core.
#
#   benches/peers/mink_g1.sh [MOTION.xml|CAPTURE ...]    (default: the walk of ../shared/corpus)
#   RETARGET_ARGS='--smooth' benches/peers/mink_g1.sh   (extra options of our retarget)
#
# Needs a release build (`cargo build --release`), ../shared beside the repo, and installs mink,
# mujoco and numpy into .ci/venv on first use.
set -euo pipefail
cd "$(dirname "$0")/../.."

venv=.ci/venv
[ -x $venv/bin/python ] || python3 -m venv $venv
$venv/bin/python -c "import mink, mujoco" 2>/dev/null \
  || $venv/bin/python -m pip install --quiet --disable-pip-version-check mink==1.3.0 mujoco numpy

mmm=target/release/mmm
[ -x $mmm ] || cargo build --release --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# MuJoCo cannot compile a model whose meshes are missing; the oracle tool writes a mesh-free copy.
$venv/bin/python ../shared/tools/mjcf_fk_oracle.py robots/models/g1_mjcf/g1.xml --strip-only "$work/g1.xml" >/dev/null 2>&1

motions=("$@")
[ ${#motions[@]} -gt 0 ] || motions=(../shared/corpus/mmm/legacy_kitml/00001_mmm.xml)
printf '%-24s %9s %9s %12s %12s %12s %12s %7s %7s\n' motion "ours f/s" "mink f/s" \
  "ours TCP mm" "mink TCP mm" "ours skate" "mink skate" "ours lv" "mink lv"
for motion in "${motions[@]}"; do
  name=$(basename "$motion"); name=${name%.*}
  if [ "${motion##*.}" != xml ]; then  # a capture or BVH: fitted first, as mmm retarget does
    $mmm convert "$motion" -o "$work/$name.xml" >/dev/null 2>&1 || [ $? = 3 ]
    motion=$work/$name.xml
  fi
  for run in 1 2 3 4 5; do  # our frames/s: the median of 5 runs (one run's figure is noisy)
    taskset -c 0 $mmm retarget "$motion" --robot g1_mjcf -o "$work/$name.robot.xml" \
      --report "$work/$name.report.$run.json" ${RETARGET_ARGS:-} >/dev/null 2>&1 || [ $? = 3 ]
  done
  $mmm convert "$motion" -o "$work/$name.human_angles.csv" --csv angles >/dev/null 2>&1 || [ $? = 3 ]
  $mmm convert "$motion" -o "$work/$name.human_joints.csv" --csv joint-positions >/dev/null 2>&1 || [ $? = 3 ]
  $mmm convert "$work/$name.robot.xml" -o "$work/$name.robot.csv" --csv angles >/dev/null
  taskset -c 0 $venv/bin/python benches/peers/mink_g1.py "$work/g1.xml" "$work/$name.human_angles.csv" \
    "$work/$name.human_joints.csv" "$work/$name.robot.csv" "$work/$name.peer.json" >/dev/null
  $venv/bin/python - "$work/$name" "$work/$name.peer.json" "$name" <<'EOF'
import json, statistics, sys
stem, peer, name = sys.argv[1], json.load(open(sys.argv[2])), sys.argv[3]
fps = statistics.median(json.load(open(f"{stem}.report.{run}.json"))["frames_per_second"] for run in range(1, 6))
o, m = peer["ours"], peer["mink"]
print(f"{name:<24} {fps:9.0f} {m['frames_per_second']:9.0f} "
      f"{o['tcp_error_mm_mean']:5.1f} ({o['tcp_error_mm_p95']:4.1f}) {m['tcp_error_mm_mean']:5.1f} ({m['tcp_error_mm_p95']:4.1f}) "
      f"{o['foot_skate_mm_per_s']:12.1f} {m['foot_skate_mm_per_s']:12.1f} {o['limit_violations']:7d} {m['limit_violations']:7d}")
EOF
done
