# A spec whose target has 2 entries: sv1 has 3 actuated coordinates (refused before running).
id: T
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0]}
duration: 0.5
controllers:
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
