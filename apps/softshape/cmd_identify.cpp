// `softshape identify`: stiffness (equilibrium) then damping (equation of motion) from a log.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <limits>
#include <memory>

#include "softshape/ident/identification.hpp"
#include "softshape/runlog/log.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct IdentifyArgs {
  std::string robot{"sv2"};
  std::string log;
  std::string parametrization{"segment"};
  int smooth{1};
  double v_tol{ident::IdentificationOptions{}.steady_velocity_tolerance};
  double v_tol_elongation{ident::IdentificationOptions{}.steady_elongation_velocity_tolerance};
};

int fail(const std::string& message) {
  std::fprintf(stderr, "softshape identify: %s\n", message.c_str());
  return 2;
}

int runIdentify(const IdentifyArgs& a, bool robot_given) {
  // The robot: --robot, else the one the log's sidecar names, else the default.
  auto log_file = runlog::readLog(a.log);
  if (!log_file) return fail(log_file.error().message);
  std::string robot = a.robot;
  if (!robot_given && log_file->metadata.contains("robot") &&
      log_file->metadata["robot"].is_string())
    robot = log_file->metadata["robot"].get<std::string>();
  auto model_or = loadModel(robot);
  if (!model_or) return fail(model_or.error().message);
  const Model& model = *model_or;
  ident::IdentificationOptions o;
  if (a.parametrization == "segment")
    o.parametrization = ident::Parametrization::kSegment;
  else if (a.parametrization == "diagonal")
    o.parametrization = ident::Parametrization::kDiagonal;
  else
    return fail("option --parametrization: value '" + a.parametrization +
                "': expected segment or diagonal");
  if (a.smooth % 2 == 0)
    return fail("option --smooth: value '" + std::to_string(a.smooth) +
                "': expected an odd integer ≥ 1");
  o.smoothing_window = a.smooth;
  o.steady_velocity_tolerance = a.v_tol;
  o.steady_elongation_velocity_tolerance = a.v_tol_elongation;
  auto data = ident::dataFromLogFile(model, *log_file);
  if (!data) return fail(data.error().message);
  auto r = ident::identifyParameters(model, *data, o);
  if (!r) {
    std::fprintf(stderr, "softshape identify: %s\n", r.error().message.c_str());
    return 1;
  }
  std::printf("softshape identify: robot %s, log %s, %zu samples (%d steady)\n",
              model.name.c_str(),
              a.log.c_str(),
              data->t.size(),
              r->steady_samples);
  std::printf("  %-12s %14s %14s %14s  %s\n", "parameter", "value", "std. error", "model", "unit");
  const bool per_segment = o.parametrization == ident::Parametrization::kSegment;
  for (std::size_t j = 0; j < r->stiffness.size(); ++j) {
    const auto& p = r->stiffness[j];
    const double nominal =
        per_segment ? model.segments[j].youngs_modulus : model.stiffness[static_cast<Index>(j)];
    std::printf("  %-12s %14.6g %14.3g %14.6g  %s\n",
                p.name.c_str(),
                p.value,
                p.standard_error,
                nominal,
                p.unit.c_str());
  }
  for (std::size_t j = 0; j < r->damping.size(); ++j) {
    const auto& p = r->damping[j];
    double nominal = 0.0;
    if (per_segment) {
      nominal = model.segments[j].damping_eta;
    } else {
      nominal = model.damping[static_cast<Index>(j)];
    }
    std::printf("  %-12s %14.6g %14.3g %14.6g  %s\n",
                p.name.c_str(),
                p.value,
                p.standard_error,
                nominal,
                p.unit.c_str());
  }
  std::printf("  residual RMS: stiffness %.3g (rank %d), damping %.3g (rank %d)\n",
              r->stiffness_rms,
              r->stiffness_rank,
              r->damping_rms,
              r->damping_rank);
  std::printf("  %-10s %14s %14s\n", "coord", "K", "D");
  for (int k = 0; k < model.nq; ++k)
    std::printf("  %-10s %14.6g %14.6g\n",
                model.coordinateName(k).c_str(),
                r->stiffness_diagonal[k],
                r->damping_diagonal[k]);
  return 0;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

void addIdentifyCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<IdentifyArgs>();
  auto* cmd = app.add_subcommand(
      "identify", "Identify stiffness (equilibrium) and damping (equation of motion) from a log");
  cmd->add_option(
         "--robot",
         args->robot,
         "built-in robot (sv1, sv1_rig, sv2) or robot YAML file (default: the log's sidecar's, "
         "else sv2); must be the robot the log was recorded on")
      ->capture_default_str();
  cmd->add_option("--log", args->log, "CSV log (softshape simulate --out …)")->required();
  cmd->add_option("--parametrization",
                  args->parametrization,
                  "segment (E [Pa], eta [s] per segment) or diagonal (K, D per coordinate)")
      ->capture_default_str();
  cmd->add_option("--smooth", args->smooth, "centred moving-average window (odd, 1 = none)")
      ->capture_default_str()
      ->check(integerIn(1));
  cmd->add_option("--steady-velocity", args->v_tol, "steady-state |q̇| of angles [rad/s], > 0")
      ->capture_default_str()
      ->check(numberIn(0.0, kInf, "rad/s", true));
  cmd->add_option("--steady-velocity-dl",
                  args->v_tol_elongation,
                  "steady-state |q̇| of elongations [m/s], > 0")
      ->capture_default_str()
      ->check(numberIn(0.0, kInf, "m/s", true));
  cmd->callback(
      [args, cmd, &exit_code]() { exit_code = runIdentify(*args, cmd->count("--robot") > 0); });
}

const SubcommandRegistrar kRegistrar{50, addIdentifyCommand};

}  // namespace
}  // namespace softshape::cli
