# The capstone's book-assistant robot: a UR5 that shelves books.
name: Book assistant
description: >-
  A manipulator at a table and a bookcase that picks up the book it is asked for and puts it on
  the shelf, under its own safety monitor.
notes:
  - Books are placed lying on the top board (the one open from above); pulling a standing book
    out of the shelf is not in this build.
robot:
  kind: arm
  world: bookshelf
  seed: 0
  sensors:
    - {kind: wrist-camera}
    - {kind: overhead-camera}
    - {kind: force-torque, rate_hz: 500}
perception:
  detectors: [ground-truth]
decision:
  framework: tasks
  tasks:
    - pick up the red book, then put it on the top shelf
planning:
  sampling: rrt-connect
safety:
  task_time_limit_s: 120
deployment:
  target: in-process
