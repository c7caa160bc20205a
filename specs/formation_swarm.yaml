# The formation thesis's swarm: robots form a shape around a leader.
name: Formation swarm
description: >-
  Six TurtleBot-sized robots form a line around their leader, which assigns the slots and
  broadcasts them on a message bus; ORCA keeps the robots apart.
robot:
  kind: swarm
  count: 6
  seed: 0
decision:
  framework: leader-follower
  fsm:
    initial: listening
    transitions:
      - {from: listening, event: all_reported, to: moving}
      - {from: moving, event: slots_reached, to: monitoring}
      - {from: monitoring, event: follower_silent, to: moving}
      - {from: monitoring, event: formation_held, to: done}
    events: [all_reported, slots_reached, follower_silent, slots_reached, formation_held]
    expect_final: done
swarm:
  shape: line
  assignment: hungarian
  time_limit_s: 120
deployment:
  target: in-process
