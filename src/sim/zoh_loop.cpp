#include "softshape/sim/zoh_loop.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <ostream>

#include "softshape/core/assert.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

namespace softshape::sim {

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

namespace {

/// The metadata object of a LogMetadata.
nlohmann::json metadataJson(const LogMetadata& meta) {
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
  return j;
}

}  // namespace

Expected<TickLog> standardLog(const Model& model, const TickLog& log) {
  auto layout_or = runlog::standardLayout(model);
  if (!layout_or) return layout_or.error();
  const runlog::ColumnLayout& layout = *layout_or;
  TickLog out;
  out.columns = runlog::columnNames(model);
  const int nq = model.nq;
  const int nt = static_cast<int>(layout.f.size());
  const auto& tendons = model.description.tendons;

  // Source column of every destination column (−1: NaN).
  std::vector<int> source(out.columns.size(), -1);
  std::vector<bool> used(log.columns.size(), false);
  const auto take = [&](int dst, const std::string& name) {
    const int c = log.column(name);
    if (c < 0 || dst < 0) return false;
    source[static_cast<std::size_t>(dst)] = c;
    used[static_cast<std::size_t>(c)] = true;
    return true;
  };
  (void)take(layout.t, "t");
  for (int k = 0; k < nq; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const std::string name = model.coordinateName(k);
    (void)take(layout.q[kk], name);
    (void)take(layout.qd[kk], "d_" + name);
    (void)take(layout.q_est[kk], "est." + name);
    (void)take(layout.ref[kk], "ref." + name);
    if (!take(layout.tau[kk], "tau_a." + name)) (void)take(layout.tau[kk], "tau_" + name);
  }
  for (int j = 0; j < nt; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    (void)take(layout.f_cmd[jj], "F_cmd" + std::to_string(j + 1));
    (void)take(layout.f[jj], "F" + std::to_string(j + 1));
    const int motor = jj < tendons.size() ? tendons[jj].motor : -1;
    if (motor >= 0 && static_cast<std::size_t>(motor) < layout.i_cmd.size())
      (void)take(layout.i_cmd[static_cast<std::size_t>(motor)], "i" + std::to_string(j + 1));
  }
  // The commanded generalised force is 0 on unactuated coordinates (when the τ input is absent).
  std::vector<bool> zero_tau(out.columns.size(), false);
  for (int k = 0; k < nq; ++k) {
    const int dst = layout.tau[static_cast<std::size_t>(k)];
    if (source[static_cast<std::size_t>(dst)] < 0) zero_tau[static_cast<std::size_t>(dst)] = true;
  }
  // The loop's unused columns (e.g. "tau_" of a stack run that logged τ_a, the handler's extras).
  for (std::size_t c = 0; c < log.columns.size(); ++c) {
    if (used[c]) continue;
    std::string name = runlog::sanitizeName(log.columns[c]);
    while (out.column(name) >= 0) name = "x_" + name;
    out.columns.push_back(name);
    source.push_back(static_cast<int>(c));
    zero_tau.push_back(false);
  }

  out.reserve(log.rows);
  for (int r = 0; r < log.rows; ++r) {
    const std::span<double> row = out.appendRow();
    for (std::size_t c = 0; c < source.size(); ++c) {
      if (source[c] >= 0)
        row[c] = log.at(r, source[c]);
      else if (zero_tau[c])
        row[c] = 0.0;
    }
  }
  return out;
}

Status writeLogCsv(const std::string& path,
                   const Model& model,
                   const TickLog& log,
                   const LogMetadata& meta) {
  auto table = standardLog(model, log);
  if (!table) return Error{path + ": " + table.error().message};
  nlohmann::json j = metadataJson(meta);
  if (!j.contains("backend")) j["backend"] = "sim";
  if (!j.contains("robot_source") && !model.description.source.empty())
    j["robot_source"] = model.description.source;
  return runlog::writeLog(path, *table, j);
}

void writeLogCsv(std::ostream& out, const TickLog& log, const LogMetadata& meta) {
  out << "# " << metadataJson(meta).dump() << '\n';
  runlog::writeCsv(out, log);
}

}  // namespace softshape::sim
