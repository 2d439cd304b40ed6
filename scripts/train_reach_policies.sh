#!/usr/bin/env bash
# Trains the shipped PPO reach policies (3 seeds) of one robot, one seed after the
# other, each within a wall-time budget, picks each run's best checkpoint on the
# validation goals (never the Table I goals) and copies it into tasks/reach/policies/.
# Usage: [SEEDS="0 1 2"] [CONTINUE=1] scripts/train_reach_policies.sh ROBOT MINUTES [STEPS]
# CONTINUE=1 continues each seed from its shipped policy (same weights and observation
# statistics) at a learning rate of 1e-4 decaying to 0, into runs/reach/ship/ROBOT_seedN_more.
# The committed policies came from these, run two at a time (one core each):
#   scripts/train_reach_policies.sh arm5 12.5 2000000
#   scripts/train_reach_policies.sh kinova 19 2000000 (1 M steps left Kinova at 5.0 cm), then
#   CONTINUE=1 scripts/train_reach_policies.sh kinova 20 1600000
# The arm5 policies and the first Kinova stage predate the selection step: they are the
# runs' final policies (the script then copied policy.safetensors).
# The settings are scripts/reach_recipe.sh's.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/reach_recipe.sh
ROBOT=$1
MINUTES=$2
STEPS=${3:-2000000}
for SEED in ${SEEDS:-0 1 2}; do
  SHIPPED=tasks/reach/policies/${ROBOT}_ppo_seed${SEED}.safetensors
  OUT=runs/reach/ship/${ROBOT}_seed${SEED}
  EXTRA=()
  if [[ -n "${CONTINUE:-}" ]]; then
    OUT=${OUT}_more
    EXTRA=(--init-policy "$SHIPPED" --lr 1e-4 --checkpoint-every 100000)
  fi
  .venv/bin/herd reach train --robot "$ROBOT" --seed "$SEED" --steps "$STEPS" "${RECIPE[@]}" "${EXTRA[@]}" \
    --max-minutes "$MINUTES" --out "$OUT"
  .venv/bin/herd reach select --run "$OUT" --json
  mkdir -p tasks/reach/policies
  cp "$OUT/best_policy.safetensors" "$SHIPPED"
done
