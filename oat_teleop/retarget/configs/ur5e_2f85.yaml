# UR5e + Robotiq 2F-85 (parallel-jaw gripper): one joint, one scalar to match.
# With alpha 1 and offset -0.02 m a human pinch closer than 2 cm closes the jaws and a thumb-index
# spread of ~10.5 cm opens an 85 mm gripper fully.
name: ur5e_2f85
description: thumb-index distance -> pad gap
alpha: 1.0
beta: 1.0e-4            # [m^2 / unit(q)^2] smoothness weight on |q - q_prev|^2
# robot hand frame (+x out of the palm, +z to the fingertips) from the human palm frame
# (+x wrist -> middle MCP, +z out of the palm, +y to the little finger of a right hand).
robot_R_human: [[0, 0, 1], [0, -1, 0], [1, 0, 0]]
max_iterations: 20
tolerance: 1.0e-4       # [rad or m] stop when no joint moves more
cost_tolerance: 1.0e-3  # ... or the cost falls by less than this fraction (1e-4: 40 % more iterations, the same error on the hand video)
vectors:
  - {human: [4, 8], robot: [right_pad, left_pad], kind: distance, offset: -0.02}
