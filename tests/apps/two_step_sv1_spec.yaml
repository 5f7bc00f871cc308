# Two set-points for the command-line tests (one controller, 1.2 s): robot sv1 on the torque path.
id: T2
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
  - {time: 0.6, target: [-0.1, 0.1, 0.0]}
duration: 1.2
controllers:
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
