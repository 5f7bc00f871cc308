#pragma once
// Model: the constant, validated description of a PCC robot that every algorithm reads
// (docs/architecture.md). Built once from a RobotDescription by buildModel(); never changes
// afterwards.
//
// Coordinates: q = (q_1, …, q_N), q_i = (Δx_i [rad], Δy_i [rad], δL_i [m]) base to tip, frozen
// coordinates left out (docs/conventions.md).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/description.hpp"

namespace softshape {

/// One PCC segment as the algorithms see it.
struct SegmentModel {
  std::string name;
  double rest_length{};  ///< L0 [m]
  double radius{};       ///< r [m]
  double mass{};         ///< silicone mass [kg], uniform in σ = s/L0
  /// Cross-section rotational inertia per unit mass expressed as two director weights:
  /// m r²/4 on each of the material directors e_x, e_y (docs/model.md §2).
  double director_weight{};                ///< m r²/4 [kg·m²]
  double youngs_modulus{};                 ///< E [Pa] as given in the robot file
  double damping_eta{};                    ///< Kelvin–Voigt time η [s] (0 with explicit damping)
  Vector3 stiffness{Vector3::Zero()};      ///< diag K_i [N·m/rad, N·m/rad, N/m]
  Vector3 damping{Vector3::Zero()};        ///< diag D_i [N·m·s/rad, N·m·s/rad, N·s/m]
  std::array<int, 3> q_index{-1, -1, -1};  ///< index of (Δx, Δy, δL) in q; −1 when frozen
  int first_index{0};                      ///< first index in q of this segment's coordinates
  int num_coordinates{0};                  ///< 0…3 unfrozen coordinates
  bool actuated{false};
  Isometry3 mount{Isometry3::Identity()};  ///< previous tip frame → this segment's base frame
};

/// A rigid body fixed in a segment's tip frame; its rotational inertia is represented by up to
/// three weighted directors (columns of `directors`, weights = principal second moments).
struct RigidBodyModel {
  std::string name;
  int segment{-1};
  double mass{};
  Vector3 com{Vector3::Zero()};            ///< in the tip frame [m]
  Matrix3 directors{Matrix3::Identity()};  ///< unit directors in the tip frame (columns)
  Vector3 director_weights{
      Vector3::Zero()};  ///< second moments Σ m r_a² along each director [kg·m²]
};

/// Which of a segment's three coordinates a q index is.
enum class CoordinateKind : std::uint8_t {
  kBendX = 0,      ///< Δx [rad]
  kBendY = 1,      ///< Δy [rad]
  kElongation = 2  ///< δL [m]
};
/// True for the bending angles Δx, Δy [rad]; false for the elongation δL [m].
[[nodiscard]] constexpr bool isAngle(CoordinateKind kind) noexcept {
  return kind != CoordinateKind::kElongation;
}

/// A tendon parallel to the backbone of `segment`, ending at its tip; its tension F >= 0 gives
/// τ = F·(d_x, d_y, −1) on that segment (docs/conventions.md "Tendons").
struct TendonModel {
  std::string name;
  int segment{-1};
  Eigen::Vector2d offset{Eigen::Vector2d::Zero()};  ///< (d_x, d_y) in the cross-section [m]
  double min_tension{0.0};                          ///< pretension F_min [N], >= 0
  int motor{-1};                                    ///< index into Model::motors, −1 = none
};

/// The motor that drives one tendon: the one motor model of softshape (current LSB ↔ A ↔ spool
/// torque ↔ tendon tension, actuation/motor_current.hpp). `direction` is the only sign between
/// device units and tendon pull anywhere in softshape.
struct MotorModel {
  std::string name;
  int id{1};                     ///< bus ID 0..252
  double spool_radius{};         ///< r_spool [m], > 0
  double torque_constant{};      ///< k_t, output torque per current [N·m/A], > 0
  double current_unit{2.69e-3};  ///< [A per LSB], > 0
  int current_limit{648};        ///< |goal current| limit [LSB], > 0
  /// No-load output speed ω₀ at the supply voltage [rad/s], >= 0 (0 = none): the end of the
  /// torque–speed line (actuation/motor_current.hpp availableTorque).
  double speed_limit{};
  /// Stall torque τ_stall at the supply voltage [N·m], >= 0: the output torque cap and the start
  /// of the torque–speed line. 0 = k_t · current_limit · current_unit (the device limit only).
  double stall_torque{};
  int direction{1};  ///< +1 or −1: sign of the device current that winds the tendon
  int tendon{-1};    ///< index into Model::tendons of the tendon it winds, −1 = none
};

/// An IMU fixed at a segment tip; `mount` rotates IMU axes into the tip frame (R_tip_imu).
struct ImuSite {
  std::string name;
  int segment{-1};
  Quaternion mount{Quaternion::Identity()};
};

/// The constant robot model.
struct Model {
  std::string name;
  int nq{0};  ///< number of generalised coordinates
  int num_segments{0};
  std::vector<SegmentModel> segments;
  std::vector<RigidBodyModel> bodies;
  Vector3 gravity{0.0, 0.0, -9.81};        ///< in the world frame [m/s²]
  Isometry3 base{Isometry3::Identity()};   ///< world → robot base
  std::vector<double> quadrature_nodes;    ///< Gauss–Legendre σ_g on [0, 1]
  std::vector<double> quadrature_weights;  ///< weights, Σ = 1
  VectorX stiffness;                       ///< diag K over q (nq)
  VectorX damping;                         ///< diag D over q (nq)
  std::vector<int> actuated_indices;       ///< q indices of coordinates of actuated segments (q_a)
  std::vector<int> unactuated_indices;     ///< q indices of coordinates of passive segments (q_u)
  std::vector<int> coordinate_segment;     ///< segment of each q index
  std::vector<CoordinateKind> coordinate_kind;  ///< Δx, Δy or δL for each q index
  /// Tendon Jacobian over q (nq × n_tendons): τ = J_T F with F ≥ 0 the tensions [N];
  /// column j = (d_xj, d_yj, −1) on tendon j's segment (docs/conventions.md).
  MatrixX tendon_jacobian;
  std::vector<TendonModel> tendons;  ///< in robot-file order (columns of tendon_jacobian)
  std::vector<MotorModel> motors;    ///< in robot-file order (validated, one tendon each)
  std::vector<ImuSite> imus;         ///< in robot-file order
  WorkspaceLimits limits;            ///< used by the reference solver and the safety supervisor
  std::string source;                ///< the robot file it came from ("built-in" otherwise)
  /// The parsed robot file this Model was built from. Read only by the model module (robot-file
  /// export, identification of E per segment); every other module uses the typed fields above.
  RobotDescription description;

  [[nodiscard]] int numActuated() const { return static_cast<int>(actuated_indices.size()); }
  [[nodiscard]] int numUnactuated() const { return static_cast<int>(unactuated_indices.size()); }
  /// Name of coordinate k, e.g. "S1.dx", "S2.dy", "S1.dL".
  [[nodiscard]] std::string coordinateName(int k) const;
  [[nodiscard]] CoordinateKind coordinateKind(int k) const {
    return coordinate_kind[static_cast<std::size_t>(k)];
  }
  /// True when coordinate k is a bending angle [rad], false for an elongation [m].
  [[nodiscard]] bool isAngle(int k) const { return softshape::isAngle(coordinateKind(k)); }
  [[nodiscard]] int numTendons() const { return static_cast<int>(tendons.size()); }
  [[nodiscard]] int numMotors() const { return static_cast<int>(motors.size()); }
  [[nodiscard]] int numImus() const { return static_cast<int>(imus.size()); }
};

/// Validates a description and builds the Model; the Error names the field, value and expectation.
[[nodiscard]] Expected<Model> buildModel(const RobotDescription& description);

/// Full q (nq) from per-segment (Δx, Δy, δL) triples, dropping frozen coordinates.
VectorX packCoordinates(const Model& model, const std::vector<Vector3>& per_segment);
/// Per-segment (Δx, Δy, δL) from q, frozen coordinates as 0.
std::vector<Vector3> unpackCoordinates(const Model& model, const ConstVectorRef& q);

}  // namespace softshape
