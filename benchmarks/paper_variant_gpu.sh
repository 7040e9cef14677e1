#!/bin/bash
# Issue 15 item 5: the paper's own network (`--variant paper`, PaperNet) at S = 192 on the `paper`
# dataset preset (984 expert episodes), trained and timed on one GPU, then Tables I and II.
#
# usage: bash benchmarks/paper_variant_gpu.sh OUT
#   env: EPOCHS (default 10), DEVICE (default cuda: Tables I and II; training itself runs on CUDA
#        whenever torch sees a GPU), PRESET (default paper; `tiny` for a CPU check of the script
#        itself), PY (default .venv/bin/python where it exists, else python), WORKERS (default: all cores)
# writes OUT/data (the dataset, made on the CPU), OUT/train (metrics.csv, last.pt, best.pt: the
# epoch of best paper-rollout success on the first 46 val episodes), OUT/table_i.md (Table I on
# the 92 val episodes: loss, action accuracy, paper-rollout success), OUT/table_ii.md and .json
# (Table II: A*, the shipped fast variant in torch and onnxruntime on the CPU, the paper variant on
# DEVICE, the paper's rollout `--tries 1 --backtrack 0`, 100 queries) and OUT/times.txt (the
# wall seconds of each step). An interrupted run resumes: the dataset's shards and the training's
# last.pt are kept.
set -euo pipefail
O=${1:?usage: bash benchmarks/paper_variant_gpu.sh OUT}
EPOCHS=${EPOCHS:-10}
DEVICE=${DEVICE:-cuda}
PRESET=${PRESET:-paper}
if [ -x .venv/bin/python ]; then PY=${PY:-.venv/bin/python}; else PY=${PY:-python}; fi  # the README's venv when run from the root
WORKERS=${WORKERS:-$(nproc)}
mkdir -p "$O"
echo "# run of $(date -u +%FT%TZ): PRESET=$PRESET EPOCHS=$EPOCHS DEVICE=$DEVICE" >> "$O/times.txt"
if [ "$DEVICE" = cuda ]; then
  $PY -c "import sys, torch; sys.exit(0 if torch.cuda.is_available() else 'DEVICE=cuda but torch sees no GPU')"
fi
step() {  # step NAME COMMAND...: run it, append its wall time to OUT/times.txt
  local name=$1 t0
  shift
  t0=$(date +%s)
  "$@"
  echo "$name $(($(date +%s) - t0)) s" >> "$O/times.txt"
}
step data $PY -m navlearn.cli.main data global --preset "$PRESET" --out "$O/data" --workers "$WORKERS"
step train $PY -m navlearn.cli.main train global --data "$O/data" --out "$O/train" --variant paper \
  --epochs "$EPOCHS" --batch-size 64 --lr 1e-3 --cosine --rollout-episodes 46 --seed 0
into() {  # into FILE COMMAND...: run it with its output in FILE
  local file=$1
  shift
  "$@" > "$file"
}
step table_i into "$O/table_i.md" $PY benchmarks/neural_table_i.py "$O/train/best.pt" "$O/data" \
  --rollout-episodes 92 --device "$DEVICE"
step table_ii into "$O/table_ii.md" $PY benchmarks/bench_neural.py --paper-model "$O/train/best.pt" \
  --paper-device "$DEVICE" --tries 1 --backtrack 0 --json "$O/table_ii.json"
cat "$O/table_i.md" "$O/table_ii.md" "$O/times.txt"
