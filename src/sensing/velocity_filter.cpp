#include "softshape/sensing/velocity_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace softshape {

VelocityFilter::Biquad VelocityFilter::butterworth(double cutoff_hz, double dt) noexcept {
  const double K = std::tan(std::numbers::pi * std::min(cutoff_hz * dt, 0.45));
  const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * K + K * K);
  const double b0 = K * K * norm;
  return Biquad{
      b0, 2.0 * b0, b0, 2.0 * (K * K - 1.0) * norm, (1.0 - std::numbers::sqrt2 * K + K * K) * norm};
}

Expected<VelocityFilter> VelocityFilter::create(int size,
                                                double cutoff_hz,
                                                double sample_period,
                                                VelocityFilterKind kind) {
  if (size <= 0) return Error{"velocity filter: size " + std::to_string(size) + ": expected >= 1"};
  if (!(std::isfinite(cutoff_hz) && cutoff_hz > 0.0))
    return Error{"velocity filter: cutoff " + std::to_string(cutoff_hz) + " Hz: expected > 0 Hz"};
  if (!(std::isfinite(sample_period) && sample_period > 0.0))
    return Error{"velocity filter: sample period " + std::to_string(sample_period) +
                 " s: expected > 0 s"};
  if (kind == VelocityFilterKind::kButterworth2 && !(cutoff_hz * sample_period < 0.45))
    return Error{"velocity filter: cutoff " + std::to_string(cutoff_hz) +
                 " Hz: expected below 0.45 / sample period = " +
                 std::to_string(0.45 / sample_period) + " Hz for the Butterworth filter"};
  VelocityFilter f;
  f.kind_ = kind;
  f.x1_ = VectorX::Zero(size);
  f.x2_ = VectorX::Zero(size);
  f.y1_ = VectorX::Zero(size);
  f.y2_ = VectorX::Zero(size);
  f.cutoff_hz_ = cutoff_hz;
  f.period_ = sample_period;
  f.previous_ = VectorX::Zero(size);
  f.estimate_ = VectorX::Zero(size);
  return f;
}

void VelocityFilter::reset() noexcept {
  initialised_ = false;
  estimate_.setZero();
  x1_.setZero();
  x2_.setZero();
  y1_.setZero();
  y2_.setZero();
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
  if (kind_ == VelocityFilterKind::kFirstOrder) {
    const double a = -std::expm1(-2.0 * std::numbers::pi * cutoff_hz_ * dt);
    for (Index i = 0; i < q.size(); ++i) {
      const double difference = (q[i] - previous_[i]) / dt;
      estimate_[i] += a * (difference - estimate_[i]);
    }
  } else {
    const Biquad c = butterworth(cutoff_hz_, dt);
    for (Index i = 0; i < q.size(); ++i) {
      const double x = (q[i] - previous_[i]) / dt;
      const double y = c.b0 * x + c.b1 * x1_[i] + c.b2 * x2_[i] - c.a1 * y1_[i] - c.a2 * y2_[i];
      x2_[i] = x1_[i];
      x1_[i] = x;
      y2_[i] = y1_[i];
      y1_[i] = y;
      estimate_[i] = y;
    }
  }
  previous_ = q;
  velocity = estimate_;
  return VelocityStatus::kOk;
}

double VelocityFilter::delay() const noexcept {
  if (kind_ == VelocityFilterKind::kButterworth2) {
    // DC group delay of B(z)/A(z): Σk b_k/Σ b_k − Σk a_k/Σ a_k samples (B symmetric: 1 sample).
    const Biquad c = butterworth(cutoff_hz_, period_);
    const double samples = 1.0 - (c.a1 + 2.0 * c.a2) / (1.0 + c.a1 + c.a2);
    return 0.5 * period_ + period_ * samples;
  }
  const double a = -std::expm1(-2.0 * std::numbers::pi * cutoff_hz_ * period_);
  return 0.5 * period_ + period_ * (1.0 - a) / a;
}

}  // namespace softshape
