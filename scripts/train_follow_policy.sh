#!/usr/bin/env bash
# Trains the shipped sub-task-2 policy of one robot (what `herd reach follow` runs by
# default): PPO on arc trajectories, continued from the shipped sub-task-1 policy of
# seed 0 (the paper's experience copy), then copied into tasks/reach/policies/.
# Usage: [SEED=0] scripts/train_follow_policy.sh ROBOT MINUTES [STEPS [MORE herd reach train OPTIONS]]
# (continues the sub-task-1 policy of SEED; later options override the recipe's, e.g. --c3 50)
# The committed ones: scripts/train_follow_policy.sh arm5 12 1000000 --c3 50 --checkpoint-every 250000
# and scripts/train_follow_policy.sh kinova 13 1000000. arm5's weighs the obstacle term less
# (c3 = 50 instead of Table II's 200, so the links settle ~5.4 cm from the obstacle centre
# instead of ~7): on 30 synthetic follow episodes (seeds 10000000+) 2.34 cm and 14 penetrating
# against 2.67 cm and 15 at c3 = 200, and 3.05 cm on the Vicon wrist, not penetrated (3.29 at 200).
# Arcs are drawn over 50-step episodes (twice the speed of the 100-step default),
# which brings them to the speed of the mapped Vicon wrist (1.2-1.5 cm per step).
# Tried and not shipped (arm5, 1 M steps each, Vicon wrist): minimum-jerk bursts over 60-step
# episodes (--arc-profile minimum_jerk --episode-steps 60): 3.55 cm; the same with the target's
# velocity observed (--target-velocity): 3.84 cm and the obstacle penetrated; --c3 20: 2.30 cm,
# penetrated; --c3 50 over 2 M steps: 2.18 cm, penetrated; c3 = 200 over 2 M steps: 3.42 cm,
# penetrated; --c3 50 from seed 1: 5.67 cm, penetrated.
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
  --max-minutes "$MINUTES" --out "$OUT" "${@:4}"
cp "$OUT/policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_arc_seed${SEED}.safetensors"
