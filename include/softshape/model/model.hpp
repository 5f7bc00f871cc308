#pragma once
// Model: the constant, validated description of a PCC robot that every algorithm reads
// (docs/architecture.md). Built once from a RobotDescription by buildModel(); never changes
// afterwards.
//
// Coordinates: q = (q_1, …, q_N), q_i = (Δx_i [rad], Δy_i [rad], δL_i [m]) base to tip, frozen
// coordinates left out (docs/conventions.md).

#include <array>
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
  std::vector<int> coordinate_kind;        ///< 0 = Δx, 1 = Δy, 2 = δL for each q index
  /// Tendon Jacobian over q (nq × n_tendons): τ = J_T F with F ≥ 0 the tensions [N];
  /// column j = (d_xj, d_yj, −1) on tendon j's segment (docs/conventions.md).
  MatrixX tendon_jacobian;
  RobotDescription description;  ///< the validated source (tendons, motors, IMUs, limits)

  [[nodiscard]] int numActuated() const { return static_cast<int>(actuated_indices.size()); }
  [[nodiscard]] int numUnactuated() const { return static_cast<int>(unactuated_indices.size()); }
  /// Name of coordinate k, e.g. "S1.dx", "S2.dy", "S1.dL".
  [[nodiscard]] std::string coordinateName(int k) const;
};

/// Validates a description and builds the Model; the Error names the field, value and expectation.
[[nodiscard]] Expected<Model> buildModel(const RobotDescription& description);

/// Full q (nq) from per-segment (Δx, Δy, δL) triples, dropping frozen coordinates.
VectorX packCoordinates(const Model& model, const std::vector<Vector3>& per_segment);
/// Per-segment (Δx, Δy, δL) from q, frozen coordinates as 0.
std::vector<Vector3> unpackCoordinates(const Model& model, const ConstVectorRef& q);

}  // namespace softshape
