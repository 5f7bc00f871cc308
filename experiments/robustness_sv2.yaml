# Robustness of the thesis's six controllers on SV2 (M2) when the model is wrong: the plant's
# stiffness, damping, masses and tendon offsets drawn around the controller's nominal model, and
# IMU noise on what the controller sees. Stack path (sensors → estimator → controller → tendon
# allocation → XH430-W350 currents): the tendon offsets act only there. Gains: the thesis's
# simulation gains (Table V), features of §IV-D on (as experiments/m2_si.yaml).
#   softshape experiment experiments/robustness_sv2.yaml --no-plots            # 240 cases
#   softshape experiment experiments/robustness_sv2.yaml --draws 2000 --mpi    # a bigger study
# SV1 (M1): experiments/robustness.yaml. docs/reproduction.md §8 reads the results.
id: ROBUST2
robot: sv2
targets: passive
title: robustness to model mismatch and sensor noise (SV2, stack path)
reference:
  - {time: 0.0, target: [0.3, 0.0]}  # q_u of the passive S2
duration: 5.0                # the thesis's 5 s records
control_rate: 100.0
control_path: stack
seed: 1
controller_defaults: {deadband: [1.0e-3, 1.0e-3, 5.0e-5], reset_integral: true}
controllers:
  - {label: "PD", law: pd, kp: 52, kd: 3}
  - {label: "PID", law: pid, kp: 15, kd: 1, ki: 7}
  - {label: "PD+", law: pdplus, kp: 47, kd: 2}
  - {label: "PID+", law: pidplus, kp: 10, kd: 1, ki: 5}
  - {label: "P-SatI-D s_t", law: psatid-tanh, kp: 15, kd: 1, ki: 6}
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 15, kd: 1, ki: 6, p: 2}
campaign:
  random:
    # Plant K and D × a log-normal factor (median 1: as likely halved as doubled at sigma = ln 2).
    - {path: mismatch.stiffness_scale, dist: lognormal, median: 1.0, sigma: 0.2}
    - {path: mismatch.damping_scale, dist: lognormal, median: 1.0, sigma: 0.3}
    # Masses and inertias ± 10 % (1 sigma), kept in [0.7, 1.3].
    - {path: mismatch.mass_scale, dist: truncated_normal, mean: 1.0, std: 0.1, low: 0.7, high: 1.3}
    # Tendon moment arms ± 10 % around the assumed 20 mm.
    - {path: mismatch.tendon_offset_scale, dist: uniform, low: 0.9, high: 1.1}
    # White IMU orientation noise [rad], up to about the BNO055's 1-2 mrad.
    - {path: noise.angle_std, dist: uniform, low: 0.0, high: 2.0e-3}
  draws: 40
  # The thesis's bounds (§VI: steady error within 10 %); settled in the ±2 % band within 4 s (the
  # slowest settling of the thesis's hardware Tables VI-VII, 3.95 s, rounded up); overshoot at
  # most 10 % (above the largest hardware overshoot, 7.01 %).
  criteria: {steady_state_error: 10, overshoot: 10, settling_time: 4, settled: true}
