#!/usr/bin/env bash
# Trains the shipped PPO reach policies (3 seeds) of one robot, one seed after the
# other, each within a wall-time budget, and copies them into
# tasks/reach/policies/. Usage: scripts/train_reach_policies.sh ROBOT MINUTES [STEPS]
# The committed arm5 policies came from (one training at a time, the other core busy):
#   scripts/train_reach_policies.sh arm5 7.5 700000
# and the kinova ones from: scripts/train_reach_policies.sh kinova 4.5 2000000
set -euo pipefail
cd "$(dirname "$0")/.."
ROBOT=$1
MINUTES=$2
STEPS=${3:-2000000}
export OMP_NUM_THREADS=1
for SEED in 0 1 2; do
  OUT=runs/reach/ship/${ROBOT}_seed${SEED}
  .venv/bin/herd reach train --robot "$ROBOT" --algo ppo --seed "$SEED" --steps "$STEPS" \
    --action-mode velocity --target-offset --n-steps 32 --minibatches 1 --ent-coef 0 --log-std-init -1 --reward-floor -20 \
    --max-minutes "$MINUTES" --out "$OUT" --no-progress --json
  mkdir -p tasks/reach/policies
  cp "$OUT/policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_seed${SEED}.safetensors"
done
