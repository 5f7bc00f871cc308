# SV1: the thesis's single actuated segment S1 (Table II), four tendons, one IMU.
# Format reference: robots/README.md. All physical quantities carry units; values are SI after parsing.
#
# Decisions (see also robots/sv2.yaml, which repeats S1 unchanged):
# - Mass split. Table II's S1 mass 0.543 kg over pi r^2 L0 = 3.152e-4 m^3 implies 1723 kg/m^3, far above
#   Dragon Skin 30 (about 1080 kg/m^3), so the measured mass includes the aluminium platform at S1's tip.
#   Silicone S1 = 1080 kg/m^3 * pi * (32.5 mm)^2 * 95 mm = 0.3405 kg (uniform along the backbone);
#   the rest, 0.543 - 0.3405 = 0.2025 kg, is the platform: a rigid thin disc (r = 32.5 mm) at S1's tip,
#   I = m r^2/4 about the in-plane axes and m r^2/2 about z. The BNO055 IMU (about 3 g) is taken as
#   not included in the measured 0.543 kg and is a separate point mass at the tip.
# - Damping. Table II gives a "damping coefficient [Ns/m]" of 0.854; a Kelvin-Voigt model needs a time
#   constant eta [s] with D = eta K (docs/model.md §7: Ns/m does not fit a (rad, rad, m)
#   diagonal). The identified number is taken as eta = 0.854 s.
# - Stiffness. K = diag(E I/L0, E I/L0, E A/L0) from E and r (I = pi r^4/4, A = pi r^2):
#   3.385 N*m/rad, 3.385 N*m/rad, 1.282e4 N/m. No identified stiffness override. nu = 0.3 (Table II,
#   manufacturer) is data only: the Delta model has no shear or torsion coordinate.
# - Tendons. The quadrant layout (+-d, +-d) with d = 20 mm: ASSUMED, the thesis gives no offset.
#   Pretension 0.5 N. One XH430-W350 per tendon, IDs 1..4.
# - Motors. XH430-W350 at the 12 V supply (ROBOTIS e-Manual; docs/actuators.md): torque constant
#   2.6 N*m/A (stall torque / stall current, 3.4 N*m / 1.3 A; calibrate on hardware), stall torque
#   3.4 N*m (the torque cap), no-load speed 30 rpm as speed_limit (the torque-speed line ends
#   there; the thesis's VI-A quotes 32 rpm as the motor's maximum velocity), current unit
#   2.69 mA/LSB, Current Limit 648 LSB (1.74 A, above the 12 V stall current), spool radius 10 mm
#   (ASSUMED), direction +1 (positive current winds).
# - The robot stands upright (base = world, gravity -z). Workspace |Delta| <= 1.2 rad,
#   dL in [-15 mm, +5 mm]. 8 Gauss-Legendre points per segment.
name: sv1
description: Thesis SV1 - actuated Dragon Skin 30 segment S1 with four tendons (Table II)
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
