#include "softshape/sim/zoh_loop.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <ostream>

#include "softshape/core/assert.hpp"

namespace softshape::sim {

int TickLog::column(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

ZeroOrderHoldLoop::ZeroOrderHoldLoop(Plant& plant, Integrator& integrator, LoopOptions options)
    : plant_(&plant), integrator_(&integrator), options_(options), x_(plant.stateSize()) {
  SOFTSHAPE_DEMAND(options_.control_period > 0.0 && options_.duration >= 0.0);
}

LoopResult ZeroOrderHoldLoop::run(const State& x0, const FunctionTickHandler::Fn& on_tick) {
  FunctionTickHandler handler(on_tick);
  return run(x0, handler);
}

LoopResult ZeroOrderHoldLoop::run(const State& x0, TickHandler& handler) {
  SOFTSHAPE_DEMAND(x0.size() == plant_->stateSize());
  const Model& model = plant_->model();
  const int nq = plant_->nq();
  const int nt = plant_->numTendons();
  const auto n_ticks = static_cast<int>(std::lround(options_.duration / options_.control_period));

  // Columns.
  log_.columns.clear();
  log_.columns.emplace_back("t");
  for (int k = 0; k < nq; ++k) log_.columns.push_back(model.coordinateName(k));
  for (int k = 0; k < nq; ++k) log_.columns.push_back("d_" + model.coordinateName(k));
  for (int j = 0; j < nt; ++j) log_.columns.push_back("F_cmd" + std::to_string(j + 1));
  for (int j = 0; j < nt; ++j) log_.columns.push_back("F" + std::to_string(j + 1));
  for (int k = 0; k < model.numMotors(); ++k) log_.columns.push_back("i" + std::to_string(k + 1));
  for (int k = 0; k < nq; ++k) log_.columns.push_back("tau_" + model.coordinateName(k));
  const auto extra = handler.extraColumnNames();
  num_extra_ = static_cast<int>(extra.size());
  for (const auto& name : extra) log_.columns.push_back(name);
  log_.values.assign(static_cast<std::size_t>(n_ticks + 1) * log_.columns.size(), 0.0);
  log_.rows = 0;

  Input u = Input::zero(model);
  x_ = x0;
  LoopResult result;
  for (int k = 0; k <= n_ticks; ++k) {
    const double t = static_cast<double>(k) * options_.control_period;
    const bool keep_going = handler.onTick(t, x_, u);
    plant_->setInput(u);
    record(k, t, u, handler);
    log_.rows = k + 1;
    result.ticks = k + 1;
    result.end_time = t;
    if (!keep_going) {
      result.status = LoopStatus::kStoppedByHandler;
      return result;
    }
    if (k == n_ticks) break;
    const double t_next = static_cast<double>(k + 1) * options_.control_period;
    const AdvanceStatus status = integrator_->advance(*plant_, x_, t, t_next, u);
    if (status != AdvanceStatus::kOk) {
      result.status = LoopStatus::kIntegratorFailure;
      result.advance_status = status;
      return result;
    }
  }
  return result;
}

void ZeroOrderHoldLoop::record(int row, double t, const Input& u, const TickHandler& handler) {
  const int nq = plant_->nq();
  const int nt = plant_->numTendons();
  const std::size_t nc = log_.columns.size();
  double* r = log_.values.data() + static_cast<std::size_t>(row) * nc;
  std::size_t c = 0;
  r[c++] = t;
  for (int k = 0; k < 2 * nq; ++k) r[c++] = x_[k];
  for (int j = 0; j < nt; ++j) {
    r[c++] = (u.mode == TensionCommand::kTension && u.tension.size() == nt) ? u.tension[j] : 0.0;
  }
  for (int j = 0; j < nt; ++j) r[c++] = plant_->heldTension()[j];
  const int nm = plant_->model().numMotors();
  for (int k = 0; k < nm; ++k) {
    r[c++] =
        (u.mode == TensionCommand::kCurrent && u.current_a.size() == nm) ? u.current_a[k] : 0.0;
  }
  for (int k = 0; k < nq; ++k) r[c++] = u.tau.size() == nq ? u.tau[k] : 0.0;
  handler.extraColumns(std::span<double>(r + c, static_cast<std::size_t>(num_extra_)));
}

void writeLogCsv(std::ostream& out, const TickLog& log, const LogMetadata& meta) {
  nlohmann::json j;
  j["robot"] = meta.robot;
  j["integrator"] = meta.integrator;
  j["seed"] = meta.seed;
  j["version"] = meta.version;
  if (!meta.extra_json.empty()) {
    const auto extra = nlohmann::json::parse(meta.extra_json, nullptr, false);
    if (extra.is_object()) {
      for (const auto& [key, value] : extra.items()) j[key] = value;
    }
  }
  out << "# " << j.dump() << '\n';
  for (int c = 0; c < log.numColumns(); ++c) {
    out << (c ? "," : "") << log.columns[static_cast<std::size_t>(c)];
  }
  out << '\n';
  char buf[32];
  for (int r = 0; r < log.rows; ++r) {
    for (int c = 0; c < log.numColumns(); ++c) {
      std::snprintf(buf, sizeof buf, "%.17g", log.at(r, c));
      out << (c ? "," : "") << buf;
    }
    out << '\n';
  }
}

}  // namespace softshape::sim
