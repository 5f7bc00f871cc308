#include "softshape/dynamics/dynamics.hpp"

#include <cmath>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/math/pcc_functions.hpp"
#include "softshape/math/so3.hpp"

namespace softshape {
namespace {

using kinematics::SegmentLocal;

// Composite inertia of a set of mass elements in the world frame, about the world origin, where the
// spatial columns live (docs: M = Σ Jᵀ W J, C = Σ Jᵀ W J̇). For a column S = (x, y) (linear at the
// origin, angular) a point p moves as x + y × p and a director d as y × d, so
//   Σ Jᵀ W J:  S_aᵀ I S_b with I S = (m x + y × h, h × x + Θ y),
//   Σ Jᵀ W J̇:  S_a · (I Ṡ_b + (y_b × P, K y_b)),
// m = Σ dm, h = Σ dm p, Θ = Σ dm(|p|²1 − p pᵀ) + Σ w_d(|d|²1 − d dᵀ), P = Σ dm ṗ,
// K = Σ dm((p·ṗ)1 − ṗ pᵀ) + Σ w_d((d·ḋ)1 − ḋ dᵀ).
struct Inertia {
  double m{0.0};
  Vector3 h{Vector3::Zero()};
  Matrix3 theta{Matrix3::Zero()};
  Vector3 P{Vector3::Zero()};
  Matrix3 K{Matrix3::Zero()};

  static constexpr int kSize = 25;

  void addPoint(double dm, const Vector3& p) noexcept {
    m += dm;
    h += dm * p;
    theta.diagonal().array() += dm * p.squaredNorm();
    theta.noalias() -= (dm * p) * p.transpose();
  }
  void addPointRate(double dm, const Vector3& p, const Vector3& pd) noexcept {
    P += dm * pd;
    K.diagonal().array() += dm * p.dot(pd);
    K.noalias() -= (dm * pd) * p.transpose();
  }
  void addDirector(double wd, const Vector3& d) noexcept {
    theta.diagonal().array() += wd * d.squaredNorm();
    theta.noalias() -= (wd * d) * d.transpose();
  }
  void addDirectorRate(double wd, const Vector3& d, const Vector3& dd) noexcept {
    K.diagonal().array() += wd * d.dot(dd);
    K.noalias() -= (wd * dd) * d.transpose();
  }
  void add(const Inertia& o) noexcept {
    m += o.m;
    h += o.h;
    theta += o.theta;
    P += o.P;
    K += o.K;
  }
  // I S for S = (x, y): linear part f and angular part tau.
  void apply(const Vector3& x, const Vector3& y, Vector3& f, Vector3& tau) const noexcept {
    f = m * x + y.cross(h);
    tau = h.cross(x) + theta * y;
  }
  void store(double* out) const noexcept {
    out[0] = m;
    Eigen::Map<Vector3>(out + 1) = h;
    Eigen::Map<Matrix3>(out + 4) = theta;
    Eigen::Map<Vector3>(out + 13) = P;
    Eigen::Map<Matrix3>(out + 16) = K;
  }
  void load(const double* in) noexcept {
    m = in[0];
    h = Eigen::Map<const Vector3>(in + 1);
    theta = Eigen::Map<const Matrix3>(in + 4);
    P = Eigen::Map<const Vector3>(in + 13);
    K = Eigen::Map<const Matrix3>(in + 16);
  }
};

// Rows of Data::coordinate_terms for one own coordinate a of a segment (sums over its Gauss
// points):
//   f  = Σ dm ∂p/∂q_a,                 tau  = Σ dm p × ∂p/∂q_a + Σ w_d d × ∂d/∂q_a,
//   kappa = Σ dm ṗ × ∂p/∂q_a + Σ w_d ḋ × ∂d/∂q_a,
//   fr = Σ dm (∂p/∂q_a)˙,             taur = Σ dm p × (∂p/∂q_a)˙ + Σ w_d d × (∂d/∂q_a)˙.
constexpr int kF = 0;
constexpr int kTau = 3;
constexpr int kKappa = 6;
constexpr int kFr = 9;
constexpr int kTaur = 12;

// Local translation t(σ) of the PCC map and its gradient in (Δx, Δy, δL) (columns), without the
// rotation and rate parts of evaluateSegmentLocal: enough for gravity.
void localTranslation(
    double rest_length, double sigma, const Vector3& c, Vector3& t, Matrix3& dT) noexcept {
  const double x = c[0];
  const double y = c[1];
  const double len = rest_length + c[2];
  const double s2 = sigma * sigma;
  math::PccFunction fa;
  math::PccFunction fb;
  math::alphaBeta(s2 * (x * x + y * y), fa, fb);
  const double A = s2 * fa.value;
  const double Au2 = 2.0 * s2 * s2 * fa.d1;  // 2 ∂A/∂u
  const double B = sigma * fb.value;
  const double Bu2 = 2.0 * sigma * s2 * fb.d1;
  t = Vector3(len * A * x, len * A * y, len * B);
  dT.col(0) = Vector3(len * (A + x * x * Au2), len * x * y * Au2, len * x * Bu2);
  dT.col(1) = Vector3(len * x * y * Au2, len * (A + y * y * Au2), len * y * Bu2);
  dT.col(2) = Vector3(A * x, A * y, B);
}

struct Options {
  bool mass{true};  // M and C
  bool rate{true};  // C (needs velocities)
};

// Forward pass over the chain (kinematics, per-segment sums), then a tip→base pass with the
// composite inertia of everything beyond each segment's tip: O(N²) in the number of segments.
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

    Inertia own;  // this segment's Gauss-point mass
    Eigen::Matrix<double, 15, 3> terms = Eigen::Matrix<double, 15, 3>::Zero();
    Matrix3 M_local = Matrix3::Zero();
    Matrix3 C_local = Matrix3::Zero();
    Vector3 G_local = Vector3::Zero();

    const bool upstream = seg.first_index > 0;
    if (seg.mass > 0.0 && !opt.mass) {
      const Vector3 gl = R.transpose() * g;
      for (std::size_t gp = 0; gp < num_nodes; ++gp) {
        Vector3 t;
        Matrix3 dT;
        localTranslation(seg.rest_length, model.quadrature_nodes[gp], c, t, dT);
        const Vector3 p = o + R * t;
        const double dm = model.quadrature_weights[gp] * seg.mass;
        data.gravity_energy -= dm * g.dot(p);
        own.m += dm;
        own.h += dm * p;
        G_local.noalias() -= dm * (dT.transpose() * gl);
      }
    } else if (seg.mass > 0.0) {
      for (std::size_t gp = 0; gp < num_nodes; ++gp) {
        const double weight = model.quadrature_weights[gp];
        kinematics::evaluateSegmentLocal(seg.rest_length, model.quadrature_nodes[gp], c, cd, local);
        const Vector3 Rt = R * local.translation();
        const Vector3 p = o + Rt;
        const double dm = weight * seg.mass;
        data.gravity_energy -= dm * g.dot(p);
        // this segment's own inertia and projections only act on upstream coordinates
        if (upstream) own.addPoint(dm, p);
        Vector3 dt[3];
        for (int k = 0; k < 3; ++k) {
          dt[k] = R * local.translationGradient(k);
          G_local[k] -= dm * g.dot(dt[k]);
        }
        if (!opt.mass) continue;

        const double wd = weight * seg.director_weight;
        const Matrix3 Rl = local.rotation();
        const Matrix3 Rl_rate = local.rotationRate();
        const Vector3 pd = od + w.cross(Rt) + R * local.translationRate();
        Vector3 dvec[2];  // material directors R e_x, R e_y of the cross-section
        Vector3 dvec_rate[2];
        for (int e = 0; e < 2; ++e) {
          dvec[e] = R * Rl.col(e);
          dvec_rate[e] = w.cross(dvec[e]) + R * Rl_rate.col(e);
        }
        if (upstream) {
          own.addPointRate(dm, p, pd);
          for (int e = 0; e < 2; ++e) {
            own.addDirector(wd, dvec[e]);
            own.addDirectorRate(wd, dvec[e], dvec_rate[e]);
          }
        }

        Vector3 dtr[3];
        Vector3 dd[3][2];
        Vector3 ddr[3][2];
        for (int k = 0; k < 3; ++k) {
          dtr[k] = w.cross(dt[k]) + R * local.translationRateGradient(k);
          const Eigen::Matrix<double, 3, 2> RdR = R * local.rotationGradient(k).leftCols<2>();
          const Eigen::Matrix<double, 3, 2> RdR_rate =
              R * local.rotationRateGradient(k).leftCols<2>();
          for (int e = 0; e < 2; ++e) {
            dd[k][e] = RdR.col(e);
            ddr[k][e] = w.cross(dd[k][e]) + RdR_rate.col(e);
          }
          if (!upstream) continue;
          Vector3 tau = dm * p.cross(dt[k]);
          Vector3 kappa = dm * pd.cross(dt[k]);
          Vector3 taur = dm * p.cross(dtr[k]);
          for (int e = 0; e < 2; ++e) {
            tau += wd * dvec[e].cross(dd[k][e]);
            kappa += wd * dvec_rate[e].cross(dd[k][e]);
            taur += wd * dvec[e].cross(ddr[k][e]);
          }
          terms.col(k).segment<3>(kF) += dm * dt[k];
          terms.col(k).segment<3>(kTau) += tau;
          terms.col(k).segment<3>(kKappa) += kappa;
          terms.col(k).segment<3>(kFr) += dm * dtr[k];
          terms.col(k).segment<3>(kTaur) += taur;
        }
        for (int k = 0; k < 3; ++k) {
          for (int l = 0; l < 3; ++l) {
            M_local(k, l) +=
                dm * dt[k].dot(dt[l]) + wd * (dd[k][0].dot(dd[l][0]) + dd[k][1].dot(dd[l][1]));
            C_local(k, l) +=
                dm * dt[k].dot(dtr[l]) + wd * (dd[k][0].dot(ddr[l][0]) + dd[k][1].dot(ddr[l][1]));
          }
        }
      }
    }
    for (int k = 0; k < 3; ++k) {
      const int a = seg.q_index[static_cast<std::size_t>(k)];
      if (a < 0) continue;
      data.G[a] += G_local[k];
      if (!opt.mass) continue;
      data.coordinate_terms.col(a) = terms.col(k);
      for (int l = 0; l < 3; ++l) {
        const int b = seg.q_index[static_cast<std::size_t>(l)];
        if (b < 0) continue;
        data.M(a, b) = M_local(k, l);
        data.C(a, b) = C_local(k, l);
      }
    }

    // Tip frame and the spatial columns of this segment's own coordinates.
    kinematics::evaluateSegmentLocal(seg.rest_length, 1.0, c, cd, local);
    kinematics_detail::propagateToTip(seg, local, data, R, o, w, od);
    data.segment_tip[i].linear() = R;
    data.segment_tip[i].translation() = o;
    data.tip_angular_velocity[i] = w;
    data.tip_linear_velocity[i] = od;

    // Rigid bodies fixed in this tip frame.
    Inertia bodies;
    for (const RigidBodyModel& body : model.bodies) {
      if (body.segment != static_cast<int>(i)) continue;
      const Vector3 r = R * body.com;
      const Vector3 p = o + r;
      data.gravity_energy -= body.mass * g.dot(p);
      if (!opt.mass) {
        bodies.m += body.mass;
        bodies.h += body.mass * p;
        continue;
      }
      bodies.addPoint(body.mass, p);
      bodies.addPointRate(body.mass, p, od + w.cross(r));
      for (int e = 0; e < 3; ++e) {
        const Vector3 d = R * body.directors.col(e);
        bodies.addDirector(body.director_weights[e], d);
        bodies.addDirectorRate(body.director_weights[e], d, w.cross(d));
      }
    }
    own.store(data.segment_inertia.col(static_cast<Index>(i)).data());
    bodies.store(data.segment_inertia.col(static_cast<Index>(i)).data() + Inertia::kSize);
  }

  // Tip → base: `composite` is everything beyond the tip of segment i.
  Inertia composite;
  Inertia part;
  for (std::size_t ii = model.segments.size(); ii-- > 0;) {
    const SegmentModel& seg = model.segments[ii];
    const double* stored = data.segment_inertia.col(static_cast<Index>(ii)).data();
    part.load(stored + Inertia::kSize);
    composite.add(part);
    const Index n_up = seg.first_index;
    for (int k = 0; k < 3; ++k) {
      const int a = seg.q_index[static_cast<std::size_t>(k)];
      if (a < 0) continue;
      const Vector3 va = data.col_v.col(a);
      const Vector3 wa = data.col_w.col(a);
      // gravity of the composite: −g · (m v_a + w_a × h)
      data.G[a] -= g.dot(composite.m * va + wa.cross(composite.h));
      if (!opt.mass) continue;
      Vector3 f;
      Vector3 tau;
      composite.apply(va, wa, f, tau);
      Vector3 fr;
      Vector3 taur;
      if (opt.rate) {
        composite.apply(data.col_v_rate.col(a), data.col_w_rate.col(a), fr, taur);
        fr += wa.cross(composite.P);
        taur += composite.K * wa;
      } else {
        fr.setZero();
        taur.setZero();
      }
      // composite part of the own 3×3 block: row b, column a
      for (int l = 0; l < 3; ++l) {
        const int b = seg.q_index[static_cast<std::size_t>(l)];
        if (b < 0) continue;
        const Vector3 vb = data.col_v.col(b);
        const Vector3 wb = data.col_w.col(b);
        data.M(b, a) += vb.dot(f) + wb.dot(tau);
        data.C(b, a) += vb.dot(fr) + wb.dot(taur);
      }
      const auto terms = data.coordinate_terms.col(a);
      f += terms.segment<3>(kF);
      tau += terms.segment<3>(kTau);
      fr += terms.segment<3>(kFr);
      taur += terms.segment<3>(kTaur);
      const Vector3 kappa =
          terms.segment<3>(kKappa) + composite.P.cross(va) + composite.K.transpose() * wa;
      for (Index b = 0; b < n_up; ++b) {
        const Vector3 vb = data.col_v.col(b);
        const Vector3 wb = data.col_w.col(b);
        const double mab = vb.dot(f) + wb.dot(tau);
        data.M(a, b) = mab;
        data.M(b, a) = mab;
        data.C(a, b) =
            data.col_v_rate.col(b).dot(f) + data.col_w_rate.col(b).dot(tau) + wb.dot(kappa);
        data.C(b, a) = vb.dot(fr) + wb.dot(taur);
      }
    }
    part.load(stored);
    composite.add(part);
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
