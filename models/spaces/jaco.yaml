# Evolution space: Adroit hand (alpha = 0) -> Jaco + three-finger gripper (alpha = 1).
# HERD supplementary, Table 2 (D = 42): ids, names and order exactly as the seed.
# Conventions as in sawyer.yaml. Table 2 has no parameter of its own for the
# gripper's synchronised joints: each finger's pair (proximal servo + tendon-
# coupled distal joint, as in robosuite's jaco_three_finger_gripper.xml) opens up
# with the same progress as that finger's last independent joint closes
# (`grows` of th/ff/rf_joint_0_range).
# The servos start open (`init` = `frozen` = 1.1 rad, tips 10 cm apart: the object fits between
# them at every alpha; robosuite's reset has them half closed, 0.5 rad, 3 cm) and follow
# robosuite's grip convention, +1 closes (`command_sign: -1`: the joints close toward 0).
target: jaco
title: Jaco arm with the Jaco three-finger gripper
robot: Jaco
gripper: JacoThreeFingerGripper
# The site the arm's controller tracks, and whether the arm's readings are idle while it is
# confined: as in sawyer.yaml (the defaults), now that the Jaco's start pose is inside its joint
# limits (robots.PALM_HOME_POS) and its welded arm holds still.

fingers:
  th:
    stock_body: thumb_proximal
    tip: {stock_body: thumb_distal, pos: [0.0, 0.0015, 0.023]}   # centre of thumb_pad_collision
    sync:
      - {name: th_sync, host: thbase, type: hinge, axis: [1, 0, 0], stock_joint: joint_thumb, stock_ref: 1.1,
         range: [0, 1.51], ctrlrange: [0, 1.51], frozen: 1.1, init: 1.1, command_sign: -1.0, kp: 20,
         forcerange: [-0.3, 0.3], damping: 0.15, armature: 0.0}
      - {name: th_sync_distal, host: thhub, type: hinge, axis: [-1, 0, 0], stock_joint: joint_thumb_distal, stock_ref: -0.5,
         range: [0, 2], frozen: 0.0, init: 0.0, damping: 0.1, armature: 0.0}
    tendon: {name: thumb_cpl, coef: [0.4, -0.4], range: [-5, 5], stiffness: 3.0, springlength: 0.2, frictionloss: 0.4}
    geoms:
      - {host: thbase, name: thumb_proximal_collision, type: box, size: [0.01324, 0.01147, 0.02898], pos: [0, -0.00806, 0.02162], quat: [0.707106, 0.00075, -0.000682, 0.707106]}
      - {host: thdistal, name: thumb_distal_collision, type: box, size: [0.01005, 0.01125, 0.02657], pos: [0, -0.0046, 0.01709], quat: [0.707106, 0.001225, -0.001157, 0.707106]}
      - {host: thdistal, name: thumb_tip_collision, type: box, size: [0.01, 0.005, 0.02], pos: [0, -0.003, 0.021], quat: [0.9914449, 0.1305262, 0, 0], friction: [2, 0.05, 0.001], solref: [0.01, 0.25]}
      - {host: thdistal, name: thumb_pad_collision, type: box, size: [0.008, 0.001, 0.018], pos: [0, 0.0015, 0.023], quat: [0.9914449, 0.1305262, 0, 0]}
    visuals:
      - {host: thbase, mesh: finger_proximal, pos: [0, 0, 0], quat: [0.707123, 0, -0.707090, 0], rgba: [0.88, 0.86, 0.86, 1]}
      - {host: thdistal, mesh: finger_distal, pos: [0, 0, 0], quat: [0.707123, 0, -0.707090, 0], rgba: [0.88, 0.86, 0.86, 1]}
    inertials:
      thbase: {mass: 0.01, diaginertia: [7.89997e-07, 7.89997e-07, 8.0e-08], pos: [0.022, 0, 0], quat: [1, 0, 0, 0]}
      thdistal: {mass: 0.01, diaginertia: [7.89997e-07, 7.89997e-07, 8.0e-08], pos: [0.022, 0, 0], quat: [1, 0, 0, 0]}
  ff:
    stock_body: index_proximal
    tip: {stock_body: index_distal, pos: [0.0, -0.0015, 0.023]}   # centre of index_pad_collision
    sync:
      - {name: ff_sync, host: ffknuckle, type: hinge, axis: [-1, 0, 0], stock_joint: joint_index, stock_ref: 1.1,
         range: [0, 1.51], ctrlrange: [0, 1.51], frozen: 1.1, init: 1.1, command_sign: -1.0, kp: 20,
         forcerange: [-0.3, 0.3], damping: 0.15, armature: 0.0}
      - {name: ff_sync_distal, host: ffmiddle, type: hinge, axis: [1, 0, 0], stock_joint: joint_index_distal, stock_ref: -0.5,
         range: [0, 2], frozen: 0.0, init: 0.0, damping: 0.1, armature: 0.0}
    tendon: {name: index_12_cpl, coef: [0.4, -0.4], range: [-5, 5], stiffness: 3.0, springlength: 0.2, frictionloss: 0.4}
    geoms:
      - {host: ffknuckle, name: index_proximal_collision, type: box, size: [0.01324, 0.01147, 0.02898], pos: [0, 0.00806, 0.02162], quat: [-0.706543, 0.000435, 0.000997, 0.70767]}
      - {host: ffdistal, name: index_distal_collision, type: box, size: [0.01005, 0.01125, 0.02657], pos: [-1.0e-05, 0.0046, 0.01709], quat: [-0.706542, 0.00091, 0.001472, 0.707669]}
      - {host: ffdistal, name: index_tip_collision, type: box, size: [0.01, 0.005, 0.02], pos: [0, 0.003, 0.021], quat: [0.9914449, -0.1305262, 0, 0], friction: [2, 0.05, 0.001], solref: [0.01, 0.25]}
      - {host: ffdistal, name: index_pad_collision, type: box, size: [0.008, 0.001, 0.018], pos: [0, -0.0015, 0.023], quat: [0.9914449, -0.1305262, 0, 0]}
    visuals:
      - {host: ffknuckle, mesh: finger_proximal, pos: [0, 0, 0], quat: [5.63312174e-04, 7.06824957e-01, -5.62863772e-04, 7.07388045e-01], rgba: [0.88, 0.86, 0.86, 1]}
      - {host: ffdistal, mesh: finger_distal, pos: [0, 0, 0], quat: [5.63312174e-04, 7.06824957e-01, -5.62863772e-04, 7.07388045e-01], rgba: [0.88, 0.86, 0.86, 1]}
    inertials:
      ffknuckle: {mass: 0.01, diaginertia: [7.89997e-07, 7.89997e-07, 8.0e-08], pos: [0.022, 0, 0], quat: [1, 0, 0, 0]}
      ffdistal: {mass: 0.01, diaginertia: [7.89997e-07, 7.89997e-07, 8.0e-08], pos: [0.022, 0, 0], quat: [1, 0, 0, 0]}
  rf:
    stock_body: pinky_proximal
    tip: {stock_body: pinky_distal, pos: [0.0, -0.0015, 0.023]}   # centre of pinky_pad_collision
    sync:
      - {name: rf_sync, host: rfknuckle, type: hinge, axis: [-1, 0, 0], stock_joint: joint_pinky, stock_ref: 1.1,
         range: [0, 1.51], ctrlrange: [0, 1.51], frozen: 1.1, init: 1.1, command_sign: -1.0, kp: 20,
         forcerange: [-0.3, 0.3], damping: 0.15, armature: 0.0}
      - {name: rf_sync_distal, host: rfmiddle, type: hinge, axis: [1, 0, 0], stock_joint: joint_pinky_distal, stock_ref: -0.5,
         range: [0, 2], frozen: 0.0, init: 0.0, damping: 0.1, armature: 0.0}
    tendon: {name: pinky_12_cpl, coef: [0.4, -0.4], range: [-5, 5], stiffness: 3.0, springlength: 0.2, frictionloss: 0.4}
    geoms:
      - {host: rfknuckle, name: pinky_proximal_collision, type: box, size: [0.01324, 0.01147, 0.02898], pos: [0, 0.00806, 0.02162], quat: [-0.706543, 0.000435, 0.000997, 0.70767]}
      - {host: rfdistal, name: pinky_distal_collision, type: box, size: [0.01005, 0.01125, 0.02657], pos: [-1.0e-05, 0.0046, 0.01709], quat: [-0.706542, 0.00091, 0.001472, 0.707669]}
      - {host: rfdistal, name: pinky_tip_collision, type: box, size: [0.01, 0.005, 0.02], pos: [0, 0.003, 0.021], quat: [0.9914449, -0.1305262, 0, 0], friction: [2, 0.05, 0.001], solref: [0.01, 0.25]}
      - {host: rfdistal, name: pinky_pad_collision, type: box, size: [0.008, 0.001, 0.018], pos: [0, -0.0015, 0.023], quat: [0.9914449, -0.1305262, 0, 0]}
    visuals:
      - {host: rfknuckle, mesh: finger_proximal, pos: [0, 0, 0], quat: [5.63312174e-04, 7.06824957e-01, -5.62863772e-04, 7.07388045e-01], rgba: [0.88, 0.86, 0.86, 1]}
      - {host: rfdistal, mesh: finger_distal, pos: [0, 0, 0], quat: [5.63312174e-04, 7.06824957e-01, -5.62863772e-04, 7.07388045e-01], rgba: [0.88, 0.86, 0.86, 1]}
    inertials:
      rfknuckle: {mass: 0.01, diaginertia: [7.89997e-07, 7.89997e-07, 8.0e-08], pos: [0.022, 0, 0], quat: [1, 0, 0, 0]}
      rfdistal: {mass: 0.01, diaginertia: [7.89997e-07, 7.89997e-07, 8.0e-08], pos: [0.022, 0, 0], quat: [1, 0, 0, 0]}

palm:
  geoms:
    - {name: hand_collision, type: box, size: [0.04636, 0.05295, 0.06295], pos: [0.00012, -0.00367, 0.0605], quat: [-0.049323, -0.998776, -0.003279, 0.001424]}
  visuals:
    - {mesh: hand_3finger, pos: [0, 0, 0], quat: [0, -1, 0, 0], rgba: [0.05, 0.05, 0.05, 1]}
    - {mesh: ring_small, pos: [0, 0, 0], quat: [0, -1, 0, 0], rgba: [0.88, 0.86, 0.86, 1]}
  inertial: {pos: [0, 0, 0.06], quat: [0.5, -0.5, 0.5, 0.5], mass: 0.99, diaginertia: [0.0005816, 0.000345324, 0.000345324]}
  eef: {pos: [0, 0, 0.1775], quat: [0.70710528, 0, 0, -0.70710828]}

meshes:
  hand_3finger: meshes/jaco_three_finger_gripper/hand_3finger.stl
  finger_proximal: meshes/jaco_three_finger_gripper/finger_proximal.stl
  finger_distal: meshes/jaco_three_finger_gripper/finger_distal.stl
  ring_small: meshes/jaco_three_finger_gripper/ring_small.stl

parameters:
  - {id: 1, name: th_proximal_length, kind: segment, body: thhub, source: [0, 0, 0.038], target: [0, -0.003, 0.044]}
  - {id: 2, name: th_middle_length, kind: segment, body: thdistal, source: [0, 0, 0.032], target: [0, 0, 0]}
  - {id: 3, name: th_distal_length, kind: segment, site: S_thtip, source: [0, 0, 0.0275], target: [0, 0.0015, 0.023]}
  - {id: 4, name: ff_proximal_length, kind: segment, body: ffmiddle, source: [0, 0, 0.045], target: [0, 0.003, 0.044]}
  - {id: 5, name: ff_middle_length, kind: segment, body: ffdistal, source: [0, 0, 0.025], target: [0, 0, 0]}
  - {id: 6, name: ff_distal_length, kind: segment, site: S_fftip, source: [0, 0, 0.026], target: [0, -0.0015, 0.023]}
  - {id: 7, name: mf_proximal_length, kind: segment, body: mfmiddle, source: [0, 0, 0.045], target: [0, 0, 0]}
  - {id: 8, name: mf_middle_length, kind: segment, body: mfdistal, source: [0, 0, 0.025], target: [0, 0, 0]}
  - {id: 9, name: mf_distal_length, kind: segment, site: S_mftip, source: [0, 0, 0.026], target: [0, 0, 0]}
  - {id: 10, name: rf_proximal_length, kind: segment, body: rfmiddle, source: [0, 0, 0.045], target: [0, 0.003, 0.044]}
  - {id: 11, name: rf_middle_length, kind: segment, body: rfdistal, source: [0, 0, 0.025], target: [0, 0, 0]}
  - {id: 12, name: rf_distal_length, kind: segment, site: S_rftip, source: [0, 0, 0.026], target: [0, -0.0015, 0.023]}
  - {id: 13, name: lf_proximal_length, kind: segment, body: lfmiddle, source: [0, 0, 0.045], target: [0, 0, 0]}
  - {id: 14, name: lf_middle_length, kind: segment, body: lfdistal, source: [0, 0, 0.025], target: [0, 0, 0]}
  - {id: 15, name: lf_distal_length, kind: segment, site: S_lftip, source: [0, 0, 0.026], target: [0, 0, 0]}
  - {id: 16, name: th_joint_4_range, kind: joint_range, joints: [THJ4], source: [[-1.047, 1.047]], target: [[0, 0]]}
  - {id: 17, name: th_joint_3_range, kind: joint_range, joints: [THJ3], source: [[0, 1.309]], target: [[0, 0]]}
  - {id: 18, name: th_joint_2_range, kind: joint_range, joints: [THJ2], source: [[-0.262, 0.262]], target: [[0, 0]]}
  - {id: 19, name: th_joint_1_range, kind: joint_range, joints: [THJ1], source: [[-0.524, 0.524]], target: [[0, 0]]}
  - {id: 20, name: th_joint_0_range, kind: joint_range, joints: [THJ0], source: [[-1.571, 0]], target: [[0, 0]], grows: [th_sync, th_sync_distal]}
  - {id: 21, name: ff_joint_3_range, kind: joint_range, joints: [FFJ3], source: [[-0.436, 0.436]], target: [[0, 0]]}
  - {id: 22, name: ff_joint_2_range, kind: joint_range, joints: [FFJ2], source: [[0, 1.571]], target: [[0, 0]]}
  - {id: 23, name: ff_joint_1_range, kind: joint_range, joints: [FFJ1], source: [[0, 1.571]], target: [[0, 0]]}
  - {id: 24, name: ff_joint_0_range, kind: joint_range, joints: [FFJ0], source: [[0, 1.571]], target: [[0, 0]], grows: [ff_sync, ff_sync_distal]}
  - {id: 25, name: rf_joint_3_range, kind: joint_range, joints: [RFJ3], source: [[-0.436, 0.436]], target: [[0, 0]]}
  - {id: 26, name: rf_joint_2_range, kind: joint_range, joints: [RFJ2], source: [[0, 1.571]], target: [[0, 0]]}
  - {id: 27, name: rf_joint_1_range, kind: joint_range, joints: [RFJ1], source: [[0, 1.571]], target: [[0, 0]]}
  - {id: 28, name: rf_joint_0_range, kind: joint_range, joints: [RFJ0], source: [[0, 1.571]], target: [[0, 0]], grows: [rf_sync, rf_sync_distal]}
  - {id: 29, name: th_shape, kind: shape, finger: th}
  - {id: 30, name: ff_shape, kind: shape, finger: ff}
  - {id: 31, name: mf_shape, kind: shape, finger: mf, vanish: true}
  - {id: 32, name: rf_shape, kind: shape, finger: rf}
  - {id: 33, name: lf_shape, kind: shape, finger: lf, vanish: true}
  - {id: 34, name: th_knuckle_position, kind: knuckle, body: thbase, source: {pos: [0.034, -0.009, 0.029], quat: [0.923956, 0, 0.382499, 0]}, target: {pos: [0.002786, -0.03126, 0.114668], quat: [0.95922726, 0.262085, 0.02762996, -0.10213274]}}
  - {id: 35, name: ff_knuckle_position, kind: knuckle, body: ffknuckle, source: {pos: [0.033, 0, 0.095], quat: [1, 0, 0, 0]}, target: {pos: [0.022256, 0.027073, 0.114668], quat: [0.96181018, -0.25771638, 0.0238668, -0.08907205]}}
  - {id: 36, name: mf_knuckle_position, kind: knuckle, body: mfknuckle, source: {pos: [0.011, 0, 0.099], quat: [1, 0, 0, 0]}, target: {pos: [0.011, 0, 0.099], quat: [1, 0, 0, 0]}}
  - {id: 37, name: rf_knuckle_position, kind: knuckle, body: rfknuckle, source: {pos: [-0.011, 0, 0.095], quat: [1, 0, 0, 0]}, target: {pos: [-0.022256, 0.027073, 0.114816], quat: [0.96181018, -0.25771638, -0.0238668, 0.08907205]}}
  - {id: 38, name: lf_knuckle_position, kind: knuckle, body: lfmetacarpal, source: {pos: [-0.017, 0, 0.044], quat: [1, 0, 0, 0]}, target: {pos: [-0.017, 0, 0.044], quat: [1, 0, 0, 0]}}
  - {id: 39, name: palm_shape, kind: palm}
  - {id: 40, name: wrist_joints, kind: joint_range, joints: [WRJ1, WRJ0], source: [[-0.524, 0.175], [-0.785, 0.611]], target: [[0, 0], [0, 0]]}
  - {id: 41, name: arm_length, kind: arm_length, source: 0.43, target: 0.0}
  - {id: 42, name: elbow_joint_range, kind: elbow, joints: [ARTx, ARTy, ARTz, ARRx, ARRy, ARRz],
     source: [[-0.25, 0.25], [0, 0.2], [-0.3, 0.5], [-0.75, 0.75], [-0.75, 0.75], [-0.75, 0.75]],
     target: [[0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0]],
     confinement: {source: [0, 0, 0, 0, 0, 0], target: [1.5, 1.5, 1.5, 3.14159, 3.14159, 3.14159]}}
