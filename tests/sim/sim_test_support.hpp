#pragma once
#include <cmath>
#include <gtest/gtest.h>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"

#include "sample_robots.hpp"

namespace softshape::sim::testing_support {

inline Model sv1() {
  return buildModel(softshape::testing::sampleSv1()).value();
}
inline Model sv2() {
  return buildModel(softshape::testing::sampleSv2()).value();
}

/// A bent initial state at rest.
inline State bentState(const Model& m) {
  State x = State::Zero(2 * m.nq);
  const double pattern[5] = {0.3, -0.2, 0.004, 0.25, 0.1};
  for (int k = 0; k < m.nq; ++k) x[k] = pattern[k];
  return x;
}

/// Drives the plant directly under a zero-order hold (no controller: the input is fixed, so this
/// tests the integrator, not a loop): ticks k = 0 … N at t_k = k·period (N = round(duration /
/// period)); at each tick on_tick(k, t_k, x, u) may change the input u, which is then held over
/// [t_k, t_{k+1}]. Returns false (and fails the test) if an advance fails.
template <class OnTick>
bool holdRun(
    Plant& plant, Integrator& integ, State& x, double duration, double period, OnTick&& on_tick) {
  Input u = Input::zero(plant.model());
  const auto n_ticks = static_cast<int>(std::lround(duration / period));
  for (int k = 0; k <= n_ticks; ++k) {
    const double t = static_cast<double>(k) * period;
    on_tick(k, t, x, u);
    plant.setInput(u);
    if (k == n_ticks) break;
    const AdvanceStatus s = integ.advance(plant, x, t, static_cast<double>(k + 1) * period, u);
    if (s != AdvanceStatus::kOk) {
      ADD_FAILURE() << "advance failed at t = " << t;
      return false;
    }
  }
  return true;
}

/// q at every tick (rows) of a free run (zero input).
inline MatrixX freeRun(const Model& m,
                       IntegratorKind kind,
                       IntegratorOptions opt,
                       double duration,
                       IntegratorStats* stats = nullptr,
                       double period = 0.01) {
  Plant plant(m);
  auto integ = makeIntegrator(kind, plant.stateSize(), opt);
  const auto n_ticks = static_cast<int>(std::lround(duration / period));
  MatrixX q(n_ticks + 1, m.nq);
  State x = bentState(m);
  EXPECT_TRUE(holdRun(
      plant,
      *integ,
      x,
      duration,
      period,
      [&](int k, double, const State& xk, Input&) { q.row(k) = xk.head(m.nq).transpose(); }))
      << integratorName(kind);
  if (stats) *stats = integ->stats();
  return q;
}

inline IntegratorOptions cvodeReference() {
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  return o;
}

}  // namespace softshape::sim::testing_support
