# Kinova Jaco three-finger hand: the robot thumb, index and "pinky" follow the human thumb,
# index and middle finger (the middle finger opposes the thumb in a human grasp).
# Eq. 1 terms: thumb -> finger distances carry the grasp; a robot pinch spans about twice a human
# one (Jaco: 0.20 m open vs. a human's 0.10 m), hence their own alpha. The wrist -> tip
# vectors (robot: base -> tip) keep the fingers' direction, lightly weighted.
name: jaco_three_finger
description: thumb-tip distances (alpha 2) and wrist->tip vectors; human middle -> robot pinky
alpha: 1.1              # robot hand length / human hand length, for the wrist -> tip vectors
beta: 1.0e-4            # [m^2 / rad^2] smoothness weight on |q - q_prev|^2
# robot hand frame (+x out of the palm, +z to the fingertips) from the human palm frame
# (+x wrist -> middle MCP, +z out of the palm, +y to the little finger of a right hand).
robot_R_human: [[0, 0, 1], [0, -1, 0], [1, 0, 0]]
max_iterations: 30
tolerance: 1.0e-4       # [rad] stop when no joint moves more
cost_tolerance: 1.0e-3  # ... or the cost falls by less than this fraction (1e-4: 40 % more iterations, the same error on the hand video)
vectors:
  - {human: [4, 8], robot: [thumb_tip, index_tip], kind: distance, alpha: 2.0, weight: 2.0}
  - {human: [4, 12], robot: [thumb_tip, pinky_tip], kind: distance, alpha: 2.0, weight: 2.0}
  - {human: [0, 4], robot: [base, thumb_tip], weight: 0.3}
  - {human: [0, 8], robot: [base, index_tip], weight: 0.3}
  - {human: [0, 12], robot: [base, pinky_tip], weight: 0.3}
