#include "softshape/control/reference.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "softshape/control/controller.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/model/data.hpp"

namespace softshape::control {
namespace {

std::string format(const VectorX& v) {
  std::ostringstream os;
  os << "(";
  for (Index i = 0; i < v.size(); ++i) os << (i > 0 ? ", " : "") << v[i];
  os << ")";
  return os.str();
}

}  // namespace

Expected<SetpointReference> SetpointReference::create(const Model& model,
                                                      const std::vector<Setpoint>& setpoints,
                                                      TargetSpace space,
                                                      const EquilibriumOptions& options,
                                                      const VectorX* actuated_guess) {
  if (setpoints.empty()) return Error{"set-point sequence: expected at least one target"};
  const int n_a = model.numActuated();
  const int n_u = model.numUnactuated();
  if (n_a == 0)
    return Error{"set-point sequence: model '" + model.name + "' has no actuated coordinates"};
  const bool passive = space == TargetSpace::kPassive;
  if (passive && n_u == 0) {
    return Error{"set-point sequence: passive targets given, but model '" + model.name +
                 "' has no passive coordinates"};
  }
  const int expected_size = passive ? n_u : n_a;
  VectorX guess = VectorX::Zero(n_a);
  if (actuated_guess != nullptr) {
    if (actuated_guess->size() != n_a || !actuated_guess->allFinite()) {
      return Error{"set-point sequence: actuated guess must have " + std::to_string(n_a) +
                   " finite entries"};
    }
    guess = *actuated_guess;
  }

  SetpointReference ref;
  Data data(model);
  double start = 0.0;
  for (std::size_t i = 0; i < setpoints.size(); ++i) {
    const Setpoint& sp = setpoints[i];
    const std::string where = "set-point " + std::to_string(i);
    if (sp.target.size() != expected_size) {
      return Error{where + ": target has " + std::to_string(sp.target.size()) +
                   " entries: expected " + std::to_string(expected_size) + " (" +
                   (passive ? "passive" : "actuated") + " coordinates)"};
    }
    if (!sp.target.allFinite())
      return Error{where + ": target " + format(sp.target) + " is not finite"};
    const bool last = i + 1 == setpoints.size();
    if (std::isnan(sp.hold_time) || sp.hold_time <= 0.0 || (!last && std::isinf(sp.hold_time))) {
      std::ostringstream os;
      os << where << ": hold_time = " << sp.hold_time
         << ": expected > 0 (an infinite hold only for the last target)";
      return Error{os.str()};
    }
    VectorX q_bar = VectorX::Zero(model.nq);
    VectorX q_bar_a(n_a);
    VectorX tau_bar_a(n_a);
    if (passive) {
      const ReferenceResult r = solveUnderactuatedReference(model, data, sp.target, guess, options);
      if (r.status != SolveStatus::kConverged) {
        std::ostringstream os;
        os << where << ": passive target q_u = " << format(sp.target)
           << " is infeasible: " << toString(r.status) << " (residual " << r.residual << ")";
        if (!r.message.empty()) os << ": " << r.message;
        return Error{os.str()};
      }
      q_bar = r.q_bar;
      q_bar_a = r.q_bar_a;
      tau_bar_a = r.tau_bar_a;
      guess = q_bar_a;  // warm start for the next target
    } else {
      q_bar_a = sp.target;
      for (int j = 0; j < n_a; ++j) {
        q_bar[model.actuated_indices[static_cast<std::size_t>(j)]] = q_bar_a[j];
      }
      computeGravity(model, data, q_bar);
      for (int j = 0; j < n_a; ++j) {
        const int k = model.actuated_indices[static_cast<std::size_t>(j)];
        tau_bar_a[j] = data.G[k] + model.stiffness[k] * q_bar_a[j];
      }
    }
    ref.q_bar_a_.push_back(std::move(q_bar_a));
    ref.q_bar_.push_back(std::move(q_bar));
    ref.tau_bar_a_.push_back(std::move(tau_bar_a));
    ref.start_times_.push_back(start);
    start += sp.hold_time;
  }
  return ref;
}

int SetpointReference::indexAt(double t) const noexcept {
  // last i with start_times_[i] <= t
  const auto it = std::upper_bound(start_times_.begin(), start_times_.end(), t);
  if (it == start_times_.begin()) return 0;
  return static_cast<int>(std::distance(start_times_.begin(), it)) - 1;
}

}  // namespace softshape::control
