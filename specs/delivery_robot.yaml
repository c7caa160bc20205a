# The tutorial's delivery robot: pick up, navigate, deliver, and go to charge.
name: Delivery robot
description: >-
  Picks up a package, drives it to its destination and delivers it, then docks to charge.
notes:
  - The tutorial's tree (BatteryOK? → PickUp → Navigate → Deliver, else GoCharge) is what the
    task layer builds from the plain-language tasks, with recovery branches and the safety
    monitor between the skills and the wheels; the package is the red ball, its destination
    the red bin, the charger the dock.
robot:
  kind: mobile
  world: home
  seed: 1
  sensors:
    - {kind: lidar, rate_hz: 20}
    - {kind: odometry, rate_hz: 20}
    - {kind: imu}
perception:
  detectors: [ground-truth]
decision:
  framework: tasks
  tasks:
    - put the red ball in the red bin
    - go to the dock
planning:
  grid: astar
safety:
  max_speed_mps: 0.2
  max_accel_mps2: 1.0
  max_grip_force_n: 15
  task_time_limit_s: 300
deployment:
  target: in-process
