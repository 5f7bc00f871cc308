# A campaign that takes seconds (six 600 s cases of SV1, one after another with --jobs 1), for the
# signal test: SIGTERM arrives while a case runs.
id: LONG
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 600
controllers:
  - {label: "PD+ a", law: pdplus, kp: 21, kd: 1}
  - {label: "PD+ b", law: pdplus, kp: 20, kd: 1}
  - {label: "PD+ c", law: pdplus, kp: 19, kd: 1}
  - {label: "PD+ d", law: pdplus, kp: 18, kd: 1}
  - {label: "PD+ e", law: pdplus, kp: 17, kd: 1}
  - {label: "PD+ f", law: pdplus, kp: 16, kd: 1}
