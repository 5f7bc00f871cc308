#pragma once
#include <gtest/gtest.h>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"
#include "softshape/sim/zoh_loop.hpp"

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

/// q at every tick (rows) of a free run.
inline MatrixX freeRun(const Model& m,
                       IntegratorKind kind,
                       IntegratorOptions opt,
                       double duration,
                       IntegratorStats* stats = nullptr,
                       double period = 0.01) {
  Plant plant(m);
  auto integ = makeIntegrator(kind, plant.stateSize(), opt);
  ZeroOrderHoldLoop loop(plant, *integ, LoopOptions{duration, period});
  const auto res = loop.run(bentState(m), [](double, const State&, Input&) { return true; });
  EXPECT_EQ(res.status, LoopStatus::kCompleted) << integratorName(kind);
  const TickLog& log = loop.log();
  MatrixX q(log.rows, m.nq);
  for (int r = 0; r < log.rows; ++r)
    for (int k = 0; k < m.nq; ++k) q(r, k) = log.at(r, 1 + k);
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
