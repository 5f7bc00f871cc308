#include "softshape/sensing/velocity_filter.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace softshape {

Expected<VelocityFilter> VelocityFilter::create(int size, double cutoff_hz, double sample_period) {
  if (size <= 0) return Error{"velocity filter: size " + std::to_string(size) + ": expected >= 1"};
  if (!(std::isfinite(cutoff_hz) && cutoff_hz > 0.0))
    return Error{"velocity filter: cutoff " + std::to_string(cutoff_hz) + " Hz: expected > 0 Hz"};
  if (!(std::isfinite(sample_period) && sample_period > 0.0))
    return Error{"velocity filter: sample period " + std::to_string(sample_period) +
                 " s: expected > 0 s"};
  VelocityFilter f;
  f.cutoff_hz_ = cutoff_hz;
  f.period_ = sample_period;
  f.previous_ = VectorX::Zero(size);
  f.estimate_ = VectorX::Zero(size);
  return f;
}

void VelocityFilter::reset() noexcept {
  initialised_ = false;
  estimate_.setZero();
}

VelocityStatus VelocityFilter::update(const ConstVectorRef& q,
                                      double dt,
                                      VectorRef velocity) noexcept {
  SOFTSHAPE_DEMAND(q.size() == previous_.size() && velocity.size() == previous_.size());
  if (!q.allFinite()) {
    velocity = estimate_;
    return VelocityStatus::kInvalidSample;
  }
  if (!initialised_) {
    previous_ = q;
    estimate_.setZero();
    velocity = estimate_;
    initialised_ = true;
    return VelocityStatus::kInitialising;
  }
  if (!(std::isfinite(dt) && dt > 0.0)) {
    velocity = estimate_;
    return VelocityStatus::kInvalidTimeStep;
  }
  const double a = -std::expm1(-2.0 * std::numbers::pi * cutoff_hz_ * dt);
  for (Index i = 0; i < q.size(); ++i) {
    const double difference = (q[i] - previous_[i]) / dt;
    estimate_[i] += a * (difference - estimate_[i]);
  }
  previous_ = q;
  velocity = estimate_;
  return VelocityStatus::kOk;
}

double VelocityFilter::delay() const noexcept {
  const double a = -std::expm1(-2.0 * std::numbers::pi * cutoff_hz_ * period_);
  return 0.5 * period_ + period_ * (1.0 - a) / a;
}

}  // namespace softshape
