#!/bin/bash
# The neural planner's VALIDATION set (model selection and tuning only; neural_eval.sh is the
# test set), each in three rollouts (backtrack 8, backtrack 32 = the defaults, the paper's), JSON per run into OUT:
#   valgen_real_*.json, valgen_quick_*.json: 12 generated maps of the `real` / `quick` preset
#     drawn with validation-split map seeds (benchmarks/neural_generated_eval.py --split val), 10 pairs each
#   split_<name>val_*.json: rollout success on the val episodes of each dataset folder given
# usage: OMP_NUM_THREADS=1 bash benchmarks/neural_val.sh MODEL(.onnx|.pt) OUT NAME=DATA [NAME=DATA ...]
# then:  python benchmarks/neural_eval_table.py OUT [OUT2 ...]
set -eu
MODEL=$1; O=$2; shift 2
mkdir -p "$O"
PY=${PY:-python}
for cfg in "bt8:--backtrack 8" "bt32:--backtrack 32" "paper:--tries 1 --backtrack 0"; do
  n=${cfg%%:*}; o=${cfg#*:}
  for p in real quick; do
    # shellcheck disable=SC2086
    $PY benchmarks/neural_generated_eval.py --preset $p --split val --model "$MODEL" $o --json "$O/valgen_${p}_$n.json" > /dev/null
  done
  for nd in "$@"; do
    # shellcheck disable=SC2086
    $PY -m navlearn.cli.main evaluate global --data "${nd#*=}" --split val --model "$MODEL" $o --json > "$O/split_${nd%%=*}val_$n.json"
  done
done
