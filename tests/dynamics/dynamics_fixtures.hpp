#pragma once
// The robots and random states the dynamics suites share.

#include <random>
#include <vector>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/model/model.hpp"

#include "sample_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape::testing {

struct Fixture {
  Model model;
  explicit Fixture(const RobotDescription& d) : model(buildModel(d).value()) {}
};

inline VectorX randomQ(std::mt19937_64& rng, const Model& model, double bend = 1.0) {
  VectorX q = uniformVector(rng, model.nq, -bend, bend);
  for (int k = 0; k < model.nq; ++k) {
    if (!model.isAngle(k)) q[k] *= 0.01;  // δL in metres
  }
  return q;
}

inline MatrixX massMatrix(const Model& model, const VectorX& q) {
  Data data(model);
  computeDynamicsTerms(model, data, q, VectorX::Zero(model.nq));
  return data.M;
}

inline std::vector<RobotDescription> robots() {
  RobotDescription mounted = sampleSv2();
  mounted.segments[1].mount.rotation =
      Quaternion(Eigen::AngleAxisd(0.4, Vector3(0.2, 1, 0).normalized()));
  mounted.rigid_bodies.push_back(
      {"imu", 1, 0.05, Vector3(0.01, 0.0, 0.005), Vector3(1e-5, 2e-5, 2.5e-5).asDiagonal()});
  return {sampleSv1(), sampleSv2(), mounted, sampleChain(4)};
}

/// Central differences of x ↦ f(x) (a VectorX of any size) at x with step h: column k is
/// (f(x + h e_k) − f(x − h e_k)) / 2h, for the columns in `columns` (all when empty; the others
/// are left zero).
template <class F>
MatrixX centralDifferences(const VectorX& x, double h, F&& f, std::vector<int> columns = {}) {
  if (columns.empty()) {
    for (int k = 0; k < x.size(); ++k) columns.push_back(k);
  }
  MatrixX out;
  VectorX xp = x;
  for (const int k : columns) {
    xp[k] = x[k] + h;
    const VectorX fp = f(xp);
    xp[k] = x[k] - h;
    const VectorX fm = f(xp);
    xp[k] = x[k];
    if (out.size() == 0) out = MatrixX::Zero(fp.size(), x.size());
    out.col(k) = (fp - fm) / (2.0 * h);
  }
  return out;
}

}  // namespace softshape::testing
