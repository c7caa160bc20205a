# The pick-and-sort ("roomba") project: follow floor lines, pick coloured objects, drop them in
# the bins of their colour, in an order learned by Q-learning.
name: Pick-and-sort robot
description: >-
  A robot on a graph of floor lines that picks up coloured objects and drops each in the bin of
  its colour; the order of pick-ups is learned with tabular Q-learning (value − distance).
robot:
  kind: mobile
  world: pick-and-sort
  seed: 0
  sensors:
    - {kind: lidar}
    - {kind: camera}
    - {kind: odometry}
perception:
  detectors: [ground-truth]
decision:
  framework: tasks
  tasks:
    - sort everything
planning:
  grid: astar
learning:
  algorithm: q-learning
  env: pick-and-sort
  steps: 20000
  eval_episodes: 10
safety:
  max_speed_mps: 0.22
deployment:
  target: in-process
