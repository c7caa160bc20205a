# An open field for swarms: 16 wandering TurtleBot3s and a few boulders in a 10 m x 10 m square.
name: open_field
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [10.0, 10.0]}

obstacles:
  - {shape: circle, center: [3.0, 3.0], radius: 0.4}
  - {shape: circle, center: [7.0, 6.5], radius: 0.5}
  - {shape: box, center: [5.0, 8.0], size: [1.2, 0.3], angle: 0.4}
  - {shape: polygon, points: [[6.5, 2.0], [7.5, 2.2], [7.0, 3.0]]}

robots:
  - {name: r00, colour: red, pose: [8.600, 5.000, 1.5708], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r01, colour: green, pose: [8.326, 6.378, 1.9635], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r02, colour: blue, pose: [7.546, 7.546, 2.3562], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r03, colour: orange, pose: [6.378, 8.326, 2.7489], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r04, colour: purple, pose: [5.000, 8.600, 3.1416], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r05, colour: cyan, pose: [3.622, 8.326, 3.5343], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r06, colour: magenta, pose: [2.454, 7.546, 3.9270], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r07, colour: brown, pose: [1.674, 6.378, 4.3197], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r08, colour: red, pose: [1.400, 5.000, 4.7124], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r09, colour: green, pose: [1.674, 3.622, 5.1051], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r10, colour: blue, pose: [2.454, 2.454, 5.4978], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r11, colour: orange, pose: [3.622, 1.674, 5.8905], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r12, colour: purple, pose: [5.000, 1.400, 6.2832], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r13, colour: cyan, pose: [6.378, 1.674, 6.6759], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r14, colour: magenta, pose: [7.546, 2.454, 7.0686], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}
  - {name: r15, colour: brown, pose: [8.326, 3.622, 7.4613], lidar: {beams: 40, noise_std: 0.01}, drive: {preset: turtlebot3_burger, slip_std: 0.02}, wander: true}

randomization:
  lidar_noise_std: [0.005, 0.02]
  slip_std: [0.0, 0.05]
  latency_steps: [0, 2]
