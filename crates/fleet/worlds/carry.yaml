# Cooperative transport (`ferrobot fleet carry`): two rooms split by a wall with one door
# 0.6 m wide, the living room west and the kitchen east. robot_0 and robot_1 hold the two ends
# of a 1.5 m beam (the beam lies between them, 1.5 m centre to centre, robot_0 at its east
# end); the door is off the beam's line, so the pair has to turn, shift and turn back to take
# it lengthwise through the door.
name: carry
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [4.6, 2.8]}

obstacles:
  - {name: wall_south, shape: box, center: [2.3, 0.45], size: [0.12, 0.9], colour: grey}
  - {name: wall_north, shape: box, center: [2.3, 2.15], size: [0.12, 1.3], colour: grey}

line_graph:
  width: 0.04
  nodes:
    - {name: living_room, position: [1.3, 1.6]}
    - {name: door, position: [2.3, 1.2]}
    - {name: kitchen, position: [3.3, 1.2]}
  edges:
    - [living_room, door]
    - [door, kitchen]

robots:
  - name: robot_0
    pose: [2.05, 1.6, 0.0]
    drive: {preset: turtlebot3_burger, slip_std: 0.0}
    lidar: {beams: 72, range_max: 3.5, noise_std: 0.005}
  - name: robot_1
    pose: [0.55, 1.6, 0.0]
    drive: {preset: turtlebot3_burger, slip_std: 0.0}
    lidar: {beams: 72, range_max: 3.5, noise_std: 0.005}
