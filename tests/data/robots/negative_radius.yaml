# Rejected: S2's radius is negative (robot_file_test BadFilesUnderTestDataNameTheirPath).
name: bad_radius
gravity: [0 m/s^2, 0 m/s^2, -9.81 m/s^2]
segments:
  - rest_length: 95 mm
    radius: 32.5 mm
    mass: 0.34 kg
    youngs_modulus: 0.367 MPa
    poisson_ratio: 0.3
    damping: {eta: 0.854 s}
    actuated: false
  - rest_length: 300 mm
    radius: -0.03 m
    mass: 0.639 kg
    youngs_modulus: 0.201 MPa
    poisson_ratio: 0.3
    damping: {eta: 0.191 s}
    actuated: false
workspace: {max_bending: 1.2 rad, min_elongation: -15 mm, max_elongation: 5 mm}
