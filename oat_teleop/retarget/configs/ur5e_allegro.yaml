# Wonik Allegro Hand V3 on the UR5e: four fingers. The human thumb, index, middle and ring finger drive the
# robot's (the human little finger has no robot counterpart and is not matched).
# Eq. 1 terms: wrist -> tip and wrist -> middle-phalanx vectors keep each finger's direction;
# thumb -> index / middle tip vectors carry the pinch, weighted up. alpha: the robot hand is
# larger than a human one (wrist -> middle tip: robot / human = 1.25).
name: ur5e_allegro
description: wrist->tip, wrist->mid and thumb->tip vectors for thumb, index, middle, ring
grasp: thumb against the index + middle fingertips (a pinch), the ring finger follows the human ring finger
alpha: 1.25
beta: 1.0e-4
robot_R_human: [[0, 0, 1], [0, -1, 0], [1, 0, 0]]
max_iterations: 30
tolerance: 1.0e-4       # [rad] stop when no joint moves more
cost_tolerance: 1.0e-3  # ... or the cost falls by less than this fraction (1e-4: 40 % more iterations, the same error on the hand video)
vectors:
  - {human: [0, 4], robot: [base, thumb_tip]}
  - {human: [0, 8], robot: [base, index_tip]}
  - {human: [0, 12], robot: [base, middle_tip]}
  - {human: [0, 16], robot: [base, ring_tip]}
  - {human: [0, 3], robot: [base, thumb_mid], weight: 0.5}
  - {human: [0, 7], robot: [base, index_mid], weight: 0.5}
  - {human: [0, 11], robot: [base, middle_mid], weight: 0.5}
  - {human: [0, 15], robot: [base, ring_mid], weight: 0.5}
  - {human: [4, 8], robot: [thumb_tip, index_tip], weight: 2.0}
  - {human: [4, 12], robot: [thumb_tip, middle_tip], weight: 1.0}
