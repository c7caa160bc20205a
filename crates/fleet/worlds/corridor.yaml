# Two rooms joined by a corridor one robot wide (0.40 m for TurtleBot3 Burgers of 0.21 m), 2 m
# long: two robots sent through it from either end meet head-on unless one waits. The fleet's
# deadlock test and `ferrobot bench fleet`'s corridor figure.
name: corridor
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [5.0, 3.0]}

obstacles:
  - {name: wall_north, shape: box, center: [2.5, 2.35], size: [2.0, 1.3], colour: grey}
  - {name: wall_south, shape: box, center: [2.5, 0.65], size: [2.0, 1.3], colour: grey}

robots:
  - name: west
    pose: [0.6, 1.5, 0.0]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360, range_max: 3.5}
  - name: east
    pose: [4.4, 1.5, 3.14159]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360, range_max: 3.5}
