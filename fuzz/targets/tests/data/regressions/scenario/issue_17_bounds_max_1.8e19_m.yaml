# The pick-and-sort room ("roomba" semd): a robot on a graph of yellow floor lines, coloured
# objects beside the nodes and bins of matching colours. Coordinates in metres, angles in radians.
name: pick_and_sort
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [4.2, 18446744073709551616.2]}

line_graph:
  width: 0.04
  nodes:
    - {name: n0, position: [0.6, 0.6]}
    - {name: n1, position: [2.1, 0.6]}
    - {name: n2, position: [3.6, 0.6]}
    - {name: n3, position: [0.6, 1.6]}
    - {name: n4, position: [2.1, 1.6]}
    - {name: n5, position: [3.6, 1.6]}
    - {name: n6, position: [0.6, 2.6]}
    - {name: n7, position: [2.1, 2.6]}
    - {name: n8, position: [3.6, 2.6]}
  edges:
    - [n0, n1]
    - [n1, n2]
    - [n3, n4]
    - [n4, n5]
    - [n6, n7]
    - [n7, n8]
    - [n0, n3]
    - [n3, n6]
    - [n1, n4]
    - [n4, n7]
    - [n2, n5]
    - [n5, n8]

# Two colours, two graspable types (ball, dumbbell) and a block that cannot be picked.
objects:
  - {name: red_ball, type: ball, colour: red, shape: circle, center: [3.85, 0.6], radius: 0.03, mass: 0.1, graspable: true}
  - {name: blue_ball, type: ball, colour: blue, shape: circle, center: [3.85, 2.6], radius: 0.03, mass: 0.1, graspable: true}
  - {name: red_dumbbell, type: dumbbell, colour: red, shape: box, center: [0.35, 2.6], size: [0.1, 0.04], mass: 0.3, graspable: true}
  - {name: blue_dumbbell, type: dumbbell, colour: blue, shape: box, center: [2.1, 2.85], size: [0.1, 0.04], mass: 0.3, graspable: true}
  - {name: green_block, type: cube, colour: green, shape: box, center: [2.1, 1.9], size: [0.12, 0.12], mass: 1.0, graspable: false}

bins:
  - {name: red_bin, colour: red, shape: box, center: [1.35, 0.2], size: [0.5, 0.3]}
  - {name: blue_bin, colour: blue, shape: box, center: [2.85, 2.95], size: [0.5, 0.3]}

obstacles:
  - {shape: box, center: [1.35, 1.1], size: [0.5, 0.3]}
  - {shape: circle, center: [2.85, 2.1], radius: 0.15}

robots:
  - name: burger
    pose: [0.6, 0.6, 0.0]
    drive: {preset: turtlebot3_burger, slip_std: 0.01}
    lidar: {beams: 360, range_max: 3.5, noise_std: 0.005}
    odometry: {linear_noise: 0.01, angular_noise: 0.02}
    imu: {gyro_noise_std: 0.002}
    camera: {kind: first_person, width: 64, height: 48, fov_deg: 62.2}
    arm: {links: [0.13, 0.12], mount: [0.05, 0.0], gripper_max_width: 0.07, payload: 0.5}
    # Visit every object's node and come home, following the yellow lines with PID.
    line_route: [n0, n1, n2, n5, n8, n7, n6, n3, n4, n1, n0]
    follow: {speed: 0.18, kp: 12.0, kd: 0.4}
