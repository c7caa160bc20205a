# ferrobot-task's default world: a 6 m × 4.5 m room split by an internal wall with a gap at
# each end (two routes between the halves, so a blocked corridor can be driven round), a table,
# a pillar and a shelf; objects of four colours and four types (a blue cube among them, for
# perception's "find the blue cube") plus a crate that cannot be
# lifted; a bin per colour; floor lines; named places (line-graph nodes without edges): the
# dock, the shelf, the kitchen and the door. Coordinates in metres, angles in radians.
name: home
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [6.0, 4.5]}

obstacles:
  - {name: wall, shape: box, center: [3.0, 2.4], size: [0.12, 2.0], colour: grey}      # internal wall
  - {name: table, shape: box, center: [1.3, 3.5], size: [0.8, 0.5], colour: brown}
  - {name: pillar, shape: circle, center: [4.6, 1.5], radius: 0.15, colour: grey}
  - {name: shelf, shape: box, center: [5.85, 3.0], size: [0.3, 0.8], colour: brown}

objects:
  - {name: red_ball, type: ball, colour: red, shape: circle, center: [1.8, 1.6], radius: 0.03, mass: 0.1, graspable: true}
  - {name: blue_ball, type: ball, colour: blue, shape: circle, center: [4.2, 3.0], radius: 0.03, mass: 0.1, graspable: true}
  - {name: green_cube, type: cube, colour: green, shape: box, center: [2.2, 2.6], size: [0.05, 0.05], mass: 0.2, graspable: true}
  - {name: yellow_dumbbell, type: dumbbell, colour: yellow, shape: box, center: [5.1, 2.1], size: [0.1, 0.04], mass: 0.3, graspable: true}
  - {name: blue_book, type: book, colour: blue, shape: box, center: [1.0, 2.5], size: [0.15, 0.05], mass: 0.3, graspable: true}
  - {name: red_cube, type: cube, colour: red, shape: box, center: [3.9, 1.6], size: [0.05, 0.05], mass: 0.2, graspable: true}
  - {name: blue_cube, type: cube, colour: blue, shape: box, center: [4.4, 3.45], size: [0.05, 0.05], mass: 0.2, graspable: true}
  - {name: crate, type: crate, colour: brown, shape: box, center: [2.0, 0.45], size: [0.3, 0.3], mass: 8.0, graspable: false}

bins:
  - {name: red_bin, colour: red, shape: box, center: [0.45, 0.35], size: [0.5, 0.4]}
  - {name: blue_bin, colour: blue, shape: box, center: [5.55, 0.35], size: [0.5, 0.4]}
  - {name: green_bin, colour: green, shape: box, center: [4.2, 4.15], size: [0.5, 0.4]}
  - {name: yellow_bin, colour: yellow, shape: box, center: [0.45, 4.15], size: [0.5, 0.4]}

line_graph:
  width: 0.04
  nodes:
    - {name: n0, position: [0.9, 0.9]}
    - {name: n1, position: [3.0, 0.9]}
    - {name: n2, position: [5.1, 0.9]}
    - {name: n3, position: [5.1, 3.9]}
    - {name: n4, position: [3.0, 3.9]}
    - {name: n5, position: [0.9, 2.0]}
    - {name: dock, position: [0.35, 2.0]}
    - {name: shelf, position: [5.45, 3.0]}
    - {name: kitchen, position: [4.6, 2.6]}
    - {name: door, position: [3.0, 4.1]}
  edges:
    - [n0, n1]
    - [n1, n2]
    - [n2, n3]
    - [n3, n4]
    - [n0, n5]

robots:
  - name: burger
    pose: [0.9, 0.9, 0.0]
    drive: {preset: turtlebot3_burger, slip_std: 0.005}
    lidar: {beams: 360, range_max: 3.5, noise_std: 0.005}
    odometry: {linear_noise: 0.01, angular_noise: 0.02}
    camera: {kind: first_person, width: 64, height: 48, fov_deg: 62.2}
    arm: {links: [0.13, 0.12], mount: [0.05, 0.0], gripper_max_width: 0.07, payload: 0.5}
