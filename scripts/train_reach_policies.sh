#!/usr/bin/env bash
# Trains the shipped PPO reach policies (3 seeds) of one robot, one seed after the
# other, each within a wall-time budget, and copies them into
# tasks/reach/policies/. Usage: [SEEDS="0 1 2"] scripts/train_reach_policies.sh ROBOT MINUTES [STEPS]
# The committed policies came from these two, run at the same time (one core each):
#   scripts/train_reach_policies.sh arm5 12.5 2000000
#   scripts/train_reach_policies.sh kinova 19 2000000 (1 M steps left Kinova at 5.0 cm)
# The settings are scripts/reach_recipe.sh's.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/reach_recipe.sh
ROBOT=$1
MINUTES=$2
STEPS=${3:-2000000}
for SEED in ${SEEDS:-0 1 2}; do
  OUT=runs/reach/ship/${ROBOT}_seed${SEED}
  .venv/bin/herd reach train --robot "$ROBOT" --seed "$SEED" --steps "$STEPS" "${RECIPE[@]}" \
    --max-minutes "$MINUTES" --out "$OUT"
  mkdir -p tasks/reach/policies
  cp "$OUT/policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_seed${SEED}.safetensors"
done
