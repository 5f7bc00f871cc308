# SV1 as the thesis's hardware results imply it: robots/sv1.yaml with an effective bending
# stiffness fitted to the rig, everything else unchanged. Format reference: robots/README.md.
#
# Why. With the thesis's hardware PD gains (Table VI: K_P = 9.5 N*m/rad, K_D = 0.6 N*m*s/rad) the
# rig kept a steady error of -3.83 % at q = (0.2 rad, 0, 0). At rest PD balances
# K_P (qbar - q) = K q + G(q), so at q = 0.2 * (1 - 0.0383) rad, with this model's gravity term
# G = -0.0173 N*m/rad there, K = (9.5 * 0.0383 * 0.2 + 0.0173) / 0.19234 = 0.4683 N*m/rad, where
# E I/L0 with Table II's E = 0.367 MPa gives 3.385 N*m/rad (7.2x stiffer). The nominal twin
# therefore keeps -26 % with these gains. tests/experiment/thesis_claims_test.cpp recomputes the
# fit from sv1's own model and checks this file against it.
# What is changed: the bending stiffness only (the axial stiffness stays E A/L0 = 1.282e4 N/m).
# The damping is kept at the nominal model's values (D = eta K with eta = 0.854 s and the nominal
# K: 2.891 N*m*s/rad, 2.891 N*m*s/rad, 1.0947e4 N*s/m), given explicitly so that it does not
# scale with the fitted stiffness. Whether the rig is softer, or its actuation chain (tendon
# routing, friction, torque constant) delivers less torque than the model assumes, the statics
# cannot tell: this variant puts the whole difference into K.
# Everything else (mass split, tendons, motors, IMU, workspace) as in robots/sv1.yaml.
name: sv1_rig
description: Thesis SV1 with the bending stiffness its hardware PD result implies (Table VI)
gravity: [0 m/s^2, 0 m/s^2, -9.81 m/s^2]
base:
  translation: [0 m, 0 m, 0 m]
  rotation: [1, 0, 0, 0]

segments:
  - name: S1
    rest_length: 95 mm
    radius: 32.5 mm
    mass: 0.3405 kg            # silicone only; the platform is rigid_bodies[0]
    youngs_modulus: 0.367 MPa  # identified (Table II)
    poisson_ratio: 0.3         # manufacturer (Table II); data only
    stiffness: [0.4683 N*m/rad, 0.4683 N*m/rad, 1.2819e4 N/m]  # fitted to Table VI's PD error
    damping: {diagonal: [2.891 N*m*s/rad, 2.891 N*m*s/rad, 1.0947e4 N*s/m]}  # sv1's eta K
    frozen: []
    actuated: true

rigid_bodies:
  - name: platform_S1          # aluminium platform, thin disc r = 32.5 mm, 0.543 kg - 0.3405 kg
    segment: S1
    mass: 0.2025 kg
    com: [0 m, 0 m, 0 m]
    inertia: [5.3473e-5 kg*m^2, 5.3473e-5 kg*m^2, 1.06945e-4 kg*m^2]
  - name: imu_S1               # BNO055 breakout as a point mass
    segment: S1
    mass: 3 g
    com: [0 m, 0 m, 0 m]
    inertia: [0 kg*m^2, 0 kg*m^2, 0 kg*m^2]

tendons:                       # quadrant layout, d = 20 mm (assumed)
  - {name: T1, segment: S1, offset: [20 mm, 20 mm], min_tension: 0.5 N, motor: M1}
  - {name: T2, segment: S1, offset: [20 mm, -20 mm], min_tension: 0.5 N, motor: M2}
  - {name: T3, segment: S1, offset: [-20 mm, 20 mm], min_tension: 0.5 N, motor: M3}
  - {name: T4, segment: S1, offset: [-20 mm, -20 mm], min_tension: 0.5 N, motor: M4}

motors:                        # Dynamixel XH430-W350
  - {name: M1, id: 1, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 30 rpm, stall_torque: 3.4 N*m,
     direction: 1}
  - {name: M2, id: 2, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 30 rpm, stall_torque: 3.4 N*m,
     direction: 1}
  - {name: M3, id: 3, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 30 rpm, stall_torque: 3.4 N*m,
     direction: 1}
  - {name: M4, id: 4, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 30 rpm, stall_torque: 3.4 N*m,
     direction: 1}

imus:
  - {name: imu_S1, segment: S1, mount: [1, 0, 0, 0]}   # IMU axes = S1 tip frame

workspace:
  max_bending: 1.2 rad
  min_elongation: -15 mm
  max_elongation: 5 mm

quadrature_points: 8
