#pragma once
// Data: every mutable buffer the algorithms use for one Model, sized at construction
// (docs/architecture.md). One Data per thread; algorithms write their results here and never
// allocate.

#include <Eigen/Core>
#include <vector>

#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

struct Data {
  explicit Data(const Model& model);

  int nq{0};

  // --- kinematics (forwardKinematics, computeDynamicsTerms) ---
  std::vector<Isometry3>
      segment_base;  ///< world pose of each segment's base frame (after its mount)
  std::vector<Isometry3> segment_tip;          ///< world pose of each segment's tip frame
  std::vector<Vector3> base_angular_velocity;  ///< ω of each base frame, world [rad/s]
  std::vector<Vector3> base_linear_velocity;   ///< velocity of each base origin, world [m/s]
  std::vector<Vector3> tip_angular_velocity;   ///< ω of each tip frame, world [rad/s]
  std::vector<Vector3> tip_linear_velocity;    ///< velocity of each tip origin, world [m/s]
  /// Spatial columns at the world origin (3 × nq): a point p rigidly attached beyond the tip of
  /// coordinate a's segment moves as ∂p/∂q_a = col_v.col(a) + col_w.col(a) × p.
  Matrix3X col_w;
  Matrix3X col_v;
  Matrix3X col_w_rate;  ///< d/dt of col_w along q̇ (forwardKinematics and the C-matrix path only;
                        ///< forwardDynamics' C q̇ path leaves it as it was)
  Matrix3X col_v_rate;  ///< d/dt of col_v along q̇ (as col_w_rate)

  // --- dynamics (computeDynamicsTerms, forwardDynamics, inverseDynamics) ---
  MatrixX M;                ///< mass matrix (nq × nq) [SI per coordinate pair]
  MatrixX C;                ///< Coriolis/centrifugal matrix from the Christoffel symbols (nq × nq)
  VectorX G;                ///< gravity generalised force ∂U_g/∂q (nq)
  VectorX Kq;               ///< elastic force K q (nq)
  VectorX Dv;               ///< damping force D q̇ (nq)
  VectorX Cv;               ///< C(q, q̇) q̇ (nq)
  VectorX qdd;              ///< output of forwardDynamics (nq)
  VectorX tau;              ///< output of inverseDynamics (nq)
  double kinetic_energy{};  ///< T = ½ q̇ᵀ M q̇ [J] (computeDynamicsTerms, computeMechanicalEnergy)
  double gravity_energy{};  ///< U_g = −Σ m gᵀ p [J]
  double elastic_energy{};  ///< U_e = ½ qᵀ K q [J] (as kinetic_energy)
  /// Cholesky factor L of M = L Lᵀ in the lower triangle (forwardDynamics, velocityJacobian; the
  /// strict upper triangle holds M's entries)
  MatrixX M_factor;

  // --- scratch, private to the algorithms ---
  /// Per-segment inertia sums (Gauss-point mass, then rigid bodies at its tip), world frame.
  Eigen::Matrix<double, 50, Eigen::Dynamic> segment_inertia;
  /// Per-coordinate projections of a segment's own mass onto its Jacobian columns and rates.
  Eigen::Matrix<double, 15, Eigen::Dynamic> coordinate_terms;
  /// Per-segment force Σ dm p̈ and moment Σ dm p × p̈ (+ directors) of the velocity-product
  /// accelerations (q̈ = 0), own mass (rows 0–5) and rigid bodies at its tip (rows 6–11), world.
  Eigen::Matrix<double, 12, Eigen::Dynamic> segment_bias;
  VectorX rhs;
  VectorX q_scratch;  ///< perturbed configurations (forwardDynamicsJacobians)
};

/// True when `data` was built for a model with the same dimensions.
bool isConsistent(const Model& model, const Data& data) noexcept;

}  // namespace softshape
