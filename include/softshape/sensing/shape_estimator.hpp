#pragma once
// ShapeEstimator: the sensing stage of the control tick (docs/architecture.md): IMU quaternions →
// Δx, Δy of every segment (imu.hpp), motor encoders → δL of actuated segments (encoders.hpp),
// packed into the model's q (frozen coordinates left out), and a filtered-difference q̇
// (velocity_filter.hpp).

#include <cstdint>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"
#include "softshape/sensing/encoders.hpp"
#include "softshape/sensing/imu.hpp"
#include "softshape/sensing/velocity_filter.hpp"

namespace softshape {

/// One sample of every sensor, sized for a Model at construction.
struct SensorMeasurement {
  SensorMeasurement() = default;
  explicit SensorMeasurement(const Model& model);
  double time{0.0};          ///< time of this tick [s]
  Matrix4X imu_quaternions;  ///< (w, x, y, z) per IMU (model.imus order)
  VectorX imu_time;          ///< time of each IMU's latest fused orientation [s]
  VectorX motor_angles;      ///< output shaft angle per motor [rad] (model.motors)
};

struct EstimatorOptions {
  double velocity_cutoff_hz{15.0};  ///< low-pass cutoff of the q̇ estimate [Hz]
  VelocityFilterKind velocity_filter{VelocityFilterKind::kFirstOrder};  ///< q̇ filter type
  double sample_period{0.01};         ///< nominal tick period [s] (100 Hz)
  double max_imu_age{0.05};           ///< an IMU older than this at the tick is stale [s]
  double quaternion_tolerance{0.05};  ///< allowed | |q| − 1 | before flagging [-]
  double max_twist{0.1};              ///< |twist| above this is flagged [rad]
  double max_encoder_mismatch{0.1};   ///< |Δ_IMU − Δ_tendons| above this is flagged [rad]
};

/// Conditions found in one tick (bit flags).
enum EstimatorFlag : std::uint32_t {
  kFlagLargeTwist = 1u << 0,
  kFlagEncoderMismatch = 1u << 1,
  kFlagNonUnitQuaternion = 1u << 2,
  kFlagStaleImu = 1u << 3,
  kFlagInvalidQuaternion = 1u << 4,
  kFlagInvalidTime = 1u << 5,
  kFlagInvalidEncoder = 1u << 6,
};

/// Most severe condition of a tick (later entries are more severe).
enum class [[nodiscard]] EstimatorStatus{
    kOk,
    kLargeTwist,         ///< a segment twists more than max_twist: PCC model mismatch
    kEncoderMismatch,    ///< IMU and tendon-length bending disagree
    kNonUnitQuaternion,  ///< a quaternion far from unit norm (used after normalising)
    kStaleImu,           ///< an IMU orientation is older than max_imu_age (still used)
    kInvalidQuaternion,  ///< a quaternion was not usable: that IMU's previous orientation held
    kInvalidEncoder,     ///< a motor angle was not finite: previous δL held
    kInvalidTime,        ///< time did not advance: q updated, q̇ held
};

/// Per-tick details, preallocated.
struct EstimatorDiagnostics {
  std::uint32_t flags{0};                ///< EstimatorFlag bits
  std::vector<SegmentBending> bending;   ///< IMU bending and twist per segment
  std::vector<Vector3> tendon_estimate;  ///< (Δx, Δy, δL) from tendon lengths (measured segments)
  VectorX tendon_lengths;                ///< ℓ per tendon [m]
  double max_twist{0.0};                 ///< [rad]
  double max_encoder_mismatch{0.0};      ///< [rad]
};

class ShapeEstimator {
 public:
  /// Requires an IMU per segment with bending coordinates and tendons on every segment whose δL is
  /// a coordinate (a passive segment must freeze δL).
  [[nodiscard]] static Expected<ShapeEstimator> create(const Model& model,
                                                       const EstimatorOptions& options = {});
  explicit ShapeEstimator(const Model& model, const EstimatorOptions& options = {});

  /// Calibration access (setup time).
  ImuMap& imuMap() noexcept { return imu_map_; }
  TendonEncoderMap& encoders() noexcept { return encoders_; }
  [[nodiscard]] const ImuMap& imuMap() const noexcept { return imu_map_; }
  [[nodiscard]] const TendonEncoderMap& encoders() const noexcept { return encoders_; }

  /// Forgets the velocity history and held values.
  void reset() noexcept;
  /// One tick: writes q (nq) and q̇ (nq). Never allocates or throws.
  EstimatorStatus update(const SensorMeasurement& measurement,
                         VectorRef q,
                         VectorRef qdot) noexcept;
  [[nodiscard]] const EstimatorDiagnostics& diagnostics() const noexcept { return diagnostics_; }
  [[nodiscard]] const VelocityFilter& velocityFilter() const noexcept { return velocity_; }

 private:
  ShapeEstimator() = default;
  static Expected<ShapeEstimator> build(const Model& model, const EstimatorOptions& options);
  EstimatorOptions options_;
  int nq_{0};
  std::vector<std::array<int, 3>> q_index_;
  ImuMap imu_map_;
  TendonEncoderMap encoders_;
  VelocityFilter velocity_;
  EstimatorDiagnostics diagnostics_;
  std::vector<Matrix3> imu_rotation_;  ///< latest valid Q_k
  std::vector<Matrix3> segment_rotation_;
  VectorX held_q_;
  double last_time_{0.0};
  bool has_time_{false};
};

}  // namespace softshape
