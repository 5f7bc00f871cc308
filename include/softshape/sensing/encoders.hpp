#pragma once
// Motor encoders → tendon lengths → segment configuration (tendon geometry: docs/conventions.md).
//   ℓ_j = ℓ_j⁰ − direction_j · r_spool,j · (θ_j − θ_j⁰)   (positive current winds and shortens),
//   ℓ_j = L0 + δL − (d_xj Δx + d_yj Δy)                     (PCC, parallel routing).
// (Δx, Δy, δL) of a segment follow by least squares over its tendons; with Σd = 0 (the symmetric
// layouts) δL is exactly mean(ℓ) − L0.

#include <array>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

class TendonEncoderMap {
 public:
  TendonEncoderMap() = default;  ///< empty; use create()
  /// Requires a valid motor for every tendon with spool radius > 0 and direction ±1.
  [[nodiscard]] static Expected<TendonEncoderMap> create(const Model& model);
  explicit TendonEncoderMap(const Model& model);

  /// Records the zero offsets θ_j⁰: `motor_angles` [rad] (numMotors()) read while the robot is at
  /// `q_ref` (nq; usually 0, the straight pose). Status names a size or value problem.
  Status calibrate(const ConstVectorRef& motor_angles, const ConstVectorRef& q_ref);
  /// The same with q_ref = 0.
  Status calibrate(const ConstVectorRef& motor_angles);

  /// Tendon lengths ℓ [m] (numTendons()) from motor angles [rad] (numMotors()). noexcept.
  void tendonLengths(const ConstVectorRef& motor_angles, VectorRef lengths) const noexcept;
  /// Exact PCC tendon lengths [m] for a configuration q (nq). noexcept.
  void lengthsFromConfiguration(const ConstVectorRef& q, VectorRef lengths) const noexcept;
  /// Motor angles [rad] that produce configuration q (inverse of the above; for simulation).
  void motorAnglesFromConfiguration(const ConstVectorRef& q, VectorRef motor_angles) const noexcept;
  /// Least-squares (Δx [rad], Δy [rad], δL [m]) of `segment` from all tendon lengths.
  /// Requires segmentMeasured(segment).
  [[nodiscard]] Vector3 segmentFromLengths(int segment,
                                           const ConstVectorRef& lengths) const noexcept;
  /// True when tendons end at `segment` (so its δL, and bending as a cross-check, are measured).
  [[nodiscard]] bool segmentMeasured(int segment) const noexcept;

  [[nodiscard]] int numTendons() const noexcept { return static_cast<int>(tendon_motor_.size()); }
  [[nodiscard]] int numMotors() const noexcept { return num_motors_; }
  [[nodiscard]] const VectorX& zeroAngles() const noexcept { return zero_angle_; }

 private:
  static Expected<TendonEncoderMap> build(const Model& model);
  struct SegmentFit {
    std::vector<int> tendons;
    Eigen::Matrix<double, 3, Eigen::Dynamic> pinv;  ///< (Δx, Δy, δL) = pinv (ℓ − L0)
    double rest_length{};
  };
  int num_motors_{0};
  std::vector<int> tendon_motor_;
  std::vector<int> tendon_segment_;
  std::vector<Eigen::Vector2d> offset_;
  std::vector<double> spool_signed_;  ///< direction · r_spool [m/rad] per tendon
  VectorX zero_angle_;                ///< θ⁰ per motor [rad]
  VectorX zero_length_;               ///< ℓ⁰ per tendon [m]
  std::vector<SegmentFit> fits_;      ///< per segment (empty tendons when unmeasured)
  std::vector<std::array<int, 3>> q_index_;
  std::vector<double> rest_length_;
};

}  // namespace softshape
