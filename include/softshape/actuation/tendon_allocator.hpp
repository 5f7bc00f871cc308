#pragma once
// Non-negative tendon tension allocation (tendon geometry and signs: docs/conventions.md).
//
// Given the generalised force τ_a over the actuated coordinates (ordered as
// Model::actuated_indices), find tensions F (one per tendon, ordered as Model::tendons)
// with
//   J_T F = τ_a,  F_j ≥ F_min,j,  |F|² minimal,
// where J_T is the actuated block of Model::tendon_jacobian (column j = (d_xj, d_yj, −1) on tendon
// j's segment). Segments are independent (a tendon acts only on its own segment), so the problem
// splits into one small problem per actuated segment:
// - "square" layouts (four tendons at equal radius r, 90° apart, equal F_min: the thesis's
//   quadrant layout (±d, ±d) and the cardinal layout) use a closed form:
//   the elongation demand τ_δL is first saturated to τ_δL,max = −(4F_min + (|τx′| + |τy′|)/r)
//   (τ′ = bending demand in the layout's frame), so bending has priority and is always met;
// - any other layout uses a bounded QP, solved exactly as a least-distance problem on the null
//   space of J_T (Lawson–Hanson NNLS). When no F ≥ F_min meets τ, a least-squares allocation
//   (bending rows weighted 1e3 over δL) is returned and reported.

#include <cstdint>
#include <vector>

#include "softshape/actuation/nnls.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

/// How the tendons of one actuated segment are arranged.
enum class TendonLayout {
  kQuadrant,  ///< four tendons at (±d, ±d) (layout angle 45° mod 90°)
  kCardinal,  ///< four tendons on the ±x, ±y axes (layout angle 0° mod 90°)
  kSquare,    ///< four tendons at equal radius, 90° apart, at another angle (same closed form)
  kGeneral,   ///< anything else: bounded QP
};

/// Per-tick outcome of TendonAllocator::allocate().
enum class [[nodiscard]] AllocationStatus{
    kOk,         ///< J_T F = τ exactly (to rounding) with F ≥ F_min
    kSaturated,  ///< an elongation demand τ_δL was lowered to what F ≥ F_min allows; bending met
    kInfeasible,    ///< general layout: no F ≥ F_min meets τ; least-squares tensions returned
    kInvalidInput,  ///< τ not finite or of the wrong size: tensions set to F_min
};

/// Details of one allocation (filled by allocate(), no allocation).
struct AllocationReport {
  AllocationStatus status{AllocationStatus::kOk};
  std::uint32_t saturated_segments{0};   ///< bit i set: segment i's δL demand was saturated
  std::uint32_t infeasible_segments{0};  ///< bit i set: segment i used the least-squares fallback
  double max_saturation{0.0};  ///< largest (τ_δL demanded − τ_δL applied) >= 0 over segments [N]
  double residual{0.0};        ///< |J_T F − τ_demanded|_∞ [N·m or N]
  int qp_iterations{0};        ///< NNLS iterations of the general path (0 for closed forms)
};

/// Options of the allocator (validated at construction).
struct AllocatorOptions {
  /// Relative tolerance for recognising a square layout (radii, angles, equal F_min).
  double layout_tolerance{1e-9};
  /// Weight of bending rows over the δL row in the least-squares fallback of the general path.
  double bending_priority{1e3};
};

/// Allocates tendon tensions; built once from a Model, allocation-free per tick.
class TendonAllocator {
 public:
  /// Validates the model's tendon setup; the Error names the segment/tendon and the problem.
  [[nodiscard]] static Expected<TendonAllocator> create(const Model& model,
                                                        const AllocatorOptions& options = {});
  /// Same as create(), throwing SetupError on failure.
  explicit TendonAllocator(const Model& model, const AllocatorOptions& options = {});

  /// Tensions F [N] (size numTendons(), ordered as model.tendons) for the generalised
  /// force τ_a (size numActuated(), ordered as model.actuated_indices) [N·m for Δ, N for δL].
  /// Never allocates, never throws; F ≥ F_min holds for every return status.
  AllocationStatus allocate(const ConstVectorRef& tau_actuated,
                            VectorRef tensions,
                            AllocationReport& report) noexcept;

  [[nodiscard]] int numTendons() const noexcept { return num_tendons_; }
  [[nodiscard]] int numActuated() const noexcept { return num_actuated_; }
  /// Number of per-segment allocation groups (one per actuated segment with tendons).
  [[nodiscard]] int numGroups() const noexcept { return static_cast<int>(groups_.size()); }
  /// Layout recognised for group g.
  [[nodiscard]] TendonLayout layout(int group) const noexcept;
  /// Segment index of group g.
  [[nodiscard]] int groupSegment(int group) const noexcept;
  /// Pretension F_min [N] of each tendon.
  [[nodiscard]] const VectorX& minTensions() const noexcept { return min_tension_; }
  /// J_T restricted to the actuated coordinates (numActuated() × numTendons()).
  [[nodiscard]] const MatrixX& actuatedJacobian() const noexcept { return jacobian_; }

 private:
  TendonAllocator() = default;
  static Expected<TendonAllocator> build(const Model& model, const AllocatorOptions& options);

  struct Group {
    int segment{-1};
    TendonLayout layout{TendonLayout::kGeneral};
    std::vector<int> rows;     ///< positions in τ_a of this segment's actuated coordinates
    std::vector<int> kinds;    ///< 0 = Δx, 1 = Δy, 2 = δL for each row
    std::vector<int> tendons;  ///< tendon indices
    // square layout
    double radius{};
    double cos0{1.0}, sin0{0.0};  ///< layout angle ψ0
    std::vector<double> c, s, n;  ///< cos(kπ/2), sin(kπ/2), (−1)^k per tendon
    double min_tension{};
    // general layout (sizes fixed at construction)
    MatrixX A;                    ///< rows × tendons block of J_T
    MatrixX pinv;                 ///< A⁺ (tendons × rows)
    MatrixX null_basis;           ///< orthonormal basis of null(A) (tendons × k)
    VectorX fmin;                 ///< F_min of the group's tendons
    MatrixX E;                    ///< NNLS matrix of the least-distance problem ((k+1) × tendons)
    MatrixX A_weighted;           ///< row-weighted A for the least-squares fallback
    VectorX row_weight;           ///< weight of each row in the fallback
    VectorX tau, fp, f, u, x, b;  ///< scratch
    NnlsSolver nnls;
  };

  static void allocateSquare(const Group& g,
                             const ConstVectorRef& tau,
                             VectorRef F,
                             AllocationReport& r) noexcept;
  void allocateGeneral(Group& g,
                       const ConstVectorRef& tau,
                       VectorRef F,
                       AllocationReport& r) const noexcept;

  int num_tendons_{0};
  int num_actuated_{0};
  std::vector<Group> groups_;
  VectorX min_tension_;
  MatrixX jacobian_;
  AllocatorOptions options_;
};

}  // namespace softshape
