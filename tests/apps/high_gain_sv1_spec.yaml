# A spec for the command-line tests whose one case diverges: K_P = 1e6 on the ideal-torque path
# throws S1 beyond a full turn in the first hold. The divergence bound of the spec is far wider:
# the model's validity domain (docs/model.md §8) stops the run regardless.
id: H
robot: sv1
control_path: torque
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 0.5
divergence_angle: 10000
controllers:
  - {label: "PD", law: pd, kp: 1e6, kd: 1}
