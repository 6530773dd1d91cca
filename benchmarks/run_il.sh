#!/usr/bin/env bash
# Imitation learning on this CPU, end to end, offline: collect synthetic demonstrations of
# stack, train LeRobot's ACT for a bounded number of steps, evaluate it with lerobot-eval in our
# env, and write benchmarks/results/il_result.md. Usage:
#   bash benchmarks/run_il.sh [EPISODES=20] [STEPS=300] [EVAL_EPISODES=5] [EVAL_STEPS=450]
# Reuses an existing dataset at $ROOT (default outputs/il/stack) if one is there.
set -euo pipefail
cd "$(dirname "$0")/.."
EPISODES=${1:-20}
STEPS=${2:-300}
EVAL_EPISODES=${3:-5}
EVAL_STEPS=${4:-450}
ROOT=${ROOT:-outputs/il/stack}
OUT=${OUT:-outputs/il/act}
export MUJOCO_GL=egl HF_HUB_OFFLINE=1 HF_DATASETS_OFFLINE=1
start=$(date +%s)
collected="reused from $ROOT"
if [ ! -f "$ROOT/meta/info.json" ]; then
    collected="collected"
    uv run collect --task stack --source synthetic --episodes "$EPISODES" --root "$ROOT" \
        --view none --quiet
fi
t_collect=$(( $(date +%s) - start ))
rm -rf "$OUT"
uv run lerobot-train --dataset.repo_id=local/oat_stack_ur5e_2f85 --dataset.root="$ROOT" \
    --dataset.video_backend=pyav --policy.type=act --policy.device=cpu \
    --policy.pretrained_backbone_weights=null --policy.push_to_hub=false \
    --policy.chunk_size=20 --policy.n_action_steps=20 --steps="$STEPS" --batch_size=8 \
    --num_workers=1 --save_freq="$STEPS" --log_freq=50 --wandb.enable=false \
    --output_dir="$OUT" > "$OUT.train.log" 2>&1
t_train=$(( $(date +%s) - start - t_collect ))
rm -rf "$OUT.eval"
uv run lerobot-eval --policy.path="$OUT/checkpoints/last/pretrained_model" --policy.device=cpu \
    --env.discover_packages_path=gym_oat --env.type=oat --env.task=Stack-v0 \
    --env.episode_length="$EVAL_STEPS" --eval.n_episodes="$EVAL_EPISODES" --eval.batch_size=1 --output_dir="$OUT.eval" \
    > "$OUT.eval.log" 2>&1
t_eval=$(( $(date +%s) - start - t_collect - t_train ))
pc=$(uv run python -c "import json,sys; print(json.load(open('$OUT.eval/eval_info.json'))['overall']['pc_success'])")
episodes=$(uv run python -c "import json; print(json.load(open('$ROOT/meta/info.json'))['total_episodes'])")
loss=$(grep -o "loss:[0-9.]*" "$OUT.train.log" | tail -1 | cut -d: -f2)
mkdir -p benchmarks/results
cat > benchmarks/results/il_result.md <<MD
### Imitation learning on this CPU (ACT, LeRobot)

\`bash benchmarks/run_il.sh $EPISODES $STEPS $EVAL_EPISODES $EVAL_STEPS\` on $(date +%Y-%m-%d), $(nproc) cores, no GPU:
$episodes synthetic-operator demonstrations of stack ($collected, ${t_collect} s), ACT trained
$STEPS steps at batch 8 from scratch (no pretrained backbone, ${t_train} s, final loss
${loss:-n/a}), evaluated with \`lerobot-eval\` in \`gym_oat/Stack-v0\` over $EVAL_EPISODES
episodes of at most $EVAL_STEPS steps (${t_eval} s): **success ${pc} %**.

This is a bounded CPU run, far from ACT's usual 80k-100k steps on a GPU; it shows that the
data feed works end to end, not what the data can teach.
MD
cat benchmarks/results/il_result.md
