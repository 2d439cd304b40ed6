#!/usr/bin/env bash
# Trains the shipped sub-task-2 policy of one robot (what `herd reach follow` runs by
# default): PPO on arc trajectories, continued from the shipped sub-task-1 policy of
# seed 0 (the paper's experience copy), then copied into tasks/reach/policies/.
# Usage: scripts/train_follow_policy.sh ROBOT MINUTES [STEPS]
# Arcs are drawn over 50-step episodes (twice the speed of the 100-step default),
# which brings them to the speed of the mapped Vicon wrist (1.2-1.5 cm per step).
set -euo pipefail
cd "$(dirname "$0")/.."
ROBOT=$1
MINUTES=$2
STEPS=${3:-1000000}
export OMP_NUM_THREADS=1
OUT=runs/reach/ship/${ROBOT}_arc_seed0
.venv/bin/herd reach train --robot "$ROBOT" --algo ppo --seed 0 --steps "$STEPS" --task arc --episode-steps 50 \
  --init-policy "tasks/reach/policies/${ROBOT}_ppo_seed0.safetensors" \
  --action-mode velocity --target-offset --n-steps 256 --minibatches 8 --ent-coef 0 --log-std-init -1 \
  --gamma 0.9 --target-kl 0.03 --lr 1e-4 --lr-schedule linear --reward-floor -20 \
  --max-minutes "$MINUTES" --out "$OUT" --no-progress --json
cp "$OUT/policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_arc_seed0.safetensors"
