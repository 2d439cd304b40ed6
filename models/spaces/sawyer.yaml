# Evolution space: Adroit hand (alpha = 0) -> Sawyer + Rethink gripper (alpha = 1).
# HERD supplementary, Table 1 (D = 40): ids, names and order exactly as the seed.
# Every parameter maps alpha_i in [0, 1] linearly from `source` (the human hand,
# values of Adroit's MJCF) to `target` (robosuite's RethinkGripper MJCF).
# Lengths are the 3-D offset of the next finger segment in its parent's frame;
# joint ranges are [low, high] (a target with low == high freezes the joint there).
# Vanishing fingers keep their knuckles where the hand has them (target = source):
# moved together, their shrinking capsules would overlap.
target: sawyer
title: Sawyer arm with the Rethink two-finger gripper
robot: Sawyer
gripper: RethinkGripper
# The site the arm's controller tracks: `control_site` (where the grip site is with the elbow
# and the wrist at zero, fixed to the mount; the grip site itself at alpha = 1) or robosuite's
# `grip_site`, which the hand's own joints move.
arm_control_site: control_site
# Whether the arm's own readings are idle while it is confined: constant up to the weld's
# sub-millimetre give, so a policy trained on the hand can have learned nothing from them.
arm_readings_idle_when_confined: true

# Which hand finger becomes which gripper finger. `host` bodies are hand bodies;
# stock poses are those of robosuite's rethink_gripper.xml, in the frame of the
# hand body that takes the stock body's place at alpha = 1.
fingers:
  th:
    stock_body: r_finger
    tip: {stock_body: r_finger_tip, pos: [0.0, 0.0047, -0.017]}   # centre of r_fingerpad_g0
    sync:
      - {name: th_sync, host: thbase, type: slide, axis: [0, 1, 0], stock_joint: r_finger_joint,
         range: [-0.020833, 0.0115], ctrlrange: [-0.0115, 0.020833], frozen: 0.0, init: -0.020833,
         command_sign: 1.0, kp: 1000, forcerange: [-20, 20], damping: 100, armature: 1.0, frictionloss: 1.0}
    geoms:
      - {host: thbase, name: r_finger_g0, type: box, size: [0.005, 0.00675, 0.0375], pos: [0, -0.01725, 0.04], quat: [1, 0, 0, 0], friction: [0, 0, 0]}
      - {host: thbase, name: r_finger_g1, type: box, size: [0.005, 0.025, 0.0085], pos: [0.005, 0.003, 0.0083], quat: [1, 0, 0, 0], friction: [0, 0, 0]}
      - {host: thdistal, name: r_fingertip_g0, type: box, size: [0.004, 0.004, 0.0185], pos: [0, 0.0045, -0.015], quat: [1, 0, 0, 0], friction: [0, 0, 0]}
      - {host: thdistal, name: r_fingerpad_g0, type: box, size: [0.0035, 0.004, 0.0165], pos: [0, 0.0047, -0.017], quat: [1, 0, 0, 0], friction: [0, 0, 0]}
    visuals:
      - {host: thbase, mesh: standard_narrow, pos: [0, 0, 0], quat: [1, 0, 0, 0], rgba: [0, 0, 0, 1]}
      - {host: thdistal, mesh: half_round_tip, pos: [0, 0, 0], quat: [1, 0, 0, 0], rgba: [0, 0, 0, 1]}
    inertials:
      thbase: {mass: 0.02, diaginertia: [0.01, 0.01, 0.01]}
      thdistal: {mass: 0.01, diaginertia: [0.01, 0.01, 0.01]}
  ff:
    stock_body: l_finger
    tip: {stock_body: l_finger_tip, pos: [0.0, -0.0047, -0.017]}  # centre of l_fingerpad_g0
    sync:
      - {name: ff_sync, host: ffknuckle, type: slide, axis: [0, 1, 0], stock_joint: l_finger_joint,
         range: [-0.0115, 0.020833], ctrlrange: [-0.020833, 0.0115], frozen: 0.0, init: 0.020833,
         command_sign: -1.0, kp: 1000, forcerange: [-20, 20], damping: 100, armature: 1.0, frictionloss: 1.0}
    geoms:
      - {host: ffknuckle, name: l_finger_g0, type: box, size: [0.005, 0.00675, 0.0375], pos: [0, 0.01725, 0.04], quat: [0, 0, 0, -1], friction: [0, 0, 0]}
      - {host: ffknuckle, name: l_finger_g1, type: box, size: [0.005, 0.025, 0.0085], pos: [-0.005, -0.003, 0.0083], quat: [0, 0, 0, -1], friction: [0, 0, 0]}
      - {host: ffdistal, name: l_fingertip_g0, type: box, size: [0.004, 0.004, 0.0185], pos: [0, -0.0045, -0.015], quat: [0, 0, 0, -1], friction: [0, 0, 0]}
      - {host: ffdistal, name: l_fingerpad_g0, type: box, size: [0.0035, 0.004, 0.0165], pos: [0, -0.0047, -0.017], quat: [1, 0, 0, 0], friction: [0, 0, 0]}
    visuals:
      - {host: ffknuckle, mesh: standard_narrow, pos: [0, 0, 0], quat: [0, 0, 0, -1], rgba: [0, 0, 0, 1]}
      - {host: ffdistal, mesh: half_round_tip, pos: [0, 0, 0], quat: [0, 0, 0, 1], rgba: [0, 0, 0, 1]}
    inertials:
      ffknuckle: {mass: 0.02, diaginertia: [0.01, 0.01, 0.01]}
      ffdistal: {mass: 0.01, diaginertia: [0.01, 0.01, 0.01]}

# The palm becomes the gripper base (robosuite's `gripper_base` body).
palm:
  geoms:
    - {name: gripper_base_col, type: cylinder, size: [0.029, 0.05, 0], pos: [0.004, 0.0, 0.04], quat: [0, 0, 0.707107, 0.707107]}
  visuals:
    - {mesh: connector_plate, pos: [0, 0, 0.0018], quat: [0.7071068, 0, 0, 0.7071068], rgba: [0.05, 0.05, 0.05, 1]}
    - {mesh: electric_gripper_base_0, pos: [0, 0, 0.0194], quat: [0.7071068, 0, 0, 0.7071068], rgba: [0.64, 0.64, 0.64, 1]}
    - {mesh: electric_gripper_base_1, pos: [0, 0, 0.0194], quat: [0.7071068, 0, 0, 0.7071068], rgba: [0.64, 0.0, 0.0, 1]}
  inertial: {pos: [0, 0, 0], quat: [-0.5, 0.5, 0.5, 0.5], mass: 0.3, diaginertia: [3.0e-08, 2.0e-08, 2.0e-08]}
  eef: {pos: [0, 0, 0.109], quat: [0.707105, 0, 0, -0.707105]}

# Meshes of the stock gripper, relative to robosuite's models/assets/grippers folder.
meshes:
  standard_narrow: meshes/rethink_gripper/standard_narrow.stl
  half_round_tip: meshes/rethink_gripper/half_round_tip.stl
  connector_plate: obj_meshes/rethink_gripper/connector_plate/connector_plate.obj
  electric_gripper_base_0: obj_meshes/rethink_gripper/electric_gripper_base/electric_gripper_base_0.obj
  electric_gripper_base_1: obj_meshes/rethink_gripper/electric_gripper_base/electric_gripper_base_1.obj

parameters:
  - {id: 1, name: th_proximal_length, kind: segment, body: thhub, source: [0, 0, 0.038], target: [0, -0.008625, 0.0375]}
  - {id: 2, name: th_middle_length, kind: segment, body: thdistal, source: [0, 0, 0.032], target: [0, -0.008625, 0.0375]}
  - {id: 3, name: th_distal_length, kind: segment, site: S_thtip, source: [0, 0, 0.0275], target: [0, 0.0047, -0.017]}
  - {id: 4, name: ff_proximal_length, kind: segment, body: ffmiddle, source: [0, 0, 0.045], target: [0, 0.008625, 0.0375]}
  - {id: 5, name: ff_middle_length, kind: segment, body: ffdistal, source: [0, 0, 0.025], target: [0, 0.008625, 0.0375]}
  - {id: 6, name: ff_distal_length, kind: segment, site: S_fftip, source: [0, 0, 0.026], target: [0, -0.0047, -0.017]}
  - {id: 7, name: mf_proximal_length, kind: segment, body: mfmiddle, source: [0, 0, 0.045], target: [0, 0, 0]}
  - {id: 8, name: mf_middle_length, kind: segment, body: mfdistal, source: [0, 0, 0.025], target: [0, 0, 0]}
  - {id: 9, name: mf_distal_length, kind: segment, site: S_mftip, source: [0, 0, 0.026], target: [0, 0, 0]}
  - {id: 10, name: rf_proximal_length, kind: segment, body: rfmiddle, source: [0, 0, 0.045], target: [0, 0, 0]}
  - {id: 11, name: rf_middle_length, kind: segment, body: rfdistal, source: [0, 0, 0.025], target: [0, 0, 0]}
  - {id: 12, name: rf_distal_length, kind: segment, site: S_rftip, source: [0, 0, 0.026], target: [0, 0, 0]}
  - {id: 13, name: lf_proximal_length, kind: segment, body: lfmiddle, source: [0, 0, 0.045], target: [0, 0, 0]}
  - {id: 14, name: lf_middle_length, kind: segment, body: lfdistal, source: [0, 0, 0.025], target: [0, 0, 0]}
  - {id: 15, name: lf_distal_length, kind: segment, site: S_lftip, source: [0, 0, 0.026], target: [0, 0, 0]}
  - {id: 16, name: th_joint_4_range, kind: joint_range, joints: [THJ4], source: [[-1.047, 1.047]], target: [[0, 0]]}
  - {id: 17, name: th_joint_3_range, kind: joint_range, joints: [THJ3], source: [[0, 1.309]], target: [[0, 0]]}
  - {id: 18, name: th_joint_2_range, kind: joint_range, joints: [THJ2], source: [[-0.262, 0.262]], target: [[0, 0]]}
  - {id: 19, name: th_joint_1_range, kind: joint_range, joints: [THJ1], source: [[-0.524, 0.524]], target: [[0, 0]]}
  - {id: 20, name: th_joint_0_range, kind: joint_range, joints: [THJ0], source: [[-1.571, 0]], target: [[0, 0]]}
  - {id: 21, name: ff_joint_3_range, kind: joint_range, joints: [FFJ3], source: [[-0.436, 0.436]], target: [[0, 0]]}
  - {id: 22, name: ff_joint_2_range, kind: joint_range, joints: [FFJ2], source: [[0, 1.571]], target: [[0, 0]]}
  - {id: 23, name: ff_joint_1_range, kind: joint_range, joints: [FFJ1], source: [[0, 1.571]], target: [[0, 0]]}
  - {id: 24, name: ff_joint_0_range, kind: joint_range, joints: [FFJ0], source: [[0, 1.571]], target: [[0, 0]]}
  - {id: 25, name: th_slide_joint, kind: joint_range, joints: [th_sync], source: [[0, 0]], target: [[-0.020833, 0.0115]]}
  - {id: 26, name: ff_slide_joint, kind: joint_range, joints: [ff_sync], source: [[0, 0]], target: [[-0.0115, 0.020833]]}
  - {id: 27, name: th_shape, kind: shape, finger: th}
  - {id: 28, name: ff_shape, kind: shape, finger: ff}
  - {id: 29, name: mf_shape, kind: shape, finger: mf, vanish: true}
  - {id: 30, name: rf_shape, kind: shape, finger: rf, vanish: true}
  - {id: 31, name: lf_shape, kind: shape, finger: lf, vanish: true}
  - {id: 32, name: th_knuckle_position, kind: knuckle, body: thbase, source: {pos: [0.034, -0.009, 0.029], quat: [0.923956, 0, 0.382499, 0]}, target: {pos: [0, -0.01, 0.0444], quat: [1, 0, 0, 0]}}
  - {id: 33, name: ff_knuckle_position, kind: knuckle, body: ffknuckle, source: {pos: [0.033, 0, 0.095], quat: [1, 0, 0, 0]}, target: {pos: [0, 0.01, 0.0444], quat: [1, 0, 0, 0]}}
  - {id: 34, name: mf_knuckle_position, kind: knuckle, body: mfknuckle, source: {pos: [0.011, 0, 0.099], quat: [1, 0, 0, 0]}, target: {pos: [0.011, 0, 0.099], quat: [1, 0, 0, 0]}}
  - {id: 35, name: rf_knuckle_position, kind: knuckle, body: rfknuckle, source: {pos: [-0.011, 0, 0.095], quat: [1, 0, 0, 0]}, target: {pos: [-0.011, 0, 0.095], quat: [1, 0, 0, 0]}}
  - {id: 36, name: lf_knuckle_position, kind: knuckle, body: lfmetacarpal, source: {pos: [-0.017, 0, 0.044], quat: [1, 0, 0, 0]}, target: {pos: [-0.017, 0, 0.044], quat: [1, 0, 0, 0]}}
  - {id: 37, name: palm_shape, kind: palm}
  - {id: 38, name: wrist_joints, kind: joint_range, joints: [WRJ1, WRJ0], source: [[-0.524, 0.175], [-0.785, 0.611]], target: [[0, 0], [0, 0]]}
  - {id: 39, name: arm_length, kind: arm_length, source: 0.43, target: 0.0}
  - {id: 40, name: elbow_joint_range, kind: elbow, joints: [ARTx, ARTy, ARTz, ARRx, ARRy, ARRz],
     source: [[-0.25, 0.25], [0, 0.2], [-0.3, 0.5], [-0.75, 0.75], [-0.75, 0.75], [-0.75, 0.75]],
     target: [[0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0]],
     confinement: {source: [0, 0, 0, 0, 0, 0], target: [1.5, 1.5, 1.5, 3.14159, 3.14159, 3.14159]}}
