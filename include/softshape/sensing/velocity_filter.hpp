#pragma once
// Velocity estimate from sampled positions: backward difference followed by a first-order low-pass
//   x_k = (q_k − q_{k−1})/dt,   v_k = v_{k−1} + a (x_k − v_{k−1}),   a = 1 − exp(−2π f_c dt),
// with unit DC gain; on a steady velocity ramp the estimate lags by dt/2 + dt (1 − a)/a.

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"

namespace softshape {

enum class [[nodiscard]] VelocityStatus{
    kOk,
    kInitialising,     ///< first sample after reset: velocity 0
    kInvalidTimeStep,  ///< dt not finite or <= 0: previous estimate kept, sample ignored
    kInvalidSample,    ///< q not finite: previous estimate kept, sample ignored
};

class VelocityFilter {
 public:
  VelocityFilter() = default;
  /// `size` coordinates, cutoff f_c [Hz] > 0, nominal sample period [s] > 0 (for delay()).
  [[nodiscard]] static Expected<VelocityFilter> create(int size,
                                                       double cutoff_hz,
                                                       double sample_period);
  /// Forgets the history; the next update() only records its sample.
  void reset() noexcept;
  /// Adds a sample q taken dt [s] after the previous one; writes the velocity estimate.
  VelocityStatus update(const ConstVectorRef& q, double dt, VectorRef velocity) noexcept;
  /// Steady-state delay [s] of the estimate on a velocity ramp at the nominal period.
  [[nodiscard]] double delay() const noexcept;
  [[nodiscard]] double cutoffHz() const noexcept { return cutoff_hz_; }
  [[nodiscard]] int size() const noexcept { return static_cast<int>(previous_.size()); }

 private:
  double cutoff_hz_{};
  double period_{};
  bool initialised_{false};
  VectorX previous_;
  VectorX estimate_;
};

}  // namespace softshape
