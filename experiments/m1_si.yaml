# SI on M1 (simulated SV1) — single set-point (Table III: all six controllers)
# Default gains: the thesis's tuned simulation gains, Table IV (M1); they were tuned for the
# thesis's MATLAB model, see docs/reproduction.md for how they behave on this project's model.
# Hardware gains of the thesis (Table VI, SV1), for reference only (tuned on the rig, not used here):
#   PD 9.5/0.6/-, PID 4.8/0.3/0.9, PD+ 1.5/0.6/-, PID+ 0.56/0.4/0.2, P-SatI-D s_t 0.75/0.4/0.2,
#   P-SatI-D s_p 0.75/0.4/0.3 (p = 2)  (K_P/K_D/K_I)
# Targets: actuated q_a = (dx_S1 [rad], dy_S1 [rad], dL_S1 [m]) (thesis eq. 24).
id: SI
robot: sv1
targets: actuated
title: single set-point (q = (0.2, 0, 0), the MG tuning goal)
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 10.0               # long enough to settle (docs/experiments.md "Durations")
control_rate: 100.0
snapshot_times: [0.0, 0.25, 0.5, 1.0, 5.0]
seed: 1
# The controller features of the thesis (§IV-D) on every controller: a deadband of 1 mrad on Δx, Δy
# and 0.05 mm on δL, and the integral's reset at the error's zero crossing (laws with an integral).
controller_defaults: {deadband: [1.0e-3, 1.0e-3, 5.0e-5], reset_integral: true}
variants:
  # Without the §IV-D features, on the 5 s records: run with --variant plain.
  plain: {duration: 5.0, controller_defaults: {deadband: 0, reset_integral: false}}
  # One feature at a time, on the 10 s record: the reset without a deadband, the deadband alone.
  no-deadband: {controller_defaults: {deadband: 0}}
  no-reset: {controller_defaults: {reset_integral: false}}
controllers:
  - {label: "PD", law: pd, kp: 32, kd: 3}
  - {label: "PID", law: pid, kp: 16, kd: 2, ki: 11}
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
  - {label: "PID+", law: pidplus, kp: 15, kd: 0.5, ki: 10}
  - {label: "P-SatI-D s_t", law: psatid-tanh, kp: 15, kd: 1, ki: 11}
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 15, kd: 1, ki: 11, p: 2}
