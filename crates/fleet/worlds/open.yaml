# An open 10 m × 10 m floor with two boulders and one TurtleBot3 Burger that `fleet run --robots N`
# copies: room for the fleet's scale run (50 robots, 100 tasks).
name: open
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [10.0, 10.0]}
obstacles:
  - {name: boulder_a, shape: circle, center: [3.0, 3.0], radius: 0.4}
  - {name: boulder_b, shape: circle, center: [7.0, 6.5], radius: 0.5}
robots:
  - name: burger
    pose: [1.0, 1.0, 0.0]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360, range_max: 3.5}
