#!/usr/bin/env bash
# Trains the shipped PPO reach policies (3 seeds) of one robot, one seed after the
# other, each within a wall-time budget, and copies them into
# tasks/reach/policies/. Usage: [SEEDS="0 1 2"] scripts/train_reach_policies.sh ROBOT MINUTES [STEPS]
# The committed policies came from these two, run at the same time (one core each):
#   scripts/train_reach_policies.sh arm5 12.5 2000000
#   scripts/train_reach_policies.sh kinova 19 2000000 (1 M steps left Kinova at 5.0 cm)
# Beyond Table III: discount 0.9 instead of 0.99 (the reward is dense and each
# step's distance term already says which way to go; 0.99 left the arm5 policy at
# 14 cm after 1 M steps, 0.9 at 5.5 cm), 8 minibatches with a KL stop at 0.03,
# the learning rate decaying linearly to 0 (3.9 cm instead of 5.5 cm at 1 M steps),
# no entropy bonus, initial log std -1, and the fingertip-to-target vector observed.
set -euo pipefail
cd "$(dirname "$0")/.."
ROBOT=$1
MINUTES=$2
STEPS=${3:-2000000}
export OMP_NUM_THREADS=1
for SEED in ${SEEDS:-0 1 2}; do
  OUT=runs/reach/ship/${ROBOT}_seed${SEED}
  .venv/bin/herd reach train --robot "$ROBOT" --algo ppo --seed "$SEED" --steps "$STEPS" \
    --action-mode velocity --target-offset --n-steps 256 --minibatches 8 --ent-coef 0 --log-std-init -1 \
    --gamma 0.9 --target-kl 0.03 --lr-schedule linear --reward-floor -20 \
    --max-minutes "$MINUTES" --out "$OUT" --no-progress --json
  mkdir -p tasks/reach/policies
  cp "$OUT/policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_seed${SEED}.safetensors"
done
