#pragma once
// RobotDescription: the robot file (robots/*.yaml) as plain data, SI units, before validation.
// buildModel() (model.hpp) validates it and turns it into the constant Model.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"

namespace softshape {

/// Rigid transform given in a robot file: translation [m] and rotation (unit quaternion w,x,y,z).
struct RigidTransform {
  Vector3 translation{Vector3::Zero()};
  Quaternion rotation{Quaternion::Identity()};
  [[nodiscard]] Isometry3 isometry() const {
    Isometry3 T = Isometry3::Identity();
    T.linear() = rotation.normalized().toRotationMatrix();
    T.translation() = translation;
    return T;
  }
};

/// One PCC segment, configuration (Δx [rad], Δy [rad], δL [m]).
struct SegmentDescription {
  std::string name;
  double rest_length{};  ///< L0 [m], > 0
  double radius{};       ///< r [m], > 0 (area A = π r², second moment I = π r⁴/4)
  double
      mass{};  ///< silicone mass [kg], uniform in the material abscissa; platforms are rigid bodies
  double youngs_modulus{};    ///< E [Pa], > 0
  double poisson_ratio{0.5};  ///< ν [-]; documented only: no shear or torsion DoF in the Δ model
  /// Kelvin–Voigt damping time η [s]: D_i = η K_i. Exactly one of damping_eta / damping_diagonal.
  std::optional<double> damping_eta;
  /// Explicit damping diagonal (Δx, Δy, δL) in [N·m·s/rad, N·m·s/rad, N·s/m].
  std::optional<Vector3> damping_diagonal;
  /// Optional identified stiffness diagonal [N·m/rad, N·m/rad, N/m]; default E I/L0, E I/L0, E
  /// A/L0.
  std::optional<Vector3> stiffness_diagonal;
  std::array<bool, 3> frozen{false, false, false};  ///< coordinates held at 0 and left out of q
  bool actuated{false};                             ///< tendons end at this segment's tip
  /// Transform from the previous segment's tip frame (or the robot base) to this segment's base.
  RigidTransform mount;
};

/// A rigid body fixed in the tip frame of a segment (platform, mount, IMU, tip marker).
struct RigidBodyDescription {
  std::string name;
  int segment{-1};                   ///< index of the segment whose tip frame carries the body
  double mass{};                     ///< [kg], >= 0
  Vector3 com{Vector3::Zero()};      ///< centre of mass in the tip frame [m]
  Matrix3 inertia{Matrix3::Zero()};  ///< inertia about the CoM in tip-frame axes [kg·m²]
};

/// A tendon parallel to the backbone of `segment`, ending at its tip (docs/conventions.md).
struct TendonDescription {
  std::string name;
  int segment{-1};
  Eigen::Vector2d offset{Eigen::Vector2d::Zero()};  ///< (d_x, d_y) in the cross-section [m]
  double min_tension{0.0};                          ///< pretension F_min [N], >= 0
  int motor{-1};                                    ///< index into motors
};

/// A tendon motor (Dynamixel XH430-W350 by default values).
struct MotorDescription {
  std::string name;
  int id{1};                     ///< bus ID 0..252
  double spool_radius{};         ///< [m]
  double torque_constant{};      ///< output torque per current [N·m/A]
  double current_unit{2.69e-3};  ///< [A per LSB]
  int current_limit{648};        ///< [LSB]
  double speed_limit{};          ///< no-load output speed at the supply voltage [rad/s]
  double stall_torque{};         ///< stall torque at the supply voltage [N·m]; 0 = none given
  int direction{1};              ///< +1 or -1: sign of positive current that winds the tendon
};

/// An IMU fixed at a segment tip; `mount` rotates IMU axes into the tip frame (R_tip_imu).
struct ImuDescription {
  std::string name;
  int segment{-1};
  Quaternion mount{Quaternion::Identity()};
};

/// Workspace limits used by the reference solver and the safety supervisor.
struct WorkspaceLimits {
  double max_bending{1.5};       ///< |Δ| per segment [rad]
  double min_elongation{-0.02};  ///< δL lower bound [m]
  double max_elongation{0.02};   ///< δL upper bound [m]
};

/// The whole robot file.
struct RobotDescription {
  std::string name;
  std::string source;                ///< file it was read from ("built-in" otherwise), for messages
  Vector3 gravity{0.0, 0.0, -9.81};  ///< in the world frame [m/s²]
  RigidTransform base;               ///< world → robot base
  std::vector<SegmentDescription> segments;
  std::vector<RigidBodyDescription> rigid_bodies;
  std::vector<TendonDescription> tendons;
  std::vector<MotorDescription> motors;
  std::vector<ImuDescription> imus;
  WorkspaceLimits limits;
  int quadrature_points{8};  ///< Gauss–Legendre points per segment for M, C, G
};

}  // namespace softshape
