# The capstone's book assistant: a UR5 on a pedestal beside a table and a three-board bookcase.
# World frame: z up, x ahead of the arm, y to its left (REP-103); metres, radians, kilograms.
name: bookshelf
physics:
  dt_s: 0.002            # 500 Hz, the control rate
  solver_iterations: 8
arm:
  urdf: ur5
  base_xyz: [0.0, 0.0, 0.75]
  home: [0.0, -1.9, 1.9, -1.5708, -1.5708, 0.0]
gripper:
  stroke_m: 0.16
  max_force_n: 100
  pad_friction: 1.0
  mass_kg: 0.9
table:
  center_xy: [0.55, -0.25]
  size_m: [0.6, 0.5]
  height_m: 0.75
  friction: 0.5
shelf:
  center_xy: [0.35, 0.50]
  width_m: 0.8
  depth_m: 0.26
  levels_m: [0.40, 0.72, 1.04]
objects:
  # On the table, lying flat: thin, medium and thick books, a box and a cylinder.
  - { name: red book, kind: book, size_m: [0.015, 0.11, 0.17], colour: red, title: "Swarm Intelligence", on: { table: { xy: [0.42, -0.12], yaw: 0.0 } } }
  - { name: green book, kind: book, size_m: [0.035, 0.12, 0.19], colour: green, title: "Probabilistic Robotics", on: { table: { xy: [0.60, -0.10], yaw: 0.2 } } }
  - { name: blue book, kind: book, size_m: [0.06, 0.13, 0.21], colour: blue, title: "Planning Algorithms", on: { table: { xy: [0.52, -0.34], yaw: -0.3 } } }
  - { name: yellow box, kind: box, size_m: [0.06, 0.08, 0.10], colour: yellow, on: { table: { xy: [0.32, -0.36] } } }
  - { name: orange cylinder, kind: cylinder, size_m: [0.07, 0.07, 0.12], colour: orange, on: { table: { xy: [0.30, -0.25] } } }
  # Standing spine-out on the shelves, with gaps between them.
  - { name: purple book, kind: book, size_m: [0.04, 0.16, 0.24], colour: purple, title: "Modern Robotics", on: { shelf: { level: 0, x: 0.10 } } }
  - { name: cyan book, kind: book, size_m: [0.03, 0.15, 0.22], colour: cyan, title: "Reinforcement Learning", on: { shelf: { level: 0, x: 0.20 } } }
  - { name: brown book, kind: book, size_m: [0.05, 0.17, 0.26], colour: brown, title: "Robot Vision", on: { shelf: { level: 1, x: 0.30 } } }
  - { name: white book, kind: book, size_m: [0.02, 0.14, 0.20], colour: white, title: "Behavior Trees in Robotics", on: { shelf: { level: 1, x: 0.42 } } }
  - { name: black book, kind: book, size_m: [0.045, 0.15, 0.23], colour: black, title: "Multi-Robot Systems", on: { shelf: { level: 2, x: 0.55 } } }
randomize:
  friction: 0.0
  mass: 0.0
  position_m: 0.0
