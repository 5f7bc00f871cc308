// Loads the built-in SV2 robot from an installed softshape, evaluates its dynamics at a bent
// configuration, checks that M is symmetric positive definite, and simulates one second of PD+
// toward a passive target through the experiment runner. Exit status 0 when everything agrees.
#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <string>

#include "softshape/core/version.hpp"
#include "softshape/core/version_config.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"

int main() {
  using namespace softshape;
  auto description = loadRobot("sv2");
  if (!description) {
    std::fprintf(stderr, "%s\n", description.error().message.c_str());
    return 1;
  }
  auto model = buildModel(*description);
  if (!model) {
    std::fprintf(stderr, "%s\n", model.error().message.c_str());
    return 1;
  }
  static_assert(SOFTSHAPE_VERSION_MAJOR == 0 && SOFTSHAPE_VERSION_MINOR >= 1);
  if (std::string(version()) != SOFTSHAPE_VERSION_STRING) return 1;  // header and library agree
  Data data(*model);
  VectorX q(model->nq);
  q << 0.3, -0.1, -0.002, 0.2, 0.1;
  computeDynamicsTerms(*model, data, q, VectorX::Zero(model->nq));
  const double asymmetry = (data.M - data.M.transpose()).cwiseAbs().maxCoeff();
  const bool spd = Eigen::LLT<MatrixX>(data.M).info() == Eigen::Success;
  std::printf("softshape %s (%s): sv2, nq = %d, |M - M^T| = %.3g, M positive definite: %s\n",
              std::string(version()).c_str(),
              std::string(gitHash()).c_str(),
              model->nq,
              asymmetry,
              spd ? "yes" : "no");

  auto spec = experiment::parseExperimentYaml(R"(id: E
robot: sv2
targets: passive
reference: [{time: 0, target: [0.3, 0]}]
duration: 1.0
controllers:
  - {label: "PD+", law: pdplus, kp: 47, kd: 2}
)",
                                              "example.yaml");
  if (!spec) {
    std::fprintf(stderr, "%s\n", spec.error().message.c_str());
    return 1;
  }
  const auto results = experiment::runCampaign(*model, *spec);
  if (results.size() != 1 || !results[0].ok()) return 1;
  const int s2 = model->unactuated_indices.at(0);
  const double final_s2 =
      results[0].log.at(results[0].log.rows - 1, results[0].log.column("q_S2_dx"));
  std::printf("PD+ toward q_u = (0.3, 0): S2.dx(1 s) = %.4f rad (coordinate %d)\n", final_s2, s2);
  return asymmetry < 1e-12 && spd && std::abs(final_s2 - 0.3) < 0.01 ? 0 : 1;
}
