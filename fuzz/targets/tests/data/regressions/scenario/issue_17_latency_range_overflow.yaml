bounds: {min: [0, 0], max: [4, 3]}
randomization:
  latency_steps: [0, 18446744073709551615]
