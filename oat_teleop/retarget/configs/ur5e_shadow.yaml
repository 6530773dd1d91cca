# Shadow Dexterous Hand on the UR5e: all five tips, middle phalanges, and thumb -> fingertip
# vectors for pinches.
name: ur5e_shadow
description: wrist->tip, wrist->mid and thumb->tip vectors for all fingers
alpha: 1.0
beta: 1.0e-4
robot_R_human: [[0, 0, 1], [0, -1, 0], [1, 0, 0]]
max_iterations: 30
tolerance: 1.0e-4       # [rad or m] stop when no joint moves more
cost_tolerance: 1.0e-3  # ... or the cost falls by less than this fraction (1e-4: 40 % more iterations, the same error on the hand video)
vectors:
  - {human: [0, 4], robot: [base, thumb_tip]}
  - {human: [0, 8], robot: [base, index_tip]}
  - {human: [0, 12], robot: [base, middle_tip]}
  - {human: [0, 16], robot: [base, ring_tip]}
  - {human: [0, 20], robot: [base, little_tip]}
  - {human: [0, 3], robot: [base, thumb_mid], optional: true, weight: 0.5}
  - {human: [0, 7], robot: [base, index_mid], optional: true, weight: 0.5}
  - {human: [0, 11], robot: [base, middle_mid], optional: true, weight: 0.5}
  - {human: [0, 15], robot: [base, ring_mid], optional: true, weight: 0.5}
  - {human: [0, 19], robot: [base, little_mid], optional: true, weight: 0.5}
  - {human: [4, 8], robot: [thumb_tip, index_tip], weight: 2.0}
  - {human: [4, 12], robot: [thumb_tip, middle_tip], weight: 1.0}
