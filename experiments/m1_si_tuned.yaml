# SI on sv1 with gains tuned on the simulated robot by softshape 0.1.0 (git 23647dcc85bf):
#   softshape tune --robot sv1 --controller all --method both --optimizer neldermead --path stack --duration 5 --max-evals 80 --bound-factor 100 --initial-step 1 --w-ss 4 --w-ts 1 --w-os 0.5 --w-sat 1 --overshoot-bound 5 --saturation-bound 2 --out experiments/m1_si_tuned.yaml
# Tuning: thesis Algorithm 1 then NLopt neldermead, stack path, cost 4 |e_ss %| + 1 t_s [s] + 0.5 OS % + 1 saturated %,
# constraints overshoot <= 5 % and saturated <= 2 % of the control intervals
# (include/softshape/ident/tuning.hpp). The tuner's metrics of these gains:
#   PD            e_ss -12 %, t_s not settled, overshoot 0 %, saturated 1.8 % of 501 ticks (current 0, tension 0, speed 9)
#   PID           e_ss 0.00139 %, t_s 0.940 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
#   PD+           e_ss -0.256 %, t_s 0.794 s, overshoot 0 %, saturated 0.599 % of 501 ticks (current 0, tension 0, speed 3)
#   PID+          e_ss -0.000401 %, t_s 0.944 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
#   P-SatI-D s_t  e_ss 0.00103 %, t_s 0.948 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
#   P-SatI-D s_p  e_ss 0.00119 %, t_s 0.946 s, overshoot 0 %, saturated 0 % of 501 ticks (current 0, tension 0, speed 0)
# Run: softshape experiment experiments/m1_si_tuned.yaml --no-plots
id: "SI"
title: "single set-point (q = (0.2, 0, 0)), gains tuned by softshape tune (stack path)"
robot: "sv1"
targets: actuated
reference:
  - {time: 0, target: [0.2, 0, 0]}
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
  - {label: "PD", law: pd, kp: 24.32, kd: 0.001903}
  - {label: "PID", law: pid, kp: 11.83, kd: 0.006488, ki: 13.63}
  - {label: "PD+", law: pdplus, kp: 11.3, kd: 0.0005254}
  - {label: "PID+", law: pidplus, kp: 8.606, kd: 0.002617, ki: 0.1199}
  - {label: "P-SatI-D s_t", law: psatid-tanh, kp: 11.85, kd: 0.01648, ki: 13.96}
  - {label: "P-SatI-D s_p", law: psatid-poly, kp: 11.78, kd: 0.0158, ki: 13.96, p: 2}
