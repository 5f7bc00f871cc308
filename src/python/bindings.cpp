// The `softshape` Python module's native part (`softshape._softshape`, pybind11, numpy arrays):
// robots and models, the model terms and dynamics, kinematics, the experiment runner with its
// metrics and logs, and the log reader. Library errors are raised as softshape.Error with the
// library's message. The Python package (python/softshape/__init__.py) adds spec dicts and pandas.

#include <memory>
#include <optional>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/core/version.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/dynamics/equilibrium.hpp"
#include "softshape/experiment/metrics.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/log.hpp"

namespace py = pybind11;

namespace softshape::python {
namespace {

/// Raised for every library error (bad input, a missing file, a failed set-up).
PyObject* g_error = nullptr;  // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)

[[noreturn]] void raise(const std::string& message) {
  PyErr_SetString(g_error, message.c_str());
  throw py::error_already_set();
}

template <typename T>
T take(Expected<T> e) {
  if (!e) raise(e.error().message);
  return std::move(*e);
}

/// A robot model with its workspace (Model + Data); every call evaluates at the given state.
class Robot {
 public:
  explicit Robot(const std::string& name_or_path)
      : model_(std::make_shared<Model>(take(buildModel(take(loadRobot(name_or_path)))))),
        data_(*model_) {}

  [[nodiscard]] const Model& model() const { return *model_; }
  [[nodiscard]] std::shared_ptr<const Model> shared() const { return model_; }

  void check(const Eigen::Ref<const VectorX>& v, const char* what) const {
    if (v.size() != model_->nq)
      raise(std::string(what) + " has " + std::to_string(v.size()) +
            " entries: expected nq = " + std::to_string(model_->nq) + " (" + coordinates() + ")");
  }
  [[nodiscard]] std::string coordinates() const {
    std::string s;
    for (int k = 0; k < model_->nq; ++k) s += (k ? ", " : "") + model_->coordinateName(k);
    return s;
  }
  void terms(const VectorX& q, const VectorX& v) {
    check(q, "q");
    check(v, "qdot");
    computeDynamicsTerms(*model_, data_, q, v);
  }
  MatrixX massMatrix(const VectorX& q) {
    terms(q, VectorX::Zero(model_->nq));
    return data_.M;
  }
  MatrixX coriolis(const VectorX& q, const VectorX& v) {
    terms(q, v);
    return data_.C;
  }
  VectorX gravity(const VectorX& q) {
    check(q, "q");
    return computeGravity(*model_, data_, q);
  }
  py::dict energies(const VectorX& q, const VectorX& v) {
    terms(q, v);
    py::dict d;
    d["kinetic"] = data_.kinetic_energy;
    d["gravity"] = data_.gravity_energy;
    d["elastic"] = data_.elastic_energy;
    d["total"] = data_.kinetic_energy + data_.gravity_energy + data_.elastic_energy;
    return d;
  }
  VectorX forward(const VectorX& q, const VectorX& v, const VectorX& tau) {
    check(q, "q");
    check(v, "qdot");
    check(tau, "tau");
    return forwardDynamics(*model_, data_, q, v, tau);
  }
  VectorX inverse(const VectorX& q, const VectorX& v, const VectorX& a) {
    check(q, "q");
    check(v, "qdot");
    check(a, "qddot");
    return inverseDynamics(*model_, data_, q, v, a);
  }
  py::dict inverseDerivatives(const VectorX& q, const VectorX& v, const VectorX& a) {
    check(q, "q");
    check(v, "qdot");
    check(a, "qddot");
    const int n = model_->nq;
    MatrixX dq(n, n);
    MatrixX dv(n, n);
    MatrixX da(n, n);
    inverseDynamicsDerivatives(*model_, q, v, a, dq, dv, da);
    py::dict d;
    d["dtau_dq"] = dq;
    d["dtau_dqdot"] = dv;
    d["dtau_dqddot"] = da;
    return d;
  }
  py::dict forwardJacobians(const VectorX& q, const VectorX& v, const VectorX& tau) {
    check(q, "q");
    check(v, "qdot");
    check(tau, "tau");
    const int n = model_->nq;
    MatrixX dq(n, n);
    MatrixX dv(n, n);
    forwardDynamicsJacobians(*model_, data_, q, v, tau, dq, dv);
    py::dict d;
    d["dqddot_dq"] = dq;
    d["dqddot_dqdot"] = dv;
    return d;
  }
  py::dict equilibrium(const VectorX& tau, const std::optional<VectorX>& q0) {
    check(tau, "tau");
    const VectorX start = q0 ? *q0 : VectorX::Zero(model_->nq);
    check(start, "q0");
    const EquilibriumResult r = solveEquilibrium(*model_, data_, tau, start);
    py::dict d;
    d["status"] = toString(r.status);
    d["q"] = r.q;
    d["residual"] = r.residual;
    d["iterations"] = r.iterations;
    d["message"] = r.message;
    return d;
  }
  py::dict reference(const VectorX& q_u, const std::optional<VectorX>& q_a_guess) {
    if (q_u.size() != model_->numUnactuated())
      raise("q_u has " + std::to_string(q_u.size()) + " entries: expected " +
            std::to_string(model_->numUnactuated()) + " (the passive coordinates)");
    const VectorX guess = q_a_guess ? *q_a_guess : VectorX::Zero(model_->numActuated());
    if (guess.size() != model_->numActuated())
      raise("q_a_guess has " + std::to_string(guess.size()) + " entries: expected " +
            std::to_string(model_->numActuated()));
    const ReferenceResult r = solveUnderactuatedReference(*model_, data_, q_u, guess);
    py::dict d;
    d["status"] = toString(r.status);
    d["q_bar"] = r.q_bar;
    d["q_bar_a"] = r.q_bar_a;
    d["tau_bar_a"] = r.tau_bar_a;
    d["residual"] = r.residual;
    d["condition"] = r.condition;
    d["message"] = r.message;
    return d;
  }
  /// Checks a frame request (q, segment index, σ along it) and runs the kinematics at q.
  void frameAt(const VectorX& q, int segment, double sigma) {
    check(q, "q");
    const int n = static_cast<int>(model_->segments.size());
    if (segment < 0 || segment >= n)
      raise("segment " + std::to_string(segment) + ": expected 0.." + std::to_string(n - 1));
    if (!(sigma >= 0.0 && sigma <= 1.0))
      raise("sigma = " + std::to_string(sigma) + ": expected 0..1 (along the segment)");
    forwardKinematics(*model_, data_, q);
  }
  py::tuple framePose(const VectorX& q, int segment, double sigma) {
    frameAt(q, segment, sigma);
    const Isometry3 pose = softshape::framePose(*model_, data_, q, segment, sigma);
    return py::make_tuple(Vector3(pose.translation()), Matrix3(pose.linear()));
  }
  MatrixX frameJacobian(const VectorX& q, int segment, double sigma) {
    frameAt(q, segment, sigma);
    Eigen::Matrix<double, 6, Eigen::Dynamic> j(6, model_->nq);
    softshape::frameJacobian(*model_, data_, q, segment, sigma, j);
    return j;
  }
  Eigen::MatrixX3d backbone(const VectorX& q, int points_per_segment) {
    check(q, "q");
    if (points_per_segment < 1)
      raise("points_per_segment = " + std::to_string(points_per_segment) + ": expected >= 1");
    forwardKinematics(*model_, data_, q);
    return sampleBackbone(*model_, data_, q, points_per_segment).transpose();
  }

 private:
  std::shared_ptr<Model> model_;
  Data data_;
};

/// One controller (law, gains, deadband, reset) with its memory, on a robot's model.
class Controller {
 public:
  Controller(const Robot& robot,
             const std::string& law,
             const std::string& gains,
             const VectorX& deadband,
             bool reset_integral)
      : model_(robot.shared()), data_(*model_) {
    control::ControllerConfig base;
    base.deadband = deadband;
    base.reset_integral_on_zero_crossing = reset_integral;
    params_ = take(control::makeController(*model_, law, gains, base));
    state_ = control::ControllerState(*model_);
    tau_a_ = VectorX::Zero(model_->numActuated());
  }
  VectorX compute(const VectorX& q, const VectorX& v, const VectorX& q_bar_a, double dt) {
    if (q.size() != model_->nq || v.size() != model_->nq)
      raise("q and qdot: expected nq = " + std::to_string(model_->nq) + " entries each");
    if (q_bar_a.size() != model_->numActuated())
      raise("q_bar_a has " + std::to_string(q_bar_a.size()) + " entries: expected " +
            std::to_string(model_->numActuated()) + " (the actuated coordinates)");
    const control::ControlStatus s =
        control::compute(*model_, data_, params_, state_, q, v, q_bar_a, dt, tau_a_);
    if (!control::isUsable(s)) raise(std::string("controller: ") + control::toString(s));
    return tau_a_;
  }
  void reset() { state_.reset(); }
  [[nodiscard]] VectorX integral() const { return state_.integral; }
  [[nodiscard]] std::string law() const { return control::toString(params_.law); }

 private:
  std::shared_ptr<const Model> model_;
  Data data_;
  control::ControllerParams params_;
  control::ControllerState state_;
  VectorX tau_a_;
};

py::dict tableColumns(const runlog::Table& t) {
  py::dict d;
  for (int c = 0; c < t.numColumns(); ++c) {
    py::array_t<double> a(t.rows);
    auto m = a.mutable_unchecked<1>();
    for (int r = 0; r < t.rows; ++r) m(r) = t.at(r, c);
    d[py::str(t.columns[static_cast<std::size_t>(c)])] = a;
  }
  return d;
}

py::dict stepMetrics(const experiment::StepMetrics& m) {
  py::dict d;
  d["initial"] = m.initial;
  d["target"] = m.target;
  d["step"] = m.step;
  d["steady_state_error_pct"] = m.steady_state_error;
  d["settled"] = m.settled;
  d["settling_time_s"] = m.settled ? py::cast(m.settling_time) : py::none();
  d["overshoot_pct"] = m.overshoot;
  d["peak_time_s"] = std::isfinite(m.peak_time) ? py::cast(m.peak_time) : py::none();
  d["rise_time_s"] = m.rise_time;
  d["steady_state_value"] = m.steady_state_value;
  return d;
}

/// Runs a spec (YAML text) on `robot` (or the spec's robot); returns one dict per case.
py::list runExperiment(const std::string& yaml,
                       const std::string& source,
                       const std::string& robot,
                       const std::string& variant,
                       int jobs,
                       const std::string& backend,
                       const std::string& rig_file) {
  experiment::ExperimentSpec spec = take(experiment::parseExperimentYaml(yaml, source));
  if (!variant.empty()) spec = take(experiment::selectVariant(spec, variant));
  if (!backend.empty()) spec.backend = take(experiment::experimentBackendFromName(backend));
  if (!rig_file.empty()) spec.rig_file = rig_file;
  const Robot r(robot.empty() ? spec.robot : robot);
  if (Status s = experiment::checkSpecForModel(spec, r.model()); !s) raise(s.message());
  experiment::CampaignOptions options;
  options.jobs = jobs;
  std::vector<experiment::CaseResult> results;
  {
    const py::gil_scoped_release release;
    results = experiment::runCampaign(r.model(), spec, options);
  }
  py::list out;
  for (const auto& c : results) {
    py::dict d;
    d["label"] = c.spec.controller.label;
    d["law"] = c.spec.controller.law;
    d["variation"] = c.spec.variation;
    d["status"] = experiment::toString(c.status);
    d["message"] = c.message;
    py::list steps;
    for (const auto& step : c.steps) {
      py::dict sd;
      sd["t_start"] = step.t_start;
      sd["t_end"] = step.t_end;
      sd["target"] = step.target;
      py::dict coords;
      for (std::size_t k = 0; k < step.coordinates.size(); ++k)
        coords[py::str(r.model().coordinateName(static_cast<int>(k)))] =
            stepMetrics(step.coordinates[k]);
      sd["coordinates"] = coords;
      steps.append(sd);
    }
    d["steps"] = steps;
    d["log"] = tableColumns(c.log);
    out.append(d);
  }
  return out;
}

py::tuple readLog(const std::string& path) {
  runlog::LogFile f = take(runlog::readLog(path));
  return py::make_tuple(tableColumns(f.table), f.metadata.dump());
}

}  // namespace
}  // namespace softshape::python

PYBIND11_MODULE(_softshape, m) {
  using namespace softshape;
  using namespace softshape::python;
  m.doc() = "softshape: model-based shape regulation of soft robots (native part).";
  static py::exception<std::runtime_error> error(m, "Error");
  g_error = error.ptr();

  m.def(
      "version", [] { return std::string(version()); }, "The library version, e.g. '0.1.0'.");
  m.def(
      "git_hash", [] { return std::string(gitHash()); }, "The commit the library was built from.");
  m.def("builtin_robots", &listBuiltinRobots, "Names of the built-in robots (robots/*.yaml).");
  m.def("builtin_experiments",
        &experiment::builtinExperimentIds,
        "IDs of the built-in experiments (SI, M2D, ...).");

  py::class_<Robot>(m, "Robot", "A robot model and its workspace (Model + Data).")
      .def(py::init<const std::string&>(),
           py::arg("name_or_path"),
           "A built-in robot ('sv1', 'sv2', ...) or a robot YAML file.")
      .def_property_readonly("name", [](const Robot& r) { return r.model().name; })
      .def_property_readonly(
          "nq",
          [](const Robot& r) { return r.model().nq; },
          "Number of coordinates q = (Δx [rad], Δy [rad], δL [m]) per segment.")
      .def_property_readonly(
          "coordinates",
          [](const Robot& r) {
            std::vector<std::string> names;
            for (int k = 0; k < r.model().nq; ++k) names.push_back(r.model().coordinateName(k));
            return names;
          },
          "Names of the coordinates, e.g. ['S1.dx', 'S1.dy', 'S1.dL'].")
      .def_property_readonly("actuated_indices",
                             [](const Robot& r) { return r.model().actuated_indices; })
      .def_property_readonly("unactuated_indices",
                             [](const Robot& r) { return r.model().unactuated_indices; })
      .def_property_readonly(
          "stiffness",
          [](const Robot& r) { return r.model().stiffness; },
          "diag K [N·m/rad, N·m/rad, N/m per segment], shape (nq,).")
      .def_property_readonly(
          "damping",
          [](const Robot& r) { return r.model().damping; },
          "diag D [N·m·s/rad, N·m·s/rad, N·s/m per segment], shape (nq,).")
      .def("mass_matrix", &Robot::massMatrix, py::arg("q"), "M(q), shape (nq, nq).")
      .def("coriolis",
           &Robot::coriolis,
           py::arg("q"),
           py::arg("qdot"),
           "C(q, q̇) from the Christoffel symbols, shape (nq, nq).")
      .def("gravity", &Robot::gravity, py::arg("q"), "G(q) = ∂U_g/∂q, shape (nq,).")
      .def("energies",
           &Robot::energies,
           py::arg("q"),
           py::arg("qdot"),
           "Kinetic, gravity, elastic and total energy [J].")
      .def("forward_dynamics",
           &Robot::forward,
           py::arg("q"),
           py::arg("qdot"),
           py::arg("tau"),
           "q̈ = M⁻¹(τ − C q̇ − D q̇ − G − K q), shape (nq,).")
      .def("inverse_dynamics",
           &Robot::inverse,
           py::arg("q"),
           py::arg("qdot"),
           py::arg("qddot"),
           "τ = M q̈ + C q̇ + D q̇ + G + K q, shape (nq,).")
      .def("inverse_dynamics_derivatives",
           &Robot::inverseDerivatives,
           py::arg("q"),
           py::arg("qdot"),
           py::arg("qddot"),
           "Exact ∂τ/∂q, ∂τ/∂q̇ (= 2C + D) and ∂τ/∂q̈ (= M) of inverse dynamics, as a dict "
           "{dtau_dq, dtau_dqdot, dtau_dqddot} of (nq, nq) arrays (dual numbers through a "
           "recursive Newton–Euler pass).")
      .def("forward_dynamics_jacobians",
           &Robot::forwardJacobians,
           py::arg("q"),
           py::arg("qdot"),
           py::arg("tau"),
           "Exact ∂q̈/∂q = −M⁻¹ ∂τ/∂q and ∂q̈/∂q̇ = −M⁻¹(2C + D), as a dict {dqddot_dq, "
           "dqddot_dqdot} of (nq, nq) arrays.")
      .def("equilibrium",
           &Robot::equilibrium,
           py::arg("tau"),
           py::arg("q0") = py::none(),
           "Solves G(q) + K q = tau from q0 (default 0): dict status, q, residual [N·m | N], "
           "iterations, message.")
      .def("underactuated_reference",
           &Robot::reference,
           py::arg("q_u"),
           py::arg("q_a_guess") = py::none(),
           "The actuated reference that holds the passive shape q_u at rest: dict status, q_bar "
           "(nq), q_bar_a, tau_bar_a = G_a + K_aa q_bar_a, residual, condition, message.")
      .def("frame_pose",
           &Robot::framePose,
           py::arg("q"),
           py::arg("segment"),
           py::arg("sigma") = 1.0,
           "World pose of segment `segment`'s backbone frame at sigma in [0, 1] (1 = its tip): "
           "(position [m] (3,), rotation (3, 3)).")
      .def("frame_jacobian",
           &Robot::frameJacobian,
           py::arg("q"),
           py::arg("segment"),
           py::arg("sigma") = 1.0,
           "World-frame geometric Jacobian of that frame, (6, nq): rows 0-2 linear [m/s per unit "
           "q̇], rows 3-5 angular [rad/s].")
      .def("backbone",
           &Robot::backbone,
           py::arg("q"),
           py::arg("points_per_segment") = 10,
           "Backbone points [m], world frame, base to tip, shape (N·points_per_segment + 1, 3).");

  py::class_<Controller>(m, "Controller", "One shape controller with its integral memory.")
      .def(py::init<const Robot&, const std::string&, const std::string&, const VectorX&, bool>(),
           py::arg("robot"),
           py::arg("law"),
           py::arg("gains"),
           py::arg("deadband") = VectorX(),
           py::arg("reset_integral") = false,
           "law: pd, pid, pdplus, pidplus, psatid-tanh, psatid-poly; gains "
           "'kp=..,kd=..[,ki=..][,p=..]' [N·m/rad, N·m·s/rad, N·m/(rad·s); per m for dL]; "
           "deadband [rad | m], one value or one per actuated coordinate.")
      .def_property_readonly("law", &Controller::law)
      .def_property_readonly("integral", &Controller::integral, "The integral state (n_a,).")
      .def("compute",
           &Controller::compute,
           py::arg("q"),
           py::arg("qdot"),
           py::arg("q_bar_a"),
           py::arg("dt"),
           "One tick: tau_a (n_a,) from the state (nq each), the actuated target and the period "
           "dt [s] since the last tick.")
      .def("reset", &Controller::reset, "Zeroes the integral and the error memory.");

  m.def("_run_experiment",
        &runExperiment,
        py::arg("yaml"),
        py::arg("source"),
        py::arg("robot") = "",
        py::arg("variant") = "",
        py::arg("jobs") = 1,
        py::arg("backend") = "",
        py::arg("rig_file") = "");
  m.def("_read_log", &readLog, py::arg("path"));
  m.def(
      "_builtin_experiment_text",
      [](const std::string& id, int model) {
        return take(experiment::builtinExperimentText(id, model));
      },
      py::arg("id"),
      py::arg("model"));
}
