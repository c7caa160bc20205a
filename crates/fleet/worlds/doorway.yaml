# Two rooms split by a wall with one door 0.42 m wide (one TurtleBot3 Burger at a time), two
# robots on each side: each is sent to the other room, so four robots cross one door both ways.
# `ferrobot bench fleet`'s doorway figure.
name: doorway
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [5.0, 4.0]}

obstacles:
  - {name: wall_south, shape: box, center: [2.5, 0.895], size: [0.12, 1.79], colour: grey}
  - {name: wall_north, shape: box, center: [2.5, 3.105], size: [0.12, 1.79], colour: grey}

robots:
  - name: west_a
    pose: [0.8, 1.3, 0.0]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360, range_max: 3.5}
  - name: west_b
    pose: [0.8, 2.7, 0.0]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360, range_max: 3.5}
  - name: east_a
    pose: [4.2, 1.3, 3.14159]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360, range_max: 3.5}
  - name: east_b
    pose: [4.2, 2.7, 3.14159]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360, range_max: 3.5}
