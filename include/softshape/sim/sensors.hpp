#pragma once
// Sensor models for the closed loop, separate from the plant physics: an IMU orientation
// (quaternion) with white noise, a constant bias, a random-walk drift and a sample-and-hold at the
// fusion rate; a motor encoder with 4096 counts per revolution. Each noisy model has its own seed.

#include <cstdint>
#include <random>

#include "softshape/core/types.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"

namespace softshape::sim {

/// IMU model parameters (angles as rotation-vector components in the sensor frame).
struct ImuModelOptions {
  double noise_std{0.002};  ///< white orientation noise per axis per sample [rad]
  double bias_std{0.005};   ///< constant bias per axis drawn once from the seed [rad]
  double drift_std{2e-4};   ///< random-walk drift per axis [rad/√s]
  double rate{100.0};       ///< fusion output rate [Hz]; readings are held between samples
};

/// Noisy, sampled orientation sensor: measured = true ⊗ exp(bias + drift(t) + noise).
class ImuModel {
 public:
  ImuModel(const ImuModelOptions& options, std::uint64_t seed);
  /// Reading at time t [s] of a sensor with true orientation `q_true` (sensor → world). A new
  /// sample is drawn when t reaches the next sample instant (k / rate); otherwise the held
  /// reading is returned. Times must not decrease. No allocation.
  const Quaternion& measure(double t, const Quaternion& q_true) noexcept;
  [[nodiscard]] const Vector3& bias() const noexcept { return bias_; }
  [[nodiscard]] const Vector3& drift() const noexcept { return drift_; }
  [[nodiscard]] long numSamples() const noexcept { return samples_; }
  /// Time [s] of the held reading (the last sample instant).
  [[nodiscard]] double lastSampleTime() const noexcept { return last_sample_time_; }

 private:
  ImuModelOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Vector3 bias_{Vector3::Zero()};
  Vector3 drift_{Vector3::Zero()};
  Quaternion held_{Quaternion::Identity()};
  long samples_{0};
  double last_sample_time_{0.0};
  double next_due_{0.0};
};

/// Motor encoder: shaft angle [rad] ↔ counts (4096 per revolution by default).
class EncoderModel {
 public:
  explicit EncoderModel(int counts_per_revolution = 4096) noexcept;
  /// Counts of `angle` [rad] (rounded to nearest).
  [[nodiscard]] std::int64_t counts(double angle) const noexcept;
  /// Angle [rad] of `counts`.
  [[nodiscard]] double angle(std::int64_t counts) const noexcept;
  /// Quantised reading [rad] of a true shaft angle.
  [[nodiscard]] double measure(double angle) const noexcept { return this->angle(counts(angle)); }
  /// Resolution [rad per count].
  [[nodiscard]] double resolution() const noexcept { return rad_per_count_; }

 private:
  double rad_per_count_;
};

/// True world orientation of segment `segment`'s tip frame at configuration q (the IMU's
/// reference before its mount rotation). Runs forwardKinematics on `data`.
[[nodiscard]] Quaternion segmentTipOrientation(const Model& model,
                                               Data& data,
                                               const ConstVectorRef& q,
                                               int segment);

}  // namespace softshape::sim
