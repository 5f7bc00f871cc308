#pragma once
// A small private closed-loop simulator for the control tests (independent of the sim module):
// fixed-step semi-implicit Euler (K, D implicit) of the nominal dynamics with the controller in a
// zero-order hold.

#include <Eigen/Cholesky>
#include <cmath>
#include <functional>

#include "softshape/control/controller.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"

namespace softshape::control::testing {

struct ClosedLoopOptions {
  double duration{5.0};         ///< [s]
  double step{1e-4};            ///< integration step [s]
  double control_period{0.01};  ///< zero-order hold (100 Hz)
  double window{0.5};           ///< final window over which the error is measured [s]
};

struct ClosedLoopResult {
  VectorX q;                    ///< final q
  VectorX qdot;                 ///< final q̇
  double final_window_error{};  ///< max_t∈window |q_a − q̄_a|_∞
  double final_error{};         ///< |q_a − q̄_a|_∞ at the end
  bool finite{true};
  ControlStatus last_status{ControlStatus::kOk};
};

/// `reference(t)` returns q̄_a at the control instants.
inline ClosedLoopResult runClosedLoop(const Model& plant,
                                      const Model& controller_model,
                                      const ControllerParams& params,
                                      const std::function<const VectorX&(double)>& reference,
                                      const ClosedLoopOptions& options = {},
                                      const VectorX* q0 = nullptr) {
  Data plant_data(plant);
  Data controller_data(controller_model);
  ControllerState state(controller_model);
  const Index nq = plant.nq;
  const Index na = controller_model.numActuated();
  VectorX q = q0 != nullptr ? *q0 : VectorX::Zero(nq);
  VectorX v = VectorX::Zero(nq);
  VectorX tau_a = VectorX::Zero(na);
  VectorX tau = VectorX::Zero(nq);
  MatrixX A(nq, nq);
  VectorX rhs(nq);
  Eigen::LLT<MatrixX> llt(nq);
  const auto steps_per_tick = static_cast<long>(std::lround(options.control_period / options.step));
  const auto ticks = static_cast<long>(std::lround(options.duration / options.control_period));
  ClosedLoopResult result;
  const double h = options.step;
  for (long tick = 0; tick < ticks; ++tick) {
    const double t = static_cast<double>(tick) * options.control_period;
    const VectorX& q_bar_a = reference(t);
    double err = 0.0;
    for (Index i = 0; i < na; ++i) {
      err = std::max(
          err,
          std::abs(q[controller_model.actuated_indices[static_cast<std::size_t>(i)]] - q_bar_a[i]));
    }
    if (t >= options.duration - options.window - 1e-12) {
      result.final_window_error = std::max(result.final_window_error, err);
    }
    result.final_error = err;
    result.last_status = compute(controller_model,
                                 controller_data,
                                 params,
                                 state,
                                 q,
                                 v,
                                 q_bar_a,
                                 options.control_period,
                                 tau_a);
    scatterActuated(controller_model, tau_a, tau);
    for (long s = 0; s < steps_per_tick; ++s) {
      // Semi-implicit Euler: K and D (constant, diagonal, stiff: δL has D/M ≈ 3.5e4 1/s) implicit,
      // M, C, G explicit: (M + h D + h² K) v⁺ = M v + h (τ − C v − G − K q), q⁺ = q + h v⁺.
      computeDynamicsTerms(plant, plant_data, q, v);
      A = plant_data.M;
      A.diagonal() += h * plant.damping + (h * h) * plant.stiffness;
      rhs = plant_data.M * v + h * (tau - plant_data.Cv - plant_data.G - plant_data.Kq);
      llt.compute(A);
      v = llt.solve(rhs);
      q += h * v;
    }
    if (!q.allFinite() || !v.allFinite()) {
      result.finite = false;
      break;
    }
  }
  result.q = q;
  result.qdot = v;
  return result;
}

}  // namespace softshape::control::testing
