#pragma once
// Velocity estimate from sampled positions: backward difference x_k = (q_k − q_{k−1})/dt followed
// by a unit-DC-gain low-pass with cutoff f_c, either
//   first order:  v_k = v_{k−1} + a (x_k − v_{k−1}),  a = 1 − exp(−2π f_c dt)
//                 (steady lag on a velocity ramp: dt/2 + dt (1 − a)/a), or
//   Butterworth 2nd order by the bilinear transform with prewarping, K = tan(π f_c dt)
//                 (sharper roll-off, lag dt/2 + dt·(1 − (a1 + 2a2)/(1 + a1 + a2))).

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"

namespace softshape {

enum class [[nodiscard]] VelocityStatus{
    kOk,
    kInitialising,     ///< first sample after reset: velocity 0
    kInvalidTimeStep,  ///< dt not finite or <= 0: previous estimate kept, sample ignored
    kInvalidSample,    ///< q not finite: previous estimate kept, sample ignored
};

enum class VelocityFilterKind {
  kFirstOrder,    ///< exponential smoothing of the backward difference
  kButterworth2,  ///< second-order Butterworth low-pass of the backward difference
};

class VelocityFilter {
 public:
  VelocityFilter() = default;
  /// `size` coordinates, cutoff f_c [Hz] > 0, nominal sample period [s] > 0 (for delay()); the
  /// Butterworth filter needs f_c < 0.5/sample_period (per tick f_c·dt is capped at 0.45).
  [[nodiscard]] static Expected<VelocityFilter> create(
      int size,
      double cutoff_hz,
      double sample_period,
      VelocityFilterKind kind = VelocityFilterKind::kFirstOrder);
  /// Forgets the history; the next update() only records its sample.
  void reset() noexcept;
  /// Adds a sample q taken dt [s] after the previous one; writes the velocity estimate.
  VelocityStatus update(const ConstVectorRef& q, double dt, VectorRef velocity) noexcept;
  /// Steady-state delay [s] of the estimate on a velocity ramp at the nominal period.
  [[nodiscard]] double delay() const noexcept;
  [[nodiscard]] double cutoffHz() const noexcept { return cutoff_hz_; }
  [[nodiscard]] int size() const noexcept { return static_cast<int>(previous_.size()); }
  [[nodiscard]] VelocityFilterKind kind() const noexcept { return kind_; }

 private:
  struct Biquad {
    double b0, b1, b2, a1, a2;
  };
  static Biquad butterworth(double cutoff_hz, double dt) noexcept;
  VelocityFilterKind kind_{VelocityFilterKind::kFirstOrder};
  double cutoff_hz_{};
  double period_{};
  bool initialised_{false};
  VectorX previous_;
  VectorX estimate_;
  VectorX x1_, x2_, y1_;  ///< Butterworth history (y2 is kept in estimate_ before the update)
  VectorX y2_;
};

}  // namespace softshape
