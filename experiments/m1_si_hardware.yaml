# SI on SV1 with the thesis's hardware gains (Table VI, tuned on the real rig) — the gains
# `softshape run` uses by default. Meant for the rig backends, on the rig's control path:
#   softshape experiment experiments/m1_si_hardware.yaml --backend virtual    # emulated rig
#   softshape experiment experiments/m1_si_hardware.yaml --backend devices --rig rig.yaml
# and on the simulated robot (the default backend) to compare the twin with Table VI.
# Targets: actuated q_a = (dx_S1 [rad], dy_S1 [rad], dL_S1 [m]) (thesis eq. 24).
id: SI
robot: sv1
targets: actuated
title: single set-point (q = (0.2, 0, 0)), hardware gains (Table VI)
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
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
  - {label: "PD", law: pd, kp: 9.5, kd: 0.6}
  - {label: "PID", law: pid, kp: 4.8, kd: 0.3, ki: 0.9}
  - {label: "PD+", law: pdplus, kp: 1.5, kd: 0.6}
  - {label: "PID+", law: pidplus, kp: 0.56, kd: 0.4, ki: 0.2}
  - {label: "P-SatI-D s_t", law: psatid-tanh, kp: 0.75, kd: 0.4, ki: 0.2}
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 0.75, kd: 0.4, ki: 0.3, p: 2}
