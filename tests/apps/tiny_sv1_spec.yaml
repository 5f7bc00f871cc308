# A short spec for the command-line tests (one controller, 0.5 s): robot sv1 on the torque path.
id: T
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 0.5
controllers:
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
