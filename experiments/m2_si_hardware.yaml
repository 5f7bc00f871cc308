# SI on SV2 with the thesis's hardware gains (Table VII, tuned on the real rig) — the gains
# `softshape run` uses by default. Meant for the rig backends, on the rig's control path:
#   softshape experiment experiments/m2_si_hardware.yaml --backend virtual    # emulated rig
#   softshape experiment experiments/m2_si_hardware.yaml --backend devices --rig rig.yaml
# and on the simulated robot (the default backend) to compare the twin with Table VII.
# Targets: passive q_u = (dx_S2, dy_S2) [rad]; q_a of S1 is solved by the underactuated
# reference solver (thesis eq. 25).
id: SI
robot: sv2
targets: passive
title: single set-point (q_u = (0.3, 0)), hardware gains (Table VII)
reference:
  - {time: 0.0, target: [0.3, 0.0]}
duration: 10.0               # long enough to settle (docs/experiments.md "Durations")
control_rate: 100.0
control_path: stack
seed: 1
# The controller features of the thesis (§IV-D) on every controller: a deadband of 1 mrad on Δx, Δy
# and 0.05 mm on δL, and the integral's reset at the error's zero crossing (laws with an integral).
controller_defaults: {deadband: [1.0e-3, 1.0e-3, 5.0e-5], reset_integral: true}
variants:
  # Without the §IV-D features, on the 5 s records: run with --variant plain.
  plain: {duration: 5.0, controller_defaults: {deadband: 0, reset_integral: false}}
controllers:
  - {label: "PD", law: pd, kp: 2.4, kd: 0.5}
  - {label: "PID", law: pid, kp: 2.15, kd: 0.5, ki: 0.2}
  - {label: "PD+", law: pdplus, kp: 0.57, kd: 0.1}
  - {label: "PID+", law: pidplus, kp: 0.7, kd: 0.2, ki: 0.2}
  - {label: "P-SatI-D s_t", law: psatid-tanh, kp: 1.1, kd: 0.3, ki: 0.5}
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 0.55, kd: 0.2, ki: 0.5, p: 2}
