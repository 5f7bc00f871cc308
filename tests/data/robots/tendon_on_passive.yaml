# Rejected: the tendon ends at segment 1, which is passive (robot_file_test).
name: bad_tendon
gravity: [0 m/s^2, 0 m/s^2, -9.81 m/s^2]
segments:
  - {rest_length: 95 mm, radius: 32.5 mm, mass: 0.34 kg, youngs_modulus: 0.367 MPa,
     poisson_ratio: 0.3, damping: {eta: 0.854 s}, actuated: false}
  - {rest_length: 300 mm, radius: 32.5 mm, mass: 0.639 kg, youngs_modulus: 0.201 MPa,
     poisson_ratio: 0.3, damping: {eta: 0.191 s}, actuated: false}
motors:
  - {id: 1, spool_radius: 10 mm, torque_constant: 2.6 N*m/A, current_unit: 2.69 mA,
     current_limit: 648, speed_limit: 32 rpm, direction: 1}
workspace:
  max_bending: 1.2 rad
  min_elongation: -15 mm
  max_elongation: 5 mm
tendons:
  - offset: [20 mm, 20 mm]
    segment: 1
    min_tension: 0.5 N
    motor: 0
