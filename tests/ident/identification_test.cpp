// Identification: simulate the robot with known, perturbed E and η (±20 %), identify them from the
// log and recover them; rank and error cases; the CSV round trip.
#include "softshape/ident/identification.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"
#include "softshape/sim/integrator.hpp"

namespace softshape::ident {
namespace {

Model perturbed(const std::string& robot,
                const std::vector<double>& e_factor,
                const std::vector<double>& eta_factor) {
  RobotDescription d = loadRobot(robot).value();
  for (std::size_t i = 0; i < d.segments.size(); ++i) {
    d.segments[i].youngs_modulus *= e_factor[i];
    d.segments[i].damping_eta = *d.segments[i].damping_eta * eta_factor[i];
  }
  return buildModel(d).value();
}

/// PD+ on the nominal model drives the (perturbed) plant through a sequence of actuated set-points
/// through the one closed loop (loop::ClosedLoop on a loop::SimBackend of the plant model), on
/// either path; returns the run log (runlog's standard columns).
runlog::Table runClosedLoop(const Model& nominal,
                            const Model& plant_model,
                            const std::vector<control::Setpoint>& setpoints,
                            loop::ControlPath path,
                            const std::string& gains,
                            const loop::SimBackendOptions& backend_options) {
  auto reference = control::SetpointReference::create(nominal, setpoints).value();
  auto params = control::makeController(nominal, "pdplus", gains).value();
  loop::LoopOptions lo;
  lo.path = path;
  lo.period = 0.01;
  lo.duration = 0.0;
  for (const auto& s : setpoints) lo.duration += s.hold_time;
  auto closed_loop = loop::ClosedLoop::create(nominal, params, reference, lo);
  EXPECT_TRUE(closed_loop) << closed_loop.error().message;
  if (!closed_loop) return {};
  auto backend = loop::SimBackend::create(plant_model, backend_options);
  EXPECT_TRUE(backend) << backend.error().message;
  if (!backend) return {};
  const loop::LoopResult result = closed_loop->run(**backend);
  EXPECT_EQ(result.status, loop::LoopStatus::kCompleted) << result.message;
  EXPECT_EQ(result.unusable_ticks, 0);
  return closed_loop->log();
}

/// SDIRK at rtol 1e-7, noise-free sensors unless the caller adds noise.
loop::SimBackendOptions accurateBackend() {
  loop::SimBackendOptions o;
  o.integrator = sim::IntegratorKind::kSdirk;
  o.integrator_options.rtol = 1e-7;
  o.integrator_options.atol = 1e-10;
  return o;
}

/// The torque-path experiment of most tests: PD+ (kp=15, kd=0.5), τ_a as a generalised force,
/// 100 Hz hold, SDIRK at rtol 1e-7.
runlog::Table simulate(const Model& nominal,
                       const Model& plant_model,
                       const std::vector<control::Setpoint>& setpoints) {
  return runClosedLoop(nominal,
                       plant_model,
                       setpoints,
                       loop::ControlPath::kTorque,
                       "kp=15,kd=0.5",
                       accurateBackend());
}

/// `log` (standard columns) in the OLD simulator's column names: t, <coord> (S1.dx), d_<coord>,
/// F_cmd<j>, F<j>, i<m>, tau_<coord>, 1-based tendon and motor numbers; NaN written as 0 (the old
/// simulator had no NaN).
runlog::Table oldFormatLog(const Model& model, const runlog::Table& log) {
  const auto coords = runlog::coordinateIds(model);
  const auto tendons = runlog::tendonIds(model);
  const auto motors = runlog::motorIds(model);
  std::vector<std::pair<std::string, std::string>> names{{"t", "t"}};  // old, standard
  for (int k = 0; k < model.nq; ++k)
    names.emplace_back(model.coordinateName(k), "q_" + coords[static_cast<std::size_t>(k)]);
  for (int k = 0; k < model.nq; ++k)
    names.emplace_back("d_" + model.coordinateName(k), "qd_" + coords[static_cast<std::size_t>(k)]);
  for (std::size_t j = 0; j < tendons.size(); ++j)
    names.emplace_back("F_cmd" + std::to_string(j + 1), "F_cmd_" + tendons[j]);
  for (std::size_t j = 0; j < tendons.size(); ++j)
    names.emplace_back("F" + std::to_string(j + 1), "F_" + tendons[j]);
  for (std::size_t m = 0; m < motors.size(); ++m)
    names.emplace_back("i" + std::to_string(m + 1), "i_cmd_" + motors[m]);
  for (int k = 0; k < model.nq; ++k)
    names.emplace_back("tau_" + model.coordinateName(k),
                       "tau_" + coords[static_cast<std::size_t>(k)]);
  runlog::Table old;
  std::vector<int> source;
  for (const auto& [old_name, standard_name] : names) {
    old.columns.push_back(old_name);
    source.push_back(log.column(standard_name));
    EXPECT_GE(source.back(), 0) << standard_name;
  }
  old.reserve(log.rows);
  for (int r = 0; r < log.rows; ++r) {
    const std::span<double> row = old.appendRow();
    for (std::size_t c = 0; c < source.size(); ++c) {
      const double v = source[c] >= 0 ? log.at(r, source[c]) : 0.0;
      row[c] = std::isfinite(v) ? v : 0.0;
    }
  }
  return old;
}

/// Writes an OLD-format log file: a "# {json}" metadata first line, then the CSV of `old`.
void writeOldLogCsv(const std::string& path, const runlog::Table& old, const nlohmann::json& meta) {
  std::ofstream out(path);
  out << "# " << meta.dump() << '\n';
  runlog::writeCsv(out, old);
}

/// Writes `log` with the metadata a bare ClosedLoop run needs (robot, path, backend) and reads it
/// back for identification.
Expected<IdentificationData> throughFile(const Model& nominal,
                                         const runlog::Table& log,
                                         loop::ControlPath path,
                                         const std::string& name) {
  const std::string file = (std::filesystem::temp_directory_path() / name).string();
  const nlohmann::json meta = {
      {"robot", nominal.name}, {"path", loop::toString(path)}, {"backend", "sim"}};
  if (Status st = runlog::writeLog(file, log, meta); !st) return Error{st.message()};
  auto data = readLogCsv(nominal, file);
  std::filesystem::remove(file);
  std::filesystem::remove(runlog::sidecarPath(file));
  return data;
}

std::vector<control::Setpoint> sv1Sequence() {
  return {{(VectorX(3) << 0.2, 0.0, 0.0).finished(), 4.0},
          {(VectorX(3) << 0.0, 0.15, -0.003).finished(), 4.0},
          {(VectorX(3) << -0.1, -0.2, 0.002).finished(), 4.0},
          {(VectorX(3) << 0.15, 0.1, -0.005).finished(), 4.0}};
}

// Tolerances: the simulation is noise-free (SDIRK rtol 1e-7), so the errors come from (a) the
// steady samples' residual velocity (|q̇| < 1e-3 rad/s, 1e-4 m/s), whose damping force the
// refinement passes subtract, and (b) the interval-averaged equation of motion, exact for the
// linear terms and O(h²) for M, C, G along the trajectory. Measured: ~2e-6 relative on E and η.
// 1e-3 leaves a wide margin for integrator tolerance while a ±20 % error fails by 200×.
TEST(IdentificationTest, RecoversPerturbedStiffnessAndDampingOfSv1) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  const Model truth = perturbed("sv1", {1.2}, {0.8});
  const runlog::Table log = simulate(nominal, truth, sv1Sequence());
  auto data = dataFromLog(nominal, log);
  ASSERT_TRUE(data) << data.error().message;
  auto r = identifyParameters(nominal, *data);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->stiffness.size(), 1U);
  ASSERT_EQ(r->damping.size(), 1U);
  EXPECT_EQ(r->stiffness_rank, 1);
  EXPECT_EQ(r->damping_rank, 1);
  const double e_true = truth.description.segments[0].youngs_modulus;
  const double eta_true = *truth.description.segments[0].damping_eta;
  std::printf("E rel. error %.2e (se %.2e), eta rel. error %.2e (se %.2e), %d steady samples\n",
              r->stiffness[0].value / e_true - 1.0,
              r->stiffness[0].standard_error / e_true,
              r->damping[0].value / eta_true - 1.0,
              r->damping[0].standard_error / eta_true,
              r->steady_samples);
  EXPECT_EQ(r->stiffness[0].name, "S1.E");
  EXPECT_NEAR(r->stiffness[0].value / e_true, 1.0, 1e-3);
  EXPECT_NEAR(r->damping[0].value / eta_true, 1.0, 1e-3);
  EXPECT_GT(r->stiffness[0].standard_error, 0.0);
  EXPECT_LT(r->stiffness[0].standard_error, 1e-3 * e_true);
  EXPECT_GT(r->damping[0].standard_error, 0.0);
  EXPECT_GT(r->steady_samples, 20);
  for (int k = 0; k < truth.nq; ++k) {
    EXPECT_NEAR(r->stiffness_diagonal[k] / truth.stiffness[k], 1.0, 1e-3) << k;
    EXPECT_NEAR(r->damping_diagonal[k] / truth.damping[k], 1.0, 1e-3) << k;
  }
}

TEST(IdentificationTest, RecoversBothSegmentsOfSv2WithAPassiveSegment) {
  // S1 actuated, S2 passive (τ_u = 0: its stiffness is seen through gravity and its damping
  // through the motion the coupling induces). Set-points on the actuated S1.
  const Model nominal = buildModel(loadRobot("sv2").value()).value();
  const Model truth = perturbed("sv2", {1.2, 0.8}, {0.8, 1.2});
  const std::vector<control::Setpoint> sequence{
      {(VectorX(3) << 0.25, 0.0, 0.0).finished(), 4.0},
      {(VectorX(3) << 0.0, -0.2, -0.003).finished(), 4.0},
      {(VectorX(3) << -0.15, 0.1, 0.002).finished(), 4.0}};
  auto data = dataFromLog(nominal, simulate(nominal, truth, sequence));
  ASSERT_TRUE(data) << data.error().message;
  IdentificationOptions o;
  // The lightly damped passive S2 rings for long: looser steady thresholds, whose larger D q̇ bias
  // the refinement passes remove (measured ≤ 2e-4 relative; 5e-3 keeps a 25× margin).
  o.steady_velocity_tolerance = 2e-2;
  o.steady_acceleration_tolerance = 0.5;
  o.steady_elongation_velocity_tolerance = 1e-3;
  auto r = identifyParameters(nominal, *data, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->stiffness_rank, 2);
  EXPECT_EQ(r->damping_rank, 2);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& seg = truth.description.segments[i];
    std::printf("%s rel. error %.2e, %s rel. error %.2e\n",
                r->stiffness[i].name.c_str(),
                r->stiffness[i].value / seg.youngs_modulus - 1.0,
                r->damping[i].name.c_str(),
                r->damping[i].value / *seg.damping_eta - 1.0);
    EXPECT_NEAR(r->stiffness[i].value / seg.youngs_modulus, 1.0, 5e-3) << i;
    EXPECT_NEAR(r->damping[i].value / *seg.damping_eta, 1.0, 5e-3) << i;
  }
}

TEST(IdentificationTest, DiagonalParametrisationRecoversEachCoordinate) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  const Model truth = perturbed("sv1", {0.8}, {1.2});
  auto data = dataFromLog(nominal, simulate(nominal, truth, sv1Sequence()));
  ASSERT_TRUE(data);
  IdentificationOptions o;
  o.parametrization = Parametrization::kDiagonal;
  auto r = identifyParameters(nominal, *data, o);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->stiffness.size(), 3U);
  EXPECT_EQ(r->stiffness_rank, 3);
  EXPECT_EQ(r->damping_rank, 3);
  EXPECT_EQ(r->stiffness[2].name, "K[S1.dL]");
  EXPECT_EQ(r->stiffness[2].unit, "N/m");
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r->stiffness[static_cast<std::size_t>(k)].value / truth.stiffness[k], 1.0, 1e-3);
    EXPECT_NEAR(r->damping[static_cast<std::size_t>(k)].value / truth.damping[k], 1.0, 1e-3);
  }
}

TEST(IdentificationTest, UnexcitedDataIsRankDeficient) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  // Only Δx moves: Δy and δL stay at 0, so their per-coordinate parameters are not identifiable,
  // while the per-segment modulus still is (one parameter, excited through Δx).
  const std::vector<control::Setpoint> only_dx{{(VectorX(3) << 0.2, 0.0, 0.0).finished(), 4.0},
                                               {(VectorX(3) << -0.1, 0.0, 0.0).finished(), 4.0}};
  auto data = dataFromLog(nominal, simulate(nominal, nominal, only_dx));
  ASSERT_TRUE(data);
  IdentificationOptions o;
  o.parametrization = Parametrization::kDiagonal;
  auto r = identifyParameters(nominal, *data, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not excited"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("K[S1.dy]"), std::string::npos) << r.error().message;
  auto seg = identifyParameters(nominal, *data);
  ASSERT_TRUE(seg) << seg.error().message;
  EXPECT_EQ(seg->stiffness_rank, 1);
  EXPECT_NEAR(seg->stiffness[0].value / nominal.description.segments[0].youngs_modulus, 1.0, 1e-3);

  // No steady state at all.
  IdentificationData moving = *data;
  moving.qdot.array() += 1.0;
  EXPECT_FALSE(identifyParameters(nominal, moving));
  // Wrong sizes.
  IdentificationData bad = *data;
  bad.q.conservativeResize(bad.q.rows(), 2);
  EXPECT_FALSE(identifyParameters(nominal, bad));
  o.smoothing_window = 4;
  EXPECT_FALSE(identifyParameters(nominal, *data, o));
}

// Identifiability beyond rank: Δy excited 5e-9 as much as in a normal run passes the rank test
// (relative tolerance 1e-9) but leaves the regressor's condition number beyond kMaxCondition: its
// K and D would be noise, so identification refuses, naming the condition number.
TEST(IdentificationTest, IllConditionedDataIsRefused) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  auto data = dataFromLog(nominal, simulate(nominal, nominal, sv1Sequence()));
  ASSERT_TRUE(data);
  IdentificationData faint = *data;
  faint.q.col(1) *= 5e-9;
  faint.qdot.col(1) *= 5e-9;
  IdentificationOptions o;
  o.parametrization = Parametrization::kDiagonal;
  auto r = identifyParameters(nominal, faint, o);
  ASSERT_FALSE(r) << "K[S1.dy] = " << r->stiffness[1].value << " ± "
                  << r->stiffness[1].standard_error;
  EXPECT_NE(r.error().message.find("condition number"), std::string::npos) << r.error().message;
  // The well-excited data of the same run stays identifiable per segment, and reports the
  // condition numbers it was judged by.
  auto seg = identifyParameters(nominal, *data);
  ASSERT_TRUE(seg) << seg.error().message;
  EXPECT_GE(seg->stiffness_condition, 1.0);
  EXPECT_LE(seg->stiffness_condition, kMaxCondition);
  EXPECT_LE(seg->damping_condition, kMaxCondition);
}

// A log must carry the force columns its control path needs (a missing one is not read as zero
// force) and must have been recorded on the robot it is identified with.
TEST(IdentificationTest, RefusesLogsWithoutTheirForceColumnsOrOfAnotherRobot) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  const runlog::Table log =
      simulate(nominal, nominal, {{(VectorX(3) << 0.1, 0.05, 0.0).finished(), 0.5}});
  ASSERT_TRUE(dataFromLog(nominal, log, "torque"));
  runlog::Table no_tau = log;
  no_tau.columns[static_cast<std::size_t>(no_tau.column("tau_S1_dx"))] = "renamed";
  auto torque = dataFromLog(nominal, no_tau, "torque");
  ASSERT_FALSE(torque);
  EXPECT_NE(torque.error().message.find("no column 'tau_S1_dx'"), std::string::npos)
      << torque.error().message;
  // The stack path needs the tensions, not tau_.
  EXPECT_TRUE(dataFromLog(nominal, no_tau, "stack"));
  runlog::Table no_f = log;
  no_f.columns[static_cast<std::size_t>(no_f.column("F_T2"))] = "renamed";
  auto stack = dataFromLog(nominal, no_f, "stack");
  ASSERT_FALSE(stack);
  EXPECT_NE(stack.error().message.find("no column 'F_T2'"), std::string::npos)
      << stack.error().message;

  const std::string path =
      (std::filesystem::temp_directory_path() / "softshape_ident_other_robot.csv").string();
  ASSERT_TRUE(runlog::writeLog(path, log, {{"robot", "sv2"}, {"path", "torque"}}));
  auto other = readLogCsv(nominal, path);
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("recorded on robot 'sv2'"), std::string::npos)
      << other.error().message;
  ASSERT_TRUE(runlog::writeLog(path, log, {{"robot", "sv1"}, {"path", "torque"}}));
  EXPECT_TRUE(readLogCsv(nominal, path));
  std::filesystem::remove(path);
  std::filesystem::remove(runlog::sidecarPath(path));
}

// Torque path through the one loop and a written log: the same experiment as the first test,
// so the same tolerance (the file holds %.17g, the round trip is exact).
TEST(IdentificationTest, RecoversSv1FromAWrittenTorquePathLog) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  const Model truth = perturbed("sv1", {1.2}, {0.8});
  const runlog::Table log = runClosedLoop(
      nominal, truth, sv1Sequence(), loop::ControlPath::kTorque, "kp=15,kd=0.5", accurateBackend());
  auto data = throughFile(nominal, log, loop::ControlPath::kTorque, "softshape_ident_torque.csv");
  ASSERT_TRUE(data) << data.error().message;
  auto r = identifyParameters(nominal, *data);
  ASSERT_TRUE(r) << r.error().message;
  const double e_true = truth.description.segments[0].youngs_modulus;
  const double eta_true = *truth.description.segments[0].damping_eta;
  std::printf("torque path: E rel. error %.2e, eta rel. error %.2e, %d steady samples\n",
              r->stiffness[0].value / e_true - 1.0,
              r->damping[0].value / eta_true - 1.0,
              r->steady_samples);
  EXPECT_NEAR(r->stiffness[0].value / e_true, 1.0, 1e-3);
  EXPECT_NEAR(r->damping[0].value / eta_true, 1.0, 1e-3);
}

// Stack path: IMU and encoder models → estimator → PD+ → allocation → quantised currents → motor
// model, with IMU noise; the log's tau_ is the controller's command, τ = J_T F_ (the applied
// tension). Set-points with δL < 0 (tendons only pull) held 3 s each.
TEST(IdentificationTest, RecoversSv1FromAWrittenStackPathLog) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  const Model truth = perturbed("sv1", {1.25}, {0.75});
  const std::vector<control::Setpoint> sequence{
      {(VectorX(3) << 0.2, 0.0, -0.002).finished(), 3.0},
      {(VectorX(3) << 0.0, 0.15, -0.003).finished(), 3.0},
      {(VectorX(3) << -0.1, -0.2, -0.002).finished(), 3.0},
      {(VectorX(3) << 0.15, 0.1, -0.004).finished(), 3.0},
      {(VectorX(3) << -0.2, 0.05, -0.003).finished(), 3.0}};
  loop::SimBackendOptions bo = accurateBackend();
  bo.imu = {0.002, 0.0, 0.0, 100.0};
  bo.seed = 11;
  const runlog::Table log =
      runClosedLoop(nominal, truth, sequence, loop::ControlPath::kStack, "kp=15,kd=0.5", bo);
  auto data = throughFile(nominal, log, loop::ControlPath::kStack, "softshape_ident_stack.csv");
  ASSERT_TRUE(data) << data.error().message;
  // The robot never comes to rest on this path: the IMU noise reaches the controller through the
  // estimated velocity (q̇_est std ≈ 0.15 rad/s), the tensions dither by ≈ ±4 N about their mean
  // (current LSB ≈ 0.7 N) and the true q̇ keeps a std of ≈ 0.04 rad/s at every hold, so no sample
  // passes the default |q̇| < 1e-3 rad/s. Quasi-static samples are those within 0.1 rad/s,
  // 10 rad/s² (δL: 0.01 m/s, 1 m/s²) of rest; their damping force is removed by the refinement
  // passes and their inertial force is zero-mean noise.
  IdentificationOptions o;
  o.steady_velocity_tolerance = 0.1;
  o.steady_acceleration_tolerance = 10.0;
  o.steady_elongation_velocity_tolerance = 0.01;
  o.steady_elongation_acceleration_tolerance = 1.0;
  // The sidecar's "path": "stack" selects τ = J_T F_ (tau_ is the command realised through F_).
  auto double_counted = dataFromLog(nominal, log, "torque");
  ASSERT_TRUE(double_counted);
  EXPECT_NE(double_counted->tau, data->tau);
  auto strict = identifyParameters(nominal, *data);
  ASSERT_FALSE(strict);
  EXPECT_NE(strict.error().message.find("0 steady-state samples"), std::string::npos)
      << strict.error().message;
  auto r = identifyParameters(nominal, *data, o);
  ASSERT_TRUE(r) << r.error().message;
  const double e_true = truth.description.segments[0].youngs_modulus;
  const double eta_true = *truth.description.segments[0].damping_eta;
  std::printf(
      "stack path: E rel. error %.2e (se %.2e), eta rel. error %.2e (se %.2e), %d steady "
      "samples\n",
      r->stiffness[0].value / e_true - 1.0,
      r->stiffness[0].standard_error / e_true,
      r->damping[0].value / eta_true - 1.0,
      r->damping[0].standard_error / eta_true,
      r->steady_samples);
  // Tolerance: τ = J_T F_ is the applied (quantised) tension and q_ the true state, so nothing is
  // biased; the error is the noise-driven scatter of the quasi-static rows, which the standard
  // error of E reports (≈ 2.2e-3 relative). Seeds 1–4 and 11 gave |E error| ≤ 6.9e-3 (η's error
  // mirrors E's: D = η K itself is identified to ~1e-5). 1e-2 is ≈ 4.5 standard errors, and the
  // nominal values (25 % off) fail by 25×.
  EXPECT_NEAR(r->stiffness[0].value / e_true, 1.0, 1e-2);
  EXPECT_NEAR(r->damping[0].value / eta_true, 1.0, 1e-2);
  EXPECT_LT(std::abs(r->stiffness[0].value - e_true), 5.0 * r->stiffness[0].standard_error);
  for (int k = 0; k < truth.nq; ++k)
    EXPECT_NEAR(r->damping_diagonal[k] / truth.damping[k], 1.0, 1e-3) << k;
}

TEST(IdentificationTest, CsvRoundTripAndErrors) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  const runlog::Table log =
      simulate(nominal, nominal, {{(VectorX(3) << 0.1, 0.05, 0.0).finished(), 0.5}});
  const runlog::Table old = oldFormatLog(nominal, log);
  const auto dir = std::filesystem::temp_directory_path();
  const std::string path = (dir / "softshape_ident_roundtrip.csv").string();
  writeOldLogCsv(
      path, old, {{"robot", "sv1"}, {"integrator", "sdirk"}, {"seed", 0}, {"version", "0.1.0"}});
  auto from_file = readLogCsv(nominal, path);  // the old format
  auto direct = dataFromLog(nominal, log);     // the standard columns
  ASSERT_TRUE(from_file) << from_file.error().message;
  ASSERT_TRUE(direct);
  EXPECT_EQ(from_file->t, direct->t);
  EXPECT_EQ(from_file->q, direct->q);
  EXPECT_EQ(from_file->qdot, direct->qdot);
  EXPECT_EQ(from_file->tau, direct->tau);
  // τ is the logged generalised force on the actuated coordinates (tendons unused here).
  const int c = old.column("tau_S1.dx");
  ASSERT_GE(c, 0);
  EXPECT_EQ(direct->tau(3, 0), old.at(3, c));
  EXPECT_EQ(from_file->tau(3, 0), old.at(3, c));

  {
    std::ofstream out(path);
    out << "t,S1.dx,d_S1.dx\n0,0,0\n0.01,abc,0\n";
  }
  auto broken = readLogCsv(nominal, path);
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.error().message.find(path + ":3:6:"), std::string::npos)
      << broken.error().message;
  {
    std::ofstream out(path);
    out << "t,S1.dx,d_S1.dx\n0,0,0\n0.01,0,0\n0.02,0,0\n";
  }
  auto missing = readLogCsv(nominal, path);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("S1.dy"), std::string::npos) << missing.error().message;
  std::filesystem::remove(path);
  EXPECT_FALSE(readLogCsv(nominal, path));
}

TEST(IdentificationTest, ReadsTheStandardLogFormat) {
  const Model nominal = buildModel(loadRobot("sv1").value()).value();
  const runlog::Table log =
      simulate(nominal, nominal, {{(VectorX(3) << 0.1, 0.05, 0.0).finished(), 0.5}});
  const runlog::Table old = oldFormatLog(nominal, log);
  const auto dir = std::filesystem::temp_directory_path();
  const std::string path = (dir / "softshape_ident_standard.csv").string();
  const std::string old_path = (dir / "softshape_ident_standard_old.csv").string();
  ASSERT_TRUE(runlog::writeLog(
      path, log, {{"robot", "sv1"}, {"integrator", "sdirk"}, {"seed", 7}, {"backend", "sim"}}));
  writeOldLogCsv(old_path, old, {{"robot", "sv1"}, {"integrator", "sdirk"}, {"seed", 7}});
  // The standard and the old format of the same run give the same data.
  auto from_file = readLogCsv(nominal, path);
  auto from_old = readLogCsv(nominal, old_path);
  ASSERT_TRUE(from_file) << from_file.error().message;
  ASSERT_TRUE(from_old) << from_old.error().message;
  EXPECT_EQ(from_file->t, from_old->t);
  EXPECT_EQ(from_file->q, from_old->q);
  EXPECT_EQ(from_file->qdot, from_old->qdot);
  EXPECT_EQ(from_file->tau, from_old->tau);

  // The file holds the standard columns first, the old columns' values under the new names, NaN
  // where the simulation has no value.
  auto file = runlog::readLog(path);
  ASSERT_TRUE(file) << file.error().message;
  const auto names = runlog::columnNames(nominal);
  ASSERT_GE(file->table.columns.size(), names.size());
  EXPECT_TRUE(std::equal(names.begin(), names.end(), file->table.columns.begin()));
  EXPECT_EQ(file->table.rows, old.rows);
  EXPECT_EQ(file->metadata["backend"], "sim");
  EXPECT_EQ(file->metadata["seed"], 7);
  const int r = old.rows / 2;
  EXPECT_EQ(file->table.at(r, file->table.column("q_S1_dy")), old.at(r, old.column("S1.dy")));
  EXPECT_EQ(file->table.at(r, file->table.column("qd_S1_dL")), old.at(r, old.column("d_S1.dL")));
  EXPECT_EQ(file->table.at(r, file->table.column("F_T3")), old.at(r, old.column("F3")));
  EXPECT_TRUE(std::isnan(file->table.at(r, file->table.column("i_M1"))));
  EXPECT_TRUE(std::isnan(file->table.at(r, file->table.column("tick_io_s"))));

  // A standard log without a state column: the error names the column and the file.
  runlog::Table broken = log;
  broken.columns[static_cast<std::size_t>(broken.column("qd_S1_dy"))] = "qd_renamed";
  ASSERT_TRUE(runlog::writeLog(path, broken, {}));
  auto missing = readLogCsv(nominal, path);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("qd_S1_dy"), std::string::npos) << missing.error().message;
  EXPECT_NE(missing.error().message.find(path), std::string::npos) << missing.error().message;
  std::filesystem::remove(path);
  std::filesystem::remove(runlog::sidecarPath(path));
  std::filesystem::remove(old_path);
}

}  // namespace
}  // namespace softshape::ident
