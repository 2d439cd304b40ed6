#!/usr/bin/env bash
# Trains the shipped sub-task-2 policy of one robot (what `herd reach follow` runs by
# default): PPO on moving targets, continued from the shipped sub-task-1 policy of
# seed 0 (the paper's experience copy); the best checkpoint on validation arcs (mean
# tracking error) is copied into tasks/reach/policies/.
# Usage: scripts/train_follow_policy.sh ROBOT MINUTES [STEPS]
# The targets sweep arcs in minimum-jerk bursts over 60-step episodes (--arc-profile
# minimum_jerk: a pause, one bell-shaped movement with peaks up to 0.8 m/s, a hold), the
# way the recorded wrist moves; at the paper's constant speed the policy never meets the
# fast movements it falls behind on while following. The policy also observes the
# target's velocity (--target-velocity; its weights start at zero in the copy), so it can
# feed the motion forward instead of trailing it.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/reach_recipe.sh
ROBOT=$1
MINUTES=$2
STEPS=${3:-1000000}
OUT=runs/reach/ship/${ROBOT}_arc_seed0
.venv/bin/herd reach train --robot "$ROBOT" --seed 0 --steps "$STEPS" "${RECIPE[@]}" --lr 1e-4 \
  --task arc --arc-profile minimum_jerk --episode-steps 60 --target-velocity --checkpoint-every 100000 \
  --init-policy "tasks/reach/policies/${ROBOT}_ppo_seed0.safetensors" --max-minutes "$MINUTES" --out "$OUT"
.venv/bin/herd reach select --run "$OUT" --json
cp "$OUT/best_policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_arc_seed0.safetensors"
