#!/bin/bash
# The neural planner's evaluation set, each in three rollouts (tries 4 + backtrack 8, the defaults before issue 15 round 2;
# tries 4 + backtrack 32 = the defaults since; the paper's tries 1 + backtrack 0), JSON per run into OUT:
#   real_*.json: the 7 public ROS maps (tests/data/external/ros_maps, evaluation only), 10 pairs each, seed 0
#   gen_*.json: 12 held-out generated maps of the `real` preset (benchmarks/neural_generated_eval.py)
#   open_*.json, obstacle_rich_*.json: 5 generated test maps of each paper family, 20 pairs each
#   split_val_*.json, split_test_*.json: rollout success on a dataset's episodes (DATA)
# usage: OMP_NUM_THREADS=1 bash benchmarks/neural_eval.sh MODEL(.onnx|.pt) DATA OUT [ROS_MAPS_DIR]
# then:  python benchmarks/neural_eval_table.py OUT [OUT2 ...]
set -eu
MODEL=$1; DATA=$2; O=$3; MAPS=${4:-tests/data/external/ros_maps}
mkdir -p "$O"
PY=${PY:-python}
M=$(ls "$MAPS"/*/*.yaml)
for cfg in "bt8:--backtrack 8" "bt32:--backtrack 32" "paper:--tries 1 --backtrack 0"; do
  n=${cfg%%:*}; o=${cfg#*:}
  # shellcheck disable=SC2086
  $PY -m navlearn.cli.main evaluate global --maps $M --pairs 10 --seed 0 --model "$MODEL" $o --json > "$O/real_$n.json"
  # shellcheck disable=SC2086
  $PY benchmarks/neural_generated_eval.py --model "$MODEL" $o --json "$O/gen_$n.json" > /dev/null
  for fam in open obstacle_rich; do
    # shellcheck disable=SC2086
    $PY -m navlearn.cli.main evaluate global --family $fam --n-maps 5 --pairs 20 --seed 0 --model "$MODEL" $o --json > "$O/${fam}_$n.json"
  done
  for sp in val test; do
    # shellcheck disable=SC2086
    $PY -m navlearn.cli.main evaluate global --data "$DATA" --split $sp --model "$MODEL" $o --json > "$O/split_${sp}_$n.json"
  done
done
