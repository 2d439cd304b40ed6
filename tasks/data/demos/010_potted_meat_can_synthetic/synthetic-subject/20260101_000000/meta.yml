serials:
- '900000000000'
- '900000000001'
num_frames: 107
extrinsics: synthetic
ycb_ids:
- 9
ycb_grasp_ind: 0
mano_sides:
- right
mano_calib:
- synthetic
synthetic: true
generator: scripts/make_synthetic_demos.py (herd_robosuite.dexycb.synthetic)
seed: 3
description: Adroit hand (not a human) grasping and lifting an embedded YCB primitive,
  simulated in HerdDexYCB's physics; MANO-order joints are the hand's own points,
  seen by two virtual cameras with noise.
noise:
  joint_sigma_m: 0.003
  camera_dropout: 0.05
  object_pos_sigma_m: 0.001
  object_rot_sigma_deg: 0.5
timing:
  fps: 25.0
  phases:
    settle: 5
    descend: 20
    close: 20
    lift: 30
    hold: 10
placement:
  quat_wxyz:
  - 1.0
  - 0.0
  - 0.0
  - 0.0
  x_offset: -0.01
  y_gap: -0.005
true_states: ../true_states.npz
