# Vp on M1 (simulated SV1) — p of the polynomial saturation s_p (Table III: P-SatI-D s_p; the thesis runs it on SV1 only)
# Default gains: the thesis's tuned simulation gains, Table IV (M1); they were tuned for the
# thesis's MATLAB model, see docs/reproduction.md for how they behave on this project's model.
# Hardware gains of the thesis (Table VI, SV1), for reference only (tuned on the rig, not used here):
#   PD 9.5/0.6/-, PID 4.8/0.3/0.9, PD+ 1.5/0.6/-, PID+ 0.56/0.4/0.2, P-SatI-D s_t 0.75/0.4/0.2,
#   P-SatI-D s_p 0.75/0.4/0.3 (p = 2)  (K_P/K_D/K_I)
# Targets: actuated q_a = (dx_S1 [rad], dy_S1 [rad], dL_S1 [m]) (thesis eq. 24).
id: Vp
robot: sv1
targets: actuated
title: saturation exponent p of s_p(y) = y / (1 + |y|^p)^(1/p)
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 5.0
sweep: {kind: p, p: [1, 2, 3, 5, 10, 20]}
seed: 1
controllers:
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 15, kd: 1, ki: 11, p: 2}
