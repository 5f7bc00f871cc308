# SI on sv2 with gains tuned on the simulated robot by softshape 0.1.0 (git 23647dcc85bf):
#   softshape tune --robot sv2 --controller all --method both --optimizer neldermead --path stack --duration 5 --max-evals 80 --bound-factor 100 --initial-step 1 --w-ss 4 --w-ts 1 --w-os 0.5 --w-sat 1 --overshoot-bound 5 --saturation-bound 2 --out experiments/m2_si_tuned.yaml
# Tuning: thesis Algorithm 1 then NLopt neldermead, stack path, cost 4 |e_ss %| + 1 t_s [s] + 0.5 OS % + 1 saturated %,
# constraints overshoot <= 5 % and saturated <= 2 % of the control intervals
# (include/softshape/ident/tuning.hpp). The tuner's metrics of these gains:
#   PD            e_ss -22.4 %, t_s not settled, overshoot 0 %, saturated 2 % of 501 ticks (current 0, tension 0, speed 10)
#   PID           e_ss 0.00143 %, t_s 1.918 s, overshoot 0 %, saturated 1.6 % of 501 ticks (current 0, tension 0, speed 8)
#   PD+           e_ss -0.681 %, t_s 2.187 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
#   PID+          e_ss -0.662 %, t_s 2.184 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
#   P-SatI-D s_t  e_ss 0.000258 %, t_s 2.032 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
#   P-SatI-D s_p  e_ss -0.000655 %, t_s 2.008 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
# Run: softshape experiment experiments/m2_si_tuned.yaml --no-plots
id: "SI"
title: "single set-point (q_u = (0.3, 0)), gains tuned by softshape tune (stack path)"
robot: "sv2"
targets: passive
reference:
  - {time: 0, target: [0.3, 0]}
duration: 5
control_rate: 100
integrator: rosenbrock
rtol: 1e-05
control_path: stack
motor_speed_limit: true
ideal_actuator: false
seed: 1
divergence_angle: 6
controllers:
  - {label: "PD", law: pd, kp: 6.798, kd: 0.0001212}
  - {label: "PID", law: pid, kp: 6.027, kd: 0.0001413, ki: 4.268}
  - {label: "PD+", law: pdplus, kp: 2.284, kd: 6.003e-05}
  - {label: "PID+", law: pidplus, kp: 2.284, kd: 0.0001378, ki: 0.001296}
  - {label: "P-SatI-D s_t", law: psatid-tanh, kp: 5.426, kd: 0.0002062, ki: 6.832}
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 5.55, kd: 0.0002182, ki: 7.017, p: 2}
