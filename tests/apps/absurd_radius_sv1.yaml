# SV1 with an absurd radius (1e200 m) for the command-line tests: every command refuses it.
name: sv1
description: Thesis SV1 - actuated Dragon Skin 30 segment S1 with four tendons (Table II)
gravity: [0 m/s^2, 0 m/s^2, -9.81 m/s^2]
base:
  translation: [0 m, 0 m, 0 m]
  rotation: [1, 0, 0, 0]

segments:
  - name: S1
    rest_length: 95 mm
    radius: 1e200 m
    mass: 0.3405 kg            # silicone only; the platform is rigid_bodies[0]
    youngs_modulus: 0.367 MPa  # identified (Table II)
    poisson_ratio: 0.3         # manufacturer (Table II); data only
    damping: {eta: 0.854 s}    # Table II "0.854 Ns/m" read as Kelvin-Voigt eta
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
     current_limit: 648, speed_limit: 32 rpm, direction: 1}
  - {name: M2, id: 2, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 32 rpm, direction: 1}
  - {name: M3, id: 3, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 32 rpm, direction: 1}
  - {name: M4, id: 4, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 32 rpm, direction: 1}

imus:
  - {name: imu_S1, segment: S1, mount: [1, 0, 0, 0]}   # IMU axes = S1 tip frame

workspace:
  max_bending: 1.2 rad
  min_elongation: -15 mm
  max_elongation: 5 mm

quadrature_points: 8
