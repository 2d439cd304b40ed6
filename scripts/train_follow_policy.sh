#!/usr/bin/env bash
# Trains the shipped sub-task-2 policy of one robot (what `herd reach follow` runs by
# default): PPO on arc trajectories, continued from the shipped sub-task-1 policy of
# seed 0 (the paper's experience copy); `herd reach select` then picks the run's best
# checkpoint on 30 validation follow episodes (seeds 10000000+, through the obstacle
# shield as `follow` runs), and that one is copied into tasks/reach/policies/.
# Usage: [SEED=0] scripts/train_follow_policy.sh ROBOT MINUTES [STEPS [MORE herd reach train OPTIONS]]
# (continues the sub-task-1 policy of SEED; later options override the recipe's, e.g. --c3 50)
# The committed arm5 policy: scripts/train_follow_policy.sh arm5 25 2000000 --c3 50 --checkpoint-every 250000
# (trained into runs/reach/exp/arm5_arc_c3_50_2M with these settings; its last checkpoint won),
# and the Kinova one: scripts/train_follow_policy.sh kinova 30 2000000 --c3 50 --checkpoint-every 250000
# (trained into runs/reach/exp/kinova_arc_c3_50_2M; the 1.25 M-step checkpoint won).
# c3 = 50 instead of Table II's 200 lets the links settle ~5.4 cm from the obstacle centre
# instead of ~7. Arcs are drawn over 50-step episodes (twice the speed of the 100-step
# default), which brings them to the speed of the mapped Vicon wrist (1.2-1.5 cm per step).
# The variants tried for both robots are listed in the README (following the Vicon wrist).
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
.venv/bin/herd reach select --run "$OUT" --json
cp "$OUT/best_policy.safetensors" "tasks/reach/policies/${ROBOT}_ppo_arc_seed${SEED}.safetensors"
