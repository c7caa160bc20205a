# The tutorial's search-and-rescue drone (exercise 2), mapped onto what ferrobot has.
name: Search-and-rescue drone (ground stand-in)
description: >-
  Patrols an area looking for survivors, confirms a find with its camera, and returns to base;
  safety (low battery, strong wind) always overrides the mission.
notes:
  - ferrobot has no aerial robot. The drone is a ground robot (the simulator's TurtleBot3-sized
    diff-drive) that searches the home world with its LiDAR and camera; the survivor is the blue
    cube, found from camera detections only (the world model starts empty).
  - The exercise's priority tree (safety Fallback before the mission Sequence) is
    specs/search_and_rescue.xml, ticked with scripted leaves; the battery reading drops below
    20 % on the third tick, and the tree returns to base instead of finishing the patrol.
robot:
  kind: mobile
  world: home
  seed: 1
  sensors:
    - {kind: lidar, rate_hz: 20}
    - {kind: camera, rate_hz: 20}
    - {kind: odometry}
perception:
  detectors: [colour-shape]
  camera: overhead
decision:
  framework: behavior-tree
  behavior_tree:
    file: search_and_rescue.xml
    mock:
      tick_period_ms: 1000
      max_ticks: 100
      default_status: SUCCESS
      nodes:
        WindTooStrong: {kind: Condition, status: FAILURE}
        BatteryBelow20Percent: {kind: Condition, steps: [FAILURE, FAILURE, SUCCESS]}
        LandImmediately: {kind: Action, status: SUCCESS}
        ReturnToBase: {kind: Action, status: SUCCESS}
        PatrolGrid: {kind: Action, running_ticks: 5, status: SUCCESS}
        HeatSignatureDetected: {kind: Condition, status: SUCCESS}
        ConfirmWithCamera: {kind: Action, status: SUCCESS}
        DropSupplyPackage: {kind: Action, status: SUCCESS}
        MarkLocation: {kind: Action, status: SUCCESS}
  tasks:
    - find the blue cube
    - go to the dock
planning:
  grid: astar
safety:
  max_speed_mps: 0.22
  min_clearance_m: 0.05
deployment:
  target: in-process
