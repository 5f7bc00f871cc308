# A small campaign for the CLI tests: SV1, two controllers, a robot-file grid × Monte-Carlo draws.
id: SMALL
title: small campaign (CLI tests)
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 1.5
seed: 5
controllers:
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
  - {label: "PID", law: pid, kp: 16, kd: 2, ki: 11}
campaign:
  grid:
    - {path: "plant.segments[0].youngs_modulus", values: [0.3e6, 0.367e6, 0.45e6]}
  random:
    - {path: mismatch.damping_scale, dist: lognormal, median: 1.0, sigma: 0.3}
    - {path: "controllers[*].kd", dist: uniform, low: 1.0, high: 2.0}
  draws: 2
  criteria: {steady_state_error: 2, overshoot: 5}
