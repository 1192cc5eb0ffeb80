#!/usr/bin/env bash
# Trains the bundled model (and the learned baseline and the ablations) on this machine, from scratch:
#   data engine -> stage 1 (shape prior) -> stage 2 (AISPO tiny) -> baseline U-Net -> ablations.
# Every step resumes where it stopped (the engine skips finished frames, training continues from its last
# checkpoint), so the script can be killed and started again at any time:
#   nohup scripts/train_bundled.sh > runs/bundled.log 2>&1 &
set -euo pipefail
cd "$(dirname "$0")/.."
AISPO=${AISPO:-.venv/bin/aispo}
DATA=${DATA:-data/varied}  # the engine's "varied" recipe at 240x320 (its defaults)
RUNS=${RUNS:-runs}
N_TRAIN=${N_TRAIN:-20000}
N_VAL=${N_VAL:-200}
N_TEST=${N_TEST:-200}
PRIOR_EPOCHS=${PRIOR_EPOCHS:-4}
EPOCHS=${EPOCHS:-4}
MAX_VAL=${MAX_VAL:-100}  # validation frames per epoch
ABLATIONS=${ABLATIONS:-"ablation-no-rgb ablation-no-shape-prior ablation-depth-only"}
mkdir -p "$RUNS"

synth() {  # synth <split> <n> <seed>: a split that already holds n complete frames is left as it is (the
           # engine refuses to resume a split made with other settings, e.g. by an older calibration)
    local have
    have=$( (find "$DATA/$1" -name '*_frame.json' 2>/dev/null || true) | wc -l)
    if [ "$have" -ge "$2" ]; then echo "== $DATA/$1: $have frames"; return; fi
    $AISPO synth --out "$DATA" --split "$1" --n "$2" --seed "$3" --workers 2 --no-progress
}

# seeds differ per split; the engine's test split uses shape parameters that never occur in train.
# SKIP_SYNTH=1 trains on the frames already there (a session that renders part of N_TRAIN, then trains).
synth val "$N_VAL" 2
synth test "$N_TEST" 3
[ "${SKIP_SYNTH:-0}" = 1 ] || synth train "$N_TRAIN" 1

train() {  # train <stage-command> <run> <args...>: start, or resume, or skip when finished
    local command=$1 run=$2; shift 2
    if [ -f "$run/model/config.json" ]; then echo "== $run: done"; return; fi
    local resume=""; [ -f "$run/config.yaml" ] && resume="--resume"
    echo "== $command -> $run $resume"
    $AISPO "$command" --data "synthetic:$DATA" --out "$run" --max-val-frames "$MAX_VAL" $resume "$@"
}

# Stage 1 in float32: the aligned loss leaves the output's scale free, and a prior trained under bf16 autocast
# came out nearly flat with variations in the rounding (val loss 0.81 evaluated in bf16, 1.25 in float32).
train train-prior "$RUNS/tiny-prior" --config tiny --epochs "$PRIOR_EPOCHS" --amp off
train train "$RUNS/tiny-aispo" --config tiny --prior "$RUNS/tiny-prior" --epochs "$EPOCHS"
train train "$RUNS/baseline-unet" --config baseline-unet --epochs "$EPOCHS"
for ablation in $ABLATIONS; do
    train train "$RUNS/$ablation" --config "$ablation" --prior "$RUNS/tiny-prior" --epochs "$EPOCHS"
done
echo "== all runs finished; export with: .venv/bin/python benchmarks/export_bundled.py"
