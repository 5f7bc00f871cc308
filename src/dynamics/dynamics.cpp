#include "softshape/dynamics/dynamics.hpp"

#include <cmath>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/math/so3.hpp"

namespace softshape {
namespace {

using kinematics::SegmentLocal;

// Accumulates one mass element (a point of mass m with up to three weighted directors) whose
// weighted Jacobians occupy rows [0, rows) and columns [0, n) of data.J / data.J_rate.
void accumulate(Data& data, Index rows, Index n, bool with_rate) {
  auto J = data.J.topLeftCorner(rows, n);
  data.M.topLeftCorner(n, n).selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
  if (with_rate)
    data.C.topLeftCorner(n, n).noalias() += J.transpose() * data.J_rate.topLeftCorner(rows, n);
}

struct Options {
  bool mass{true};  // M and C
  bool rate{true};  // C (needs velocities)
};

// One pass over the chain: kinematics, then every Gauss point and rigid body.
// v == nullptr: zero velocity.
void chainPass(
    const Model& model, Data& data, const ConstVectorRef& q, const VectorX* v, Options opt) {
  SOFTSHAPE_ASSERT(isConsistent(model, data) && q.size() == model.nq);
  SOFTSHAPE_ASSERT(v == nullptr || v->size() == model.nq);
  if (opt.mass) {
    data.M.setZero();
    data.C.setZero();
  }
  data.G.setZero();
  data.gravity_energy = 0.0;
  const Vector3& g = model.gravity;

  Matrix3 R = model.base.linear();
  Vector3 o = model.base.translation();
  Vector3 w = Vector3::Zero();
  Vector3 od = Vector3::Zero();
  SegmentLocal local;
  const std::size_t num_nodes = model.quadrature_nodes.size();

  for (std::size_t i = 0; i < model.segments.size(); ++i) {
    const SegmentModel& seg = model.segments[i];
    kinematics_detail::applyMount(seg.mount, R, o, w, od);
    data.segment_base[i].linear() = R;
    data.segment_base[i].translation() = o;
    data.base_angular_velocity[i] = w;
    data.base_linear_velocity[i] = od;
    const Vector3 c = segmentCoordinates(seg, q);
    const Vector3 cd = (v != nullptr) ? segmentCoordinates(seg, *v) : Vector3::Zero();
    const Index n_up = seg.first_index;
    const Index n = n_up + seg.num_coordinates;

    if (seg.mass > 0.0) {
      for (std::size_t gp = 0; gp < num_nodes; ++gp) {
        const double weight = model.quadrature_weights[gp];
        kinematics::evaluateSegmentLocal(seg.rest_length, model.quadrature_nodes[gp], c, cd, local);
        const Vector3 t = local.translation();
        const Matrix3 Rl = local.rotation();
        const Vector3 Rt = R * t;
        const Vector3 p = o + Rt;
        const double dm = weight * seg.mass;
        data.gravity_energy -= dm * g.dot(p);
        if (!opt.mass && !opt.rate) {
          // gravity only: G = −Σ dm Jpᵀ g
          for (Index a = 0; a < n_up; ++a) {
            data.G[a] -= dm * g.dot(data.col_v.col(a) + data.col_w.col(a).cross(p));
          }
          for (int k = 0; k < 3; ++k) {
            const int a = seg.q_index[static_cast<std::size_t>(k)];
            if (a >= 0) data.G[a] -= dm * g.dot(R * local.translationGradient(k));
          }
          continue;
        }
        const double sm = std::sqrt(dm);
        const double sd = std::sqrt(weight * seg.director_weight);
        const Vector3 pd = od + w.cross(Rt) + R * local.translationRate();
        const Matrix3 Rl_rate = local.rotationRate();
        Vector3 dvec[2];  // material directors R e_x, R e_y of the cross-section
        Vector3 dvec_rate[2];
        for (int e = 0; e < 2; ++e) {
          dvec[e] = R * Rl.col(e);
          dvec_rate[e] = w.cross(dvec[e]) + R * Rl_rate.col(e);
        }
        for (Index a = 0; a < n_up; ++a) {
          const Vector3 wa = data.col_w.col(a);
          const Vector3 wa_rate = data.col_w_rate.col(a);
          const Vector3 Jp = data.col_v.col(a) + wa.cross(p);
          data.G[a] -= dm * g.dot(Jp);
          data.J.block<3, 1>(0, a) = sm * Jp;
          data.J_rate.block<3, 1>(0, a) =
              sm * (data.col_v_rate.col(a) + wa_rate.cross(p) + wa.cross(pd));
          for (int e = 0; e < 2; ++e) {
            data.J.block<3, 1>(3 + 3 * e, a) = sd * wa.cross(dvec[e]);
            data.J_rate.block<3, 1>(3 + 3 * e, a) =
                sd * (wa_rate.cross(dvec[e]) + wa.cross(dvec_rate[e]));
          }
        }
        for (int k = 0; k < 3; ++k) {
          const int a = seg.q_index[static_cast<std::size_t>(k)];
          if (a < 0) continue;
          const Vector3 dt = R * local.translationGradient(k);
          data.G[a] -= dm * g.dot(dt);
          data.J.block<3, 1>(0, a) = sm * dt;
          data.J_rate.block<3, 1>(0, a) = sm * (w.cross(dt) + R * local.translationRateGradient(k));
          const Matrix3 dR = local.rotationGradient(k);
          const Matrix3 dR_rate = local.rotationRateGradient(k);
          for (int e = 0; e < 2; ++e) {
            const Vector3 dd = R * dR.col(e);
            data.J.block<3, 1>(3 + 3 * e, a) = sd * dd;
            data.J_rate.block<3, 1>(3 + 3 * e, a) = sd * (w.cross(dd) + R * dR_rate.col(e));
          }
        }
        accumulate(data, 9, n, opt.rate);
      }
    }

    // Tip frame and the spatial columns of this segment's own coordinates.
    kinematics::evaluateSegmentLocal(seg.rest_length, 1.0, c, cd, local);
    kinematics_detail::propagateToTip(seg, local, data, R, o, w, od);
    data.segment_tip[i].linear() = R;
    data.segment_tip[i].translation() = o;
    data.tip_angular_velocity[i] = w;
    data.tip_linear_velocity[i] = od;

    // Rigid bodies fixed in this tip frame: every coordinate up to this segment is "upstream".
    for (const RigidBodyModel& body : model.bodies) {
      if (body.segment != static_cast<int>(i)) continue;
      const Vector3 r = R * body.com;
      const Vector3 p = o + r;
      const Vector3 pd = od + w.cross(r);
      data.gravity_energy -= body.mass * g.dot(p);
      const double sm = std::sqrt(body.mass);
      for (Index a = 0; a < n; ++a) {
        const Vector3 wa = data.col_w.col(a);
        const Vector3 wa_rate = data.col_w_rate.col(a);
        const Vector3 Jp = data.col_v.col(a) + wa.cross(p);
        data.G[a] -= body.mass * g.dot(Jp);
        if (!opt.mass) continue;
        data.J.block<3, 1>(0, a) = sm * Jp;
        data.J_rate.block<3, 1>(0, a) =
            sm * (data.col_v_rate.col(a) + wa_rate.cross(p) + wa.cross(pd));
        for (int e = 0; e < 2; ++e) {
          // two of the three directors are stacked per pass; the third follows below
          const Vector3 d = R * body.directors.col(e);
          const double sw = std::sqrt(body.director_weights[e]);
          data.J.block<3, 1>(3 + 3 * e, a) = sw * wa.cross(d);
          data.J_rate.block<3, 1>(3 + 3 * e, a) = sw * (wa_rate.cross(d) + wa.cross(w.cross(d)));
        }
      }
      if (!opt.mass) continue;
      accumulate(data, 9, n, opt.rate);
      // third director
      const Vector3 d = R * body.directors.col(2);
      const double sw = std::sqrt(body.director_weights[2]);
      if (sw == 0.0) continue;
      for (Index a = 0; a < n; ++a) {
        const Vector3 wa = data.col_w.col(a);
        data.J.block<3, 1>(0, a) = sw * wa.cross(d);
        data.J_rate.block<3, 1>(0, a) =
            sw * (data.col_w_rate.col(a).cross(d) + wa.cross(w.cross(d)));
      }
      accumulate(data, 3, n, opt.rate);
    }
  }
  if (opt.mass) data.M.triangularView<Eigen::StrictlyUpper>() = data.M.transpose();
}

}  // namespace

void computeDynamicsTerms(const Model& model,
                          Data& data,
                          const ConstVectorRef& q,
                          const ConstVectorRef& v) {
  data.v_scratch = v;  // v may be a block or map; the pass reads a plain vector
  chainPass(model, data, q, &data.v_scratch, Options{true, true});
  data.Kq = model.stiffness.cwiseProduct(q);
  data.Dv = model.damping.cwiseProduct(v);
  data.Cv.noalias() = data.C * v;
  data.kinetic_energy = 0.5 * v.dot(data.M * v);
  data.elastic_energy = 0.5 * q.dot(data.Kq);
}

const VectorX& computeGravity(const Model& model, Data& data, const ConstVectorRef& q) {
  chainPass(model, data, q, nullptr, Options{false, false});
  return data.G;
}

const VectorX& forwardDynamics(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v,
                               const ConstVectorRef& tau) {
  computeDynamicsTerms(model, data, q, v);
  data.rhs = tau - data.Cv - data.Dv - data.G - data.Kq;
  data.M_llt.compute(data.M);
  data.qdd = data.M_llt.solve(data.rhs);
  return data.qdd;
}

const VectorX& inverseDynamics(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v,
                               const ConstVectorRef& a) {
  computeDynamicsTerms(model, data, q, v);
  data.tau.noalias() = data.M * a;
  data.tau += data.Cv + data.Dv + data.G + data.Kq;
  return data.tau;
}

double computeMechanicalEnergy(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v) {
  computeDynamicsTerms(model, data, q, v);
  return data.kinetic_energy + data.gravity_energy + data.elastic_energy;
}

void forwardDynamicsJacobians(const Model& model,
                              Data& data,
                              const ConstVectorRef& q,
                              const ConstVectorRef& v,
                              const ConstVectorRef& tau,
                              Eigen::Ref<MatrixX> dqdd_dq,
                              Eigen::Ref<MatrixX> dqdd_dv) {
  forwardDynamics(model, data, q, v, tau);
  MatrixX B = 2.0 * data.C;
  B.diagonal() += model.damping;
  dqdd_dv = -data.M_llt.solve(B);
  Data work(model);
  VectorX qp = q;
  for (Index k = 0; k < model.nq; ++k) {
    const double h = 1e-6 * std::max(1.0, std::abs(q[k]));
    qp[k] = q[k] + h;
    const VectorX fp = forwardDynamics(model, work, qp, v, tau);
    qp[k] = q[k] - h;
    const VectorX fm = forwardDynamics(model, work, qp, v, tau);
    qp[k] = q[k];
    dqdd_dq.col(k) = (fp - fm) / (2.0 * h);
  }
  forwardDynamics(model, data, q, v, tau);  // leave data at (q, v)
}

}  // namespace softshape
