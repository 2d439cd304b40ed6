#!/usr/bin/env bash
# Trains the shipped sub-task-2 policy of one robot (what `herd reach follow` runs by
# default): PPO on arc trajectories, continued from the shipped sub-task-1 policy of
# seed 0 (the paper's experience copy), then copied into tasks/reach/policies/.
# Usage: [SEED=0] scripts/train_follow_policy.sh ROBOT MINUTES [STEPS] (continues the sub-task-1 policy of SEED)
# The committed ones: scripts/train_follow_policy.sh arm5 10 1000000 and ... kinova 12 1000000.
# Arcs are drawn over 50-step episodes (twice the speed of the 100-step default),
# which brings them to the speed of the mapped Vicon wrist (1.2-1.5 cm per step).
# Tried and not shipped (arm5, 1 M steps each, Vicon wrist): minimum-jerk bursts over 60-step
# episodes (--arc-profile minimum_jerk --episode-steps 60): 3.55 cm; the same with the target's
# velocity observed (--target-velocity): 3.84 cm and the obstacle penetrated.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/reach_recipe.sh
ROBOT=$1
MINUTES=$2
STEPS=${3:-1000000}
SEED=${SEED:-0}
OUT=runs/reach/ship/${ROBOT}_arc_seed${SEED}
# The recipe's settings, with a lower learning rate for the continued policy.
.venv/bin/herd reach train --robot "$ROBOT" --seed "$SEED" --steps "$STEPS" "${RECIPE[@]}" --lr 1e-4 \
  --task arc --episode-steps 50 --init-policy "tasks/reach/policies/${ROBOT}_ppo_seed${SEED}.safetensors" \
  --max-minutes "$MINUTES" --out "$OUT"
cp "$OUT/policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_arc_seed${SEED}.safetensors"
