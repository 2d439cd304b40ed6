#!/usr/bin/env bash
# Trains the shipped following policy of one robot (what `herd reach follow` runs by default):
# PPO on human-like target motion (`--task motion`: minimum-jerk reaches, arcs and reversals at
# 0.2-1.2 m/s, with pauses) as a residual on the physical reference (`--action-mode residual`:
# the policy's action is added to the joint velocities that head straight at the target, which it
# observes, with the target's velocity), starting as the reference itself (the residual's mean is
# zero, and that start is the run's step-0 checkpoint); `herd reach select` then picks the run's
# best checkpoint on 30 validation motion paths (seeds 10000000+, through the obstacle shield as
# `follow` runs), and that one is copied into tasks/reach/policies/.
# Usage: [SEED=0] scripts/train_motion_follow_policy.sh ROBOT MINUTES [STEPS [MORE herd reach train OPTIONS]]
# The committed policies: scripts/train_motion_follow_policy.sh arm5 50 1000000 and
# scripts/train_motion_follow_policy.sh kinova 50 1000000 (1 M steps each, 13 and 16 min on 2 cores
# shared by the two runs). Both selected their step-0 checkpoint: no trained one beat the reference.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/reach_recipe.sh
ROBOT=$1
MINUTES=$2
STEPS=${3:-1000000}
SEED=${SEED:-0}
OUT=runs/reach/residual/${ROBOT}_motion_seed${SEED}
.venv/bin/herd reach train --robot "$ROBOT" --seed "$SEED" --steps "$STEPS" "${RECIPE[@]}" --task motion \
  --action-mode residual --target-velocity --c3 50 --checkpoint-every 100000 --max-minutes "$MINUTES" \
  --out "$OUT" "${@:4}"
.venv/bin/herd reach select --run "$OUT" --json
cp "$OUT/best_policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_motion_seed${SEED}.safetensors"
