# VI on M2 (simulated SV2) — K_I varied -20 % ... +20 % in 9 levels (Table III: PID, PID+, both P-SatI-D)
# Default gains: the thesis's tuned simulation gains, Table V (M2); they were tuned for the
# thesis's MATLAB model, see docs/reproduction.md for how they behave on this project's model.
# Hardware gains of the thesis (Table VII, SV2), for reference only (tuned on the rig, not used here):
#   PD 2.4/0.5/-, PID 2.15/0.5/0.2, PD+ 0.57/0.1/-, PID+ 0.7/0.2/0.2, P-SatI-D s_t 1.1/0.3/0.5,
#   P-SatI-D s_p 0.55/0.2/0.5 (p = 2)  (K_P/K_D/K_I)
# Targets: passive q_u = (dx_S2, dy_S2) [rad] of the passive segment S2 (thesis eq. 25; dL_S2
# is frozen in the sv2 model); q_a of S1 is solved by the underactuated reference solver.
id: VI
robot: sv2
targets: passive
title: integral gain variation
reference:
  - {time: 0.0, target: [0.3, 0.0]}
duration: 10.0               # long enough to settle (docs/experiments.md "Durations")
sweep: {kind: ki, levels: [-0.20, -0.15, -0.10, -0.05, 0.0, 0.05, 0.10, 0.15, 0.20]}
seed: 1
# The controller features of the thesis (§IV-D) on every controller: a deadband of 1 mrad on Δx, Δy
# and 0.05 mm on δL, and the integral's reset at the error's zero crossing (laws with an integral).
controller_defaults: {deadband: [1.0e-3, 1.0e-3, 5.0e-5], reset_integral: true}
variants:
  # Without the §IV-D features, on the 5 s records: run with --variant plain.
  plain: {duration: 5.0, controller_defaults: {deadband: 0, reset_integral: false}}
controllers:
  - {label: "PID", law: pid, kp: 15, kd: 1, ki: 7}
  - {label: "PID+", law: pidplus, kp: 10, kd: 1, ki: 5}
  - {label: "P-SatI-D s_t", law: psatid-tanh, kp: 15, kd: 1, ki: 6}
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 15, kd: 1, ki: 6, p: 2}
