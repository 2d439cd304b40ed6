# The PPO settings of the shipped reach policies, sourced by train_reach_policies.sh and
# train_follow_policy.sh. Beyond Table III: discount 0.9 instead of 0.99 (the reward is
# dense and each step's distance term already says which way to go; with joint-target
# actions 0.9 reached in 200 k steps what 0.99 reached in 630 k), 8 minibatches with a KL stop at 0.03,
# the learning rate decaying linearly to 0 (3.9 cm instead of 5.5 cm at 1 M steps), no
# entropy bonus, initial log std -1, the fingertip-to-target vector observed.
RECIPE=(--algo ppo --action-mode velocity --target-offset --n-steps 256 --minibatches 8 --ent-coef 0
        --log-std-init -1 --gamma 0.9 --target-kl 0.03 --lr-schedule linear --reward-floor -20
        --no-progress --json)
export OMP_NUM_THREADS=1  # one thread per training: two run side by side on the 2-core machine
