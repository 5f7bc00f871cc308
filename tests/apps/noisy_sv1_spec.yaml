# A short one-controller spec with sensor noise for the command-line tests (0.5 s, robot sv1): the
# noise makes the log depend on the case's seed, so `simulate --spec` and `experiment` must derive
# the same one (tests/apps/simulate_matches_experiment.sh).
id: N
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 0.5
noise: {angle_std: 0.001, length_std: 0.00001}
seed: 7
controllers:
  - {label: "PID+", law: pidplus, kp: 21, kd: 1, ki: 5}
