#include "softshape/sim/sensors.hpp"

#include <cmath>
#include <numbers>

#include "softshape/core/assert.hpp"
#include "softshape/kinematics/kinematics.hpp"

namespace softshape::sim {

namespace {
Quaternion expRotation(const Vector3& w) {
  const double angle = w.norm();
  if (angle < 1e-300) return Quaternion::Identity();
  return Quaternion(Eigen::AngleAxisd(angle, w / angle));
}
}  // namespace

ImuModel::ImuModel(const ImuModelOptions& options, std::uint64_t seed)
    : options_(options), rng_(seed) {
  SOFTSHAPE_DEMAND(options_.rate > 0.0);
  for (int a = 0; a < 3; ++a) bias_[a] = options_.bias_std * normal_(rng_);
}

const Quaternion& ImuModel::measure(double t, const Quaternion& q_true) noexcept {
  const double period = 1.0 / options_.rate;
  if (samples_ == 0 || t >= next_due_ - 1e-9 * period) {
    const double dt = samples_ == 0 ? 0.0 : t - last_sample_time_;
    Vector3 noise;
    for (int a = 0; a < 3; ++a) {
      drift_[a] += options_.drift_std * std::sqrt(std::max(dt, 0.0)) * normal_(rng_);
      noise[a] = options_.noise_std * normal_(rng_);
    }
    held_ = (q_true * expRotation(bias_ + drift_ + noise)).normalized();
    last_sample_time_ = t;
    ++samples_;
    // The next sample is due at the first multiple of the period strictly after t.
    next_due_ = (std::floor(t / period + 1e-9) + 1.0) * period;
  }
  return held_;
}

EncoderModel::EncoderModel(int counts_per_revolution) noexcept
    : rad_per_count_(2.0 * std::numbers::pi / static_cast<double>(counts_per_revolution)) {}

std::int64_t EncoderModel::counts(double angle) const noexcept {
  return static_cast<std::int64_t>(std::llround(angle / rad_per_count_));
}

double EncoderModel::angle(std::int64_t counts) const noexcept {
  return static_cast<double>(counts) * rad_per_count_;
}

Quaternion segmentTipOrientation(const Model& model,
                                 Data& data,
                                 const ConstVectorRef& q,
                                 int segment) {
  SOFTSHAPE_DEMAND(segment >= 0 && segment < model.num_segments);
  forwardKinematics(model, data, q);
  return Quaternion(data.segment_tip[static_cast<std::size_t>(segment)].rotation());
}

}  // namespace softshape::sim
