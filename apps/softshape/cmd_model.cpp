// `softshape model`: kinematics and dynamics terms of a robot at (q, q̇), as text or JSON.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/validity.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

nlohmann::json toJson(const MatrixX& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json toJson(const VectorX& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

void printMatrix(const char* name, const MatrixX& m) {
  std::printf("%s =\n", name);
  for (Index r = 0; r < m.rows(); ++r) {
    std::printf("  ");
    for (Index c = 0; c < m.cols(); ++c) std::printf(" %13.6e", m(r, c));
    std::printf("\n");
  }
}

}  // namespace

namespace {
void addModelCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("model", "Evaluate kinematics and dynamics terms at (q, q̇)");
  auto robot = std::make_shared<std::string>("sv2");
  auto q_text = std::make_shared<std::string>();
  auto v_text = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--robot", *robot, "built-in robot name (sv1, sv1_rig, sv2) or a robot YAML file")
      ->capture_default_str();
  cmd->add_option(
      "--q", *q_text, "configuration, comma separated (Δx [rad], Δy [rad], δL [m] per segment)");
  cmd->add_option("--qdot", *v_text, "velocity, comma separated (same order and units per second)");
  cmd->add_flag("--json", *json, "print JSON instead of text");
  cmd->callback([=, &exit_code]() {
    auto model = loadModel(*robot);
    if (!model) {
      std::fprintf(stderr, "softshape model: %s\n", model.error().message.c_str());
      exit_code = 2;
      return;
    }
    const Index n = model->nq;
    VectorX q = VectorX::Zero(n);
    VectorX v = VectorX::Zero(n);
    if (!q_text->empty()) {
      auto parsed = parseVector("--q", *q_text, n);
      if (!parsed) {
        std::fprintf(stderr, "softshape model: %s\n", parsed.error().message.c_str());
        exit_code = 2;
        return;
      }
      q = *parsed;
    }
    if (!v_text->empty()) {
      auto parsed = parseVector("--qdot", *v_text, n);
      if (!parsed) {
        std::fprintf(stderr, "softshape model: %s\n", parsed.error().message.c_str());
        exit_code = 2;
        return;
      }
      v = *parsed;
    }
    if (Status st = checkState(*model, q); !st) {
      std::fprintf(stderr, "softshape model: option --q: %s\n", st.message().c_str());
      exit_code = 2;
      return;
    }
    Data data(*model);
    computeDynamicsTerms(*model, data, q, v);
    if (!data.M.allFinite() || !data.C.allFinite() || !data.G.allFinite() ||
        !std::isfinite(data.kinetic_energy)) {
      std::fprintf(stderr,
                   "softshape model: option --qdot: the terms at q̇ = %s are not finite: expected "
                   "a velocity of a physical size\n",
                   describeState(*model, v).c_str());
      exit_code = 2;
      return;
    }
    const MatrixX K = model->stiffness.asDiagonal();
    const MatrixX D = model->damping.asDiagonal();
    if (*json) {
      nlohmann::json out;
      out["robot"] = model->name;
      nlohmann::json names = nlohmann::json::array();
      for (int k = 0; k < n; ++k) names.push_back(model->coordinateName(k));
      out["coordinates"] = names;
      out["q"] = toJson(q);
      out["qdot"] = toJson(v);
      nlohmann::json tips = nlohmann::json::array();
      for (int i = 0; i < model->num_segments; ++i) {
        const auto& T = data.segment_tip[static_cast<std::size_t>(i)];
        tips.push_back({{"segment", model->segments[static_cast<std::size_t>(i)].name},
                        {"position_m", toJson(VectorX(T.translation()))},
                        {"rotation", toJson(MatrixX(T.linear()))}});
      }
      out["tip_poses"] = tips;
      out["M"] = toJson(data.M);
      out["C"] = toJson(data.C);
      out["G"] = toJson(data.G);
      out["K"] = toJson(K);
      out["D"] = toJson(D);
      out["energy_J"] = {{"kinetic", data.kinetic_energy},
                         {"gravity", data.gravity_energy},
                         {"elastic", data.elastic_energy}};
      std::printf("%s\n", out.dump(2).c_str());
      return;
    }
    std::printf(
        "robot %s: %d segments, nq = %d\n", model->name.c_str(), model->num_segments, model->nq);
    std::printf("coordinates:");
    for (int k = 0; k < n; ++k) std::printf(" %s=%.6g", model->coordinateName(k).c_str(), q[k]);
    std::printf("\n");
    for (int i = 0; i < model->num_segments; ++i) {
      const auto& T = data.segment_tip[static_cast<std::size_t>(i)];
      const Vector3 p = T.translation();
      std::printf("tip %s: position [m] (%.6f, %.6f, %.6f)\n",
                  model->segments[static_cast<std::size_t>(i)].name.c_str(),
                  p.x(),
                  p.y(),
                  p.z());
      printMatrix("  rotation", T.linear());
    }
    printMatrix("M", data.M);
    printMatrix("C", data.C);
    printMatrix("G", data.G);
    printMatrix("K", K);
    printMatrix("D", D);
    std::printf("energy [J]: kinetic %.6e, gravity %.6e, elastic %.6e\n",
                data.kinetic_energy,
                data.gravity_energy,
                data.elastic_energy);
  });
}

const SubcommandRegistrar kRegistrar{10, addModelCommand};
}  // namespace

}  // namespace softshape::cli
