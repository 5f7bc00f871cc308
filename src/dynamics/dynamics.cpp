#include "softshape/dynamics/dynamics.hpp"

#include <cmath>
#include <limits>

#include "softshape/core/isa_dispatch.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/math/pcc_functions.hpp"
#include "softshape/math/small_dense.hpp"
#include "softshape/math/so3.hpp"

#include "point_pack.hpp"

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

// Gauss-point sums of one segment in its own base frame (docs/model.md §3). The mass elements at
// a Gauss point are the point t(σ) (weight dm) and the two cross-section directors r_e = R_l(σ) e_e
// (e = x, y; weight wd). For each of these vectors p, with gradient columns a_k = ∂p/∂c_k in the
// own coordinates c = (Δx, Δy, δL) and rates (˙), the sums below are kept in the layout of the
// local jets (per component i: value, gradient over k, rate, gradient of the rate), so the world
// terms follow by one rotation per segment (R orthonormal: R a · R b = a · b, R a × R b = R(a ×
// b)).
struct LocalSums {
  double m{0.0};                  // Σ dm
  Vector3 c1{Vector3::Zero()};    // Σ dm t
  Matrix3 Ft{Matrix3::Zero()};    // Ft(k, i) = Σ dm ∂t_i/∂c_k
  Matrix3 Mloc{Matrix3::Zero()};  // Σ w a_k·a_l
  Matrix3 Y{Matrix3::Zero()};     // Σ w a_k·ȧ_l
  Matrix3 O[3]{Matrix3::Zero(), Matrix3::Zero(), Matrix3::Zero()};
  // (Σ w a_k × a_l)_m = O[m](k, l) − O[m](l, k) (LocalSumsPack keeps the cross sum in O[m](k, l),
  // k < l, and zero elsewhere)
  // only for segments with upstream coordinates:
  Vector3 c1d{Vector3::Zero()};  // Σ dm ṫ
  Matrix3 Fdt{Matrix3::Zero()};  // Fdt(k, i) = Σ dm ∂ṫ_i/∂c_k
  Matrix3 S{Matrix3::Zero()};    // Σ w p pᵀ
  Matrix3 Nd{Matrix3::Zero()};   // Σ w ṗ pᵀ
  Matrix3 Tt{Matrix3::Zero()};   // Tt(k, m) = (Σ w p × a_k)_m
  Matrix3 Trt{Matrix3::Zero()};  // Trt(k, m) = (Σ w p × ȧ_k)_m
  Matrix3 Kkt{Matrix3::Zero()};  // Kkt(k, m) = (Σ w ṗ × a_k)_m
  Vector3 Qv[3][3]{};            // Qv[i][j][k] = Σ w p_i a_k[j]
  Vector3 qk{Vector3::Zero()};   // Σ w p·a_k

  LocalSums() {
    for (auto& row : Qv)
      for (auto& entry : row) entry.setZero();
  }

  /// ω · Σ (a_l × a_k), the gyroscopic part of the own block of C.
  [[nodiscard]] double gyroscopic(const Vector3& omega, int k, int l) const noexcept {
    double r = 0.0;
    for (int c = 0; c < 3; ++c) r += omega[c] * (O[c](l, k) - O[c](k, l));
    return r;
  }
  /// Q_k = Σ w p a_kᵀ.
  [[nodiscard]] Matrix3 q(int k) const noexcept {
    Matrix3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = Qv[i][j][k];
    return r;
  }
};

// sum = term for the first chunk of Gauss nodes (kInit), sum += term for the rest.
template <bool kInit>
void accumulate(dynamics_detail::Pack& sum, const dynamics_detail::Pack& term) noexcept {
  if constexpr (kInit) {
    sum = term;
  } else {
    sum += term;
  }
}

// The sums of LocalSums accumulated lane by lane over eight Gauss nodes at a time (reduced by
// finish()). Only what is independent is accumulated: Mloc and S are symmetric, O enters only as
// the cross sums X_m(k, l) = Σ w (a_k × a_l)_m for k < l, and Tt, qk follow from Qv. Directors do
// not depend on δL: their gradient's third entry (and its rate's) is zero and is skipped.
struct LocalSumsPack {
  using Pack = dynamics_detail::Pack;
  using Jet = dynamics_detail::JetPack;
  // Not zero-initialised: the point vector of the first chunk of nodes assigns every entry
  // (kInit), the rest accumulate; entries past `upstream` stay unset and are not read.
  Pack m;
  Pack c1[3];
  Pack Ft[3][3];    // Ft[k][i]
  Pack Mloc[3][3];  // upper triangle
  Pack Y[3][3];
  Pack X[3][3];  // X[m][pair], pairs (0, 1), (0, 2), (1, 2)
  Pack c1d[3];
  Pack Fdt[3][3];  // Fdt[k][i]
  Pack S[3][3];    // upper triangle
  Pack Nd[3][3];
  Pack Qv[3][3][3];  // Qv[i][j][k]
  Pack Trt[3][3];    // Trt[k][m]
  Pack Kkt[3][3];    // Kkt[k][m]

  static constexpr int kPair[3][3] = {{-1, 0, 1}, {0, -1, 2}, {1, 2, -1}};

  template <bool kUpstream, bool kPoint, bool kInit = false>
  void addVector(const Jet& p0, const Jet& p1, const Jet& p2, const Pack& w) noexcept {
    static_assert(kPoint || !kInit, "only the point vector touches every sum");
    constexpr int kCoordinates = kPoint ? 3 : 2;
    const Jet* p[3] = {&p0, &p1, &p2};
    for (int i = 0; i < 3; ++i) {
      const Jet& pi = *p[i];
      for (int k = 0; k < kCoordinates; ++k) {
        const Pack wg = w * pi.g[k];
        if (kInit && i == 0) {
          for (int l = k; l < kCoordinates; ++l) Mloc[k][l] = wg * pi.g[l];
          for (int l = 0; l < kCoordinates; ++l) Y[k][l] = wg * pi.dg[l];
        } else {
          for (int l = k; l < kCoordinates; ++l) Mloc[k][l] += wg * pi.g[l];
          for (int l = 0; l < kCoordinates; ++l) Y[k][l] += wg * pi.dg[l];
        }
      }
    }
    for (int c = 0; c < 3; ++c) {
      const Jet& pi = *p[(c + 1) % 3];
      const Jet& pj = *p[(c + 2) % 3];
      for (int k = 0; k < kCoordinates; ++k) {
        for (int l = k + 1; l < kCoordinates; ++l) {
          accumulate<kInit>(X[c][kPair[k][l]], w * (pi.g[k] * pj.g[l] - pj.g[k] * pi.g[l]));
        }
      }
    }
    if constexpr (kPoint) {
      accumulate<kInit>(m, w);
      for (int i = 0; i < 3; ++i) {
        accumulate<kInit>(c1[i], w * p[i]->v);
        for (int k = 0; k < 3; ++k) accumulate<kInit>(Ft[k][i], w * p[i]->g[k]);
        if constexpr (kUpstream) {
          accumulate<kInit>(c1d[i], w * p[i]->d);
          for (int k = 0; k < 3; ++k) accumulate<kInit>(Fdt[k][i], w * p[i]->dg[k]);
        }
      }
    }
    if constexpr (kUpstream) {
      for (int i = 0; i < 3; ++i) {
        const Pack wv = w * p[i]->v;
        const Pack wd = w * p[i]->d;
        for (int j = 0; j < 3; ++j) {
          if (j >= i) accumulate<kInit>(S[i][j], wv * p[j]->v);
          accumulate<kInit>(Nd[i][j], wd * p[j]->v);
          for (int k = 0; k < kCoordinates; ++k) accumulate<kInit>(Qv[i][j][k], wv * p[j]->g[k]);
        }
      }
      for (int c = 0; c < 3; ++c) {
        const Jet& pi = *p[(c + 1) % 3];
        const Jet& pj = *p[(c + 2) % 3];
        const Pack wvi = w * pi.v;
        const Pack wvj = w * pj.v;
        const Pack wdi = w * pi.d;
        const Pack wdj = w * pj.d;
        for (int k = 0; k < kCoordinates; ++k) {
          accumulate<kInit>(Trt[k][c], wvi * pj.dg[k] - wvj * pi.dg[k]);
          accumulate<kInit>(Kkt[k][c], wdi * pj.g[k] - wdj * pi.g[k]);
        }
      }
    }
  }

  [[nodiscard]] LocalSums finish(bool upstream) const noexcept {
    LocalSums t;
    t.m = m.sum();
    for (int i = 0; i < 3; ++i) {
      t.c1[i] = c1[i].sum();
      for (int k = 0; k < 3; ++k) {
        t.Ft(k, i) = Ft[k][i].sum();
        t.Mloc(i, k) = (k >= i) ? Mloc[i][k].sum() : Mloc[k][i].sum();
        t.Y(i, k) = Y[i][k].sum();
        for (int c = 0; c < 3; ++c) {
          t.O[c](i, k) = (k > i) ? X[c][kPair[i][k]].sum() : 0.0;
        }
      }
    }
    if (!upstream) return t;
    for (int i = 0; i < 3; ++i) {
      t.c1d[i] = c1d[i].sum();
      for (int j = 0; j < 3; ++j) {
        t.Fdt(j, i) = Fdt[j][i].sum();
        t.S(i, j) = (j >= i) ? S[i][j].sum() : S[j][i].sum();
        t.Nd(i, j) = Nd[i][j].sum();
        t.Trt(i, j) = Trt[i][j].sum();
        t.Kkt(i, j) = Kkt[i][j].sum();
        for (int k = 0; k < 3; ++k) t.Qv[i][j][k] = Qv[i][j][k].sum();
      }
    }
    for (int k = 0; k < 3; ++k) {
      t.qk[k] = t.Qv[0][0][k] + t.Qv[1][1][k] + t.Qv[2][2][k];
      for (int c = 0; c < 3; ++c) {
        const int i = (c + 1) % 3;
        const int j = (c + 2) % 3;
        t.Tt(k, c) = t.Qv[i][j][k] - t.Qv[j][i][k];
      }
    }
    return t;
  }
};

// Gauss-point sums for M and C q̇ without the C matrix: the velocity-product acceleration of every
// mass element (q̈ = 0; the recursive Newton–Euler view of C q̇ = Σ Jᵀ W J̇ q̇), in the segment's base
// frame. With ω = Rᵀw, α = Rᵀ A_w (A_w, A_v: the spatial bias acceleration of the base, Σ ċol q̇
// over the upstream coordinates) and a₀ = Rᵀ(A_v + A_w × o + w × ȯ) the base origin's, a point t
// moves with p̈ = R(a₀ + α × t + ω × (ω × t + 2ṫ) + β), a director r with R(α × r + ω × (ω × r + 2ṙ)
// + β), β = Σ_k ∂ṫ/∂c_k ċ_k (the jets' rate gradients along ċ).
struct BiasSums {
  using Pack = dynamics_detail::Pack;
  using Jet = dynamics_detail::RateJetPack;
  Vector3 omega;
  Vector3 alpha;
  Vector3 a0;
  // Lane-wise sums over the Gauss points (reduced by finish()). Not zero-initialised: the point
  // vector of the first chunk of nodes assigns every entry (kInit), the rest accumulate.
  Pack m;           // Σ dm
  Pack c1[3];       // Σ dm t
  Pack Ft[3][3];    // Ft[k][i] = Σ dm ∂t_i/∂c_k
  Pack Mloc[3][3];  // Σ w a_k·a_l (upper triangle)
  Pack cv[3];       // Σ w a_k·acc: the own part of (C q̇)_k
  Pack fl[3];       // Σ dm acc (points)
  Pack nl[3];       // Σ w p × acc
  // only for segments with upstream coordinates:
  Pack S[3][3];   // Σ w p pᵀ (upper triangle)
  Pack Tt[3][3];  // Tt[k][m] = (Σ w p × a_k)_m

  BiasSums(const Vector3& omega_, const Vector3& alpha_, const Vector3& a0_)
      : omega(omega_), alpha(alpha_), a0(a0_) {}

  template <bool kUpstream, bool kPoint, bool kInit = false>
  void addVector(const Jet& p0, const Jet& p1, const Jet& p2, const Pack& w) noexcept {
    static_assert(kPoint || !kInit, "only the point vector touches every sum");
    const Jet* p[3] = {&p0, &p1, &p2};
    Pack acc[3];
    {
      Pack u[3];  // ω × x + 2ẋ
      for (int i = 0; i < 3; ++i) {
        const int i1 = (i + 1) % 3;
        const int i2 = (i + 2) % 3;
        u[i] = omega[i1] * p[i2]->v - omega[i2] * p[i1]->v + 2.0 * p[i]->d;
      }
      for (int i = 0; i < 3; ++i) {
        const int i1 = (i + 1) % 3;
        const int i2 = (i + 2) % 3;
        acc[i] = omega[i1] * u[i2] - omega[i2] * u[i1] + alpha[i1] * p[i2]->v -
                 alpha[i2] * p[i1]->v + p[i]->dd;
        if constexpr (kPoint) acc[i] = a0[i] + acc[i];
        acc[i] *= w;  // w p̈
      }
    }
    // directors do not depend on δL: their gradient's third entry is zero
    constexpr int kCoordinates = kPoint ? 3 : 2;
    for (int i = 0; i < 3; ++i) {
      const Jet& pi = *p[i];
      for (int k = 0; k < kCoordinates; ++k) {
        const Pack wg = w * pi.g[k];
        if (kInit && i == 0) {
          for (int l = k; l < kCoordinates; ++l) Mloc[k][l] = wg * pi.g[l];
          cv[k] = acc[i] * pi.g[k];
        } else {
          for (int l = k; l < kCoordinates; ++l) Mloc[k][l] += wg * pi.g[l];
          cv[k] += acc[i] * pi.g[k];
        }
      }
    }
    for (int i = 0; i < 3; ++i) {
      const int i1 = (i + 1) % 3;
      const int i2 = (i + 2) % 3;
      accumulate<kInit>(nl[i], p[i1]->v * acc[i2] - p[i2]->v * acc[i1]);
    }
    if constexpr (kPoint) {
      accumulate<kInit>(m, w);
      for (int i = 0; i < 3; ++i) {
        accumulate<kInit>(c1[i], w * p[i]->v);
        accumulate<kInit>(fl[i], acc[i]);
        for (int k = 0; k < 3; ++k) accumulate<kInit>(Ft[k][i], w * p[i]->g[k]);
      }
    }
    if constexpr (kUpstream) {
      for (int i = 0; i < 3; ++i) {
        const Pack wv = w * p[i]->v;
        for (int j = i; j < 3; ++j) accumulate<kInit>(S[i][j], wv * p[j]->v);
      }
      for (int c = 0; c < 3; ++c) {
        const Jet& pi = *p[(c + 1) % 3];
        const Jet& pj = *p[(c + 2) % 3];
        const Pack wvi = w * pi.v;
        const Pack wvj = w * pj.v;
        for (int k = 0; k < kCoordinates; ++k)
          accumulate<kInit>(Tt[k][c], wvi * pj.g[k] - wvj * pi.g[k]);
      }
    }
  }

  /// The sums over the Gauss points.
  struct Totals {
    double m{0.0};
    Vector3 c1;
    Matrix3 Ft;
    Matrix3 Mloc;
    Vector3 cv;
    Vector3 fl;
    Vector3 nl;
    Matrix3 S;
    Matrix3 Tt;
  };
  [[nodiscard]] Totals finish(bool upstream) const noexcept {
    Totals t;
    t.m = m.sum();
    for (int i = 0; i < 3; ++i) {
      t.c1[i] = c1[i].sum();
      t.cv[i] = cv[i].sum();
      t.fl[i] = fl[i].sum();
      t.nl[i] = nl[i].sum();
      for (int j = 0; j < 3; ++j) {
        t.Ft(i, j) = Ft[i][j].sum();
        t.Mloc(i, j) = (j >= i) ? Mloc[i][j].sum() : Mloc[j][i].sum();
        t.Tt(i, j) = upstream ? Tt[i][j].sum() : 0.0;
        t.S(i, j) = !upstream ? 0.0 : (j >= i) ? S[i][j].sum() : S[j][i].sum();
      }
    }
    return t;
  }
};

// Nodes first … first + 7 of the quadrature as lanes: σ, dm and the director weight; nodes past
// the rule's count are padding (weight 0 at σ = 0.5).
void nodePack(const Model& model,
              const SegmentModel& seg,
              std::size_t first,
              dynamics_detail::Pack& sigma,
              dynamics_detail::Pack& dm,
              dynamics_detail::Pack& wd) noexcept {
  const std::size_t num_nodes = model.quadrature_nodes.size();
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(dynamics_detail::kLanes); ++lane) {
    const std::size_t gp = first + lane;
    const bool real = gp < num_nodes;
    const double weight = real ? model.quadrature_weights[gp] : 0.0;
    sigma.x[lane] = real ? model.quadrature_nodes[gp] : 0.5;
    dm.x[lane] = weight * seg.mass;
    wd.x[lane] = weight * seg.director_weight;
  }
}

// Every Gauss node of a segment into `sums` (LocalSumsPack or BiasSums), eight at a time: the local
// map at the chunk's nodes (LocalJetsPack or LocalRatesPack), then its point t (weight dm; the
// first chunk's point assigns every sum) and its two directors (weight wd).
template <class LocalPack, class Sums>
void sumOverNodes(const Model& model,
                  const SegmentModel& seg,
                  const Vector3& c,
                  const Vector3& cd,
                  bool upstream,
                  Sums& sums) noexcept {
  LocalPack local;
  const auto add = [&]<bool kUpstream>(const dynamics_detail::Pack& dm,
                                       const dynamics_detail::Pack& wd,
                                       bool first) {
    if (first) {
      sums.template addVector<kUpstream, true, true>(local.t[0], local.t[1], local.t[2], dm);
    } else {
      sums.template addVector<kUpstream, true>(local.t[0], local.t[1], local.t[2], dm);
    }
    for (int e = 0; e < 2; ++e) {
      sums.template addVector<kUpstream, false>(local.R[0][e], local.R[1][e], local.R[2][e], wd);
    }
  };
  for (std::size_t first = 0; first < model.quadrature_nodes.size();
       first += dynamics_detail::kLanes) {
    dynamics_detail::Pack sigma;
    dynamics_detail::Pack dm;
    dynamics_detail::Pack wd;
    nodePack(model, seg, first, sigma, dm, wd);
    dynamics_detail::evaluateLocalMapPack(seg.rest_length, sigma, c, cd, local);
    if (upstream) {
      add.template operator()<true>(dm, wd, first == 0);
    } else {
      add.template operator()<false>(dm, wd, first == 0);
    }
  }
}

// What one chainPass computes. Every pass computes the kinematics (Data's frames, spatial columns
// and velocities), G and the gravity energy; the modes add:
enum class PassMode {
  kGravity,              // nothing more (computeGravity)
  kMassCoriolisMatrix,   // M and the C matrix (the spatial columns' rates and the P, K sums)
  kMassCoriolisProduct,  // M and C q̇ from the bias accelerations, without the C matrix
};

constexpr bool computesMass(PassMode mode) noexcept {
  return mode != PassMode::kGravity;
}
constexpr bool computesCoriolisMatrix(PassMode mode) noexcept {
  return mode == PassMode::kMassCoriolisMatrix;
}
constexpr bool computesBias(PassMode mode) noexcept {
  return mode == PassMode::kMassCoriolisProduct;
}

// Forward pass over the chain (kinematics, per-segment sums), then a tip→base pass with the
// composite inertia of everything beyond each segment's tip: O(N²) in the number of segments.
// v == nullptr: zero velocity. The mode is a template parameter: each instantiation keeps only the
// branches it computes.
template <PassMode kMode>
SOFTSHAPE_ISA_CLONES void chainPass(const Model& model,
                                    Data& data,
                                    const ConstVectorRef& q,
                                    const ConstVectorRef* v) {
  SOFTSHAPE_ASSERT(isConsistent(model, data) && q.size() == model.nq);
  SOFTSHAPE_ASSERT(v == nullptr || v->size() == model.nq);
  constexpr bool with_mass = computesMass(kMode);
  constexpr bool with_c_matrix = computesCoriolisMatrix(kMode);
  constexpr bool with_bias = computesBias(kMode);
  if (with_mass) data.M.setZero();
  if (with_c_matrix) data.C.setZero();
  if (with_bias) data.Cv.setZero();
  data.G.setZero();
  data.gravity_energy = 0.0;
  const Vector3& g = model.gravity;

  Matrix3 R = model.base.linear();
  Vector3 o = model.base.translation();
  Vector3 w = Vector3::Zero();
  Vector3 od = Vector3::Zero();
  Vector3 Av = Vector3::Zero();  // spatial bias acceleration Σ ċol_v q̇ (product mode)
  Vector3 Aw = Vector3::Zero();  // Σ ċol_w q̇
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
    Vector3 Cv_local = Vector3::Zero();
    data.segment_bias.col(static_cast<Index>(i)).setZero();

    const bool upstream = seg.first_index > 0;
    if (seg.mass > 0.0 && !with_mass) {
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
    } else if (seg.mass > 0.0 && with_bias) {
      const Vector3 omega = R.transpose() * w;
      BiasSums acc(omega, R.transpose() * Aw, R.transpose() * (Av + Aw.cross(o) + w.cross(od)));
      sumOverNodes<dynamics_detail::LocalRatesPack>(model, seg, c, cd, upstream, acc);
      const BiasSums::Totals sums = acc.finish(upstream);
      const Vector3 gl = R.transpose() * g;
      const Vector3 Rc1 = R * sums.c1;
      data.gravity_energy -= g.dot(sums.m * o + Rc1);
      G_local = -(sums.Ft * gl);
      M_local = sums.Mloc;
      Cv_local = sums.cv;
      const Vector3 f_own = R * sums.fl;
      data.segment_bias.col(static_cast<Index>(i)).segment<3>(0) = f_own;
      data.segment_bias.col(static_cast<Index>(i)).segment<3>(3) = o.cross(f_own) + R * sums.nl;
      if (upstream) {
        for (int k = 0; k < 3; ++k) {
          const Vector3 Fw = R * sums.Ft.row(k).transpose();
          terms.col(k).segment<3>(kF) = Fw;
          terms.col(k).segment<3>(kTau) = o.cross(Fw) + R * sums.Tt.row(k).transpose();
        }
        const Matrix3 S = sums.m * o * o.transpose() + o * Rc1.transpose() + Rc1 * o.transpose() +
                          R * sums.S * R.transpose();
        own.m = sums.m;
        own.h = sums.m * o + Rc1;
        own.theta = S.trace() * Matrix3::Identity() - S;
      }
    } else if (seg.mass > 0.0) {
      LocalSumsPack acc;
      sumOverNodes<dynamics_detail::LocalJetsPack>(model, seg, c, cd, upstream, acc);
      const LocalSums sums = acc.finish(upstream);
      // Back to the world frame: p = o + R t, ṗ = ȯ + R(ω × t + ṫ), ω = Rᵀ w.
      const Vector3 omega = R.transpose() * w;
      const Vector3 gl = R.transpose() * g;
      const Vector3 Rc1 = R * sums.c1;
      data.gravity_energy -= g.dot(sums.m * o + Rc1);
      G_local = -(sums.Ft * gl);
      for (int k = 0; k < 3; ++k) {
        for (int l = 0; l < 3; ++l) {
          M_local(k, l) = sums.Mloc(k, l);
          C_local(k, l) = sums.Y(k, l) + sums.gyroscopic(omega, k, l);
        }
      }
      if (upstream) {
        for (int k = 0; k < 3; ++k) {
          const Vector3 Fk = sums.Ft.row(k).transpose();
          const Vector3 Fw = R * Fk;
          const Vector3 fr = R * (omega.cross(Fk) + sums.Fdt.row(k).transpose());
          const double qk = sums.qk[k];
          const Matrix3 Qk = sums.q(k);
          terms.col(k).segment<3>(kF) = Fw;
          terms.col(k).segment<3>(kTau) = o.cross(Fw) + R * sums.Tt.row(k).transpose();
          terms.col(k).segment<3>(kKappa) =
              od.cross(Fw) + R * (Qk * omega - qk * omega + sums.Kkt.row(k).transpose());
          terms.col(k).segment<3>(kFr) = fr;
          terms.col(k).segment<3>(kTaur) =
              o.cross(fr) + R * (qk * omega - Qk.transpose() * omega + sums.Trt.row(k).transpose());
        }
        // Own inertia about the world origin (Inertia's convention): S = Σ dm p pᵀ + Σ wd d dᵀ,
        // Θ = tr(S) 1 − S; N = Σ dm ṗ pᵀ + Σ wd ḋ dᵀ, K = tr(N) 1 − N.
        const Vector3 vc = R * (omega.cross(sums.c1) + sums.c1d);  // Σ dm R(ω × t + ṫ)
        const Matrix3 S = sums.m * o * o.transpose() + o * Rc1.transpose() + Rc1 * o.transpose() +
                          R * sums.S * R.transpose();
        const Matrix3 N = sums.m * od * o.transpose() + od * Rc1.transpose() + vc * o.transpose() +
                          R * (math::hat(omega) * sums.S + sums.Nd) * R.transpose();
        own.m = sums.m;
        own.h = sums.m * o + Rc1;
        own.theta = S.trace() * Matrix3::Identity() - S;
        own.P = sums.m * od + vc;
        own.K = N.trace() * Matrix3::Identity() - N;
      }
    }
    for (int k = 0; k < 3; ++k) {
      const int a = seg.q_index[static_cast<std::size_t>(k)];
      if (a < 0) continue;
      data.G[a] += G_local[k];
      if (!with_mass) continue;
      data.coordinate_terms.col(a) = terms.col(k);
      for (int l = 0; l < 3; ++l) {
        const int b = seg.q_index[static_cast<std::size_t>(l)];
        if (b < 0) continue;
        data.M(a, b) = M_local(k, l);
        if (with_c_matrix) data.C(a, b) = C_local(k, l);
      }
      if (with_bias) data.Cv[a] = Cv_local[k];
    }

    // Tip frame and the spatial columns of this segment's own coordinates (and, for C q̇ only,
    // the spatial bias acceleration instead of the columns' rates).
    if (with_bias) {
      kinematics::SegmentLocalRates tip_rates;
      kinematics::evaluateSegmentLocalRates(seg.rest_length, 1.0, c, cd, tip_rates, true);
      kinematics_detail::propagateToTipBias(seg, tip_rates, data, R, o, w, od, Av, Aw);
    } else {
      kinematics::evaluateSegmentLocal(seg.rest_length, 1.0, c, cd, local);
      kinematics_detail::propagateToTip(seg, local, data, R, o, w, od);
    }
    data.segment_tip[i].linear() = R;
    data.segment_tip[i].translation() = o;
    data.tip_angular_velocity[i] = w;
    data.tip_linear_velocity[i] = od;

    // Rigid bodies fixed in this tip frame.
    Inertia bodies;
    Vector3 f_bodies = Vector3::Zero();
    Vector3 n_bodies = Vector3::Zero();
    for (const RigidBodyModel& body : model.bodies) {
      if (body.segment != static_cast<int>(i)) continue;
      const Vector3 r = R * body.com;
      const Vector3 p = o + r;
      data.gravity_energy -= body.mass * g.dot(p);
      if (!with_mass) {
        bodies.m += body.mass;
        bodies.h += body.mass * p;
        continue;
      }
      bodies.addPoint(body.mass, p);
      if (with_c_matrix) bodies.addPointRate(body.mass, p, od + w.cross(r));
      if (with_bias) {  // p̈ = A_v + A_w × p + w × ṗ, d̈ = A_w × d + w × ḋ
        const Vector3 acc = Av + Aw.cross(p) + w.cross(od + w.cross(r));
        f_bodies += body.mass * acc;
        n_bodies += body.mass * p.cross(acc);
      }
      for (int e = 0; e < 3; ++e) {
        const Vector3 d = R * body.directors.col(e);
        bodies.addDirector(body.director_weights[e], d);
        if (with_c_matrix) bodies.addDirectorRate(body.director_weights[e], d, w.cross(d));
        if (with_bias) {
          const Vector3 dd = w.cross(d);
          n_bodies += body.director_weights[e] * d.cross(Aw.cross(d) + w.cross(dd));
        }
      }
    }
    data.segment_bias.col(static_cast<Index>(i)).segment<3>(6) = f_bodies;
    data.segment_bias.col(static_cast<Index>(i)).segment<3>(9) = n_bodies;
    own.store(data.segment_inertia.col(static_cast<Index>(i)).data());
    bodies.store(data.segment_inertia.col(static_cast<Index>(i)).data() + Inertia::kSize);
  }

  // Tip → base: `composite` is everything beyond the tip of segment i.
  Inertia composite;
  Inertia part;
  Vector3 f_beyond = Vector3::Zero();  // product mode: Σ dm p̈ and Σ dm p × p̈ beyond the tip
  Vector3 n_beyond = Vector3::Zero();
  for (std::size_t ii = model.segments.size(); ii-- > 0;) {
    const SegmentModel& seg = model.segments[ii];
    const double* stored = data.segment_inertia.col(static_cast<Index>(ii)).data();
    part.load(stored + Inertia::kSize);
    composite.add(part);
    const auto bias = data.segment_bias.col(static_cast<Index>(ii));
    f_beyond += bias.segment<3>(6);
    n_beyond += bias.segment<3>(9);
    const Index n_up = seg.first_index;
    for (int k = 0; k < 3; ++k) {
      const int a = seg.q_index[static_cast<std::size_t>(k)];
      if (a < 0) continue;
      const Vector3 va = data.col_v.col(a);
      const Vector3 wa = data.col_w.col(a);
      // gravity of the composite: −g · (m v_a + w_a × h)
      data.G[a] -= g.dot(composite.m * va + wa.cross(composite.h));
      if (!with_mass) continue;
      if (with_bias) data.Cv[a] += va.dot(f_beyond) + wa.dot(n_beyond);
      Vector3 f;
      Vector3 tau;
      composite.apply(va, wa, f, tau);
      Vector3 fr;
      Vector3 taur;
      if (with_c_matrix) {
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
        if (with_c_matrix) data.C(b, a) += vb.dot(fr) + wb.dot(taur);
      }
      const auto terms = data.coordinate_terms.col(a);
      f += terms.segment<3>(kF);
      tau += terms.segment<3>(kTau);
      fr += terms.segment<3>(kFr);
      taur += terms.segment<3>(kTaur);
      if (!with_c_matrix) {
        for (Index b = 0; b < n_up; ++b) {
          data.M(a, b) = data.col_v.col(b).dot(f) + data.col_w.col(b).dot(tau);
        }
        continue;
      }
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
    f_beyond += bias.segment<3>(0);
    n_beyond += bias.segment<3>(3);
  }
  if (with_mass) data.M.triangularView<Eigen::StrictlyUpper>() = data.M.transpose();
}

// M, C (or C q̇), G, Kq, Dv, Cv at (q, v): computeDynamicsTerms without the kinetic and elastic
// energies (which the equations of motion do not need).
void equationTerms(const Model& model,
                   Data& data,
                   const ConstVectorRef& q,
                   const ConstVectorRef& v,
                   CoriolisTerms coriolis) {
  const bool matrix = coriolis == CoriolisTerms::kMatrix;
  if (matrix) {
    chainPass<PassMode::kMassCoriolisMatrix>(model, data, q, &v);
  } else {
    chainPass<PassMode::kMassCoriolisProduct>(model, data, q, &v);
  }
  data.Kq = model.stiffness.cwiseProduct(q);
  data.Dv = model.damping.cwiseProduct(v);
  if (matrix) data.Cv.noalias() = data.C * v;
}

// data.M_factor = L with M = L Lᵀ; false when M is not positive definite (a corrupt state: NaN
// or a configuration far outside the model's range).
bool factorizeMass(const Model& model, Data& data) noexcept {
  data.M_factor = data.M;
  return math::choleskyInPlace(data.M_factor.data(), model.nq);
}

}  // namespace

void computeDynamicsTerms(const Model& model,
                          Data& data,
                          const ConstVectorRef& q,
                          const ConstVectorRef& v,
                          CoriolisTerms coriolis) {
  equationTerms(model, data, q, v, coriolis);
  data.rhs.noalias() = data.M * v;  // scratch: M q̇ without a temporary
  data.kinetic_energy = 0.5 * v.dot(data.rhs);
  data.elastic_energy = 0.5 * q.dot(data.Kq);
}

const VectorX& computeGravity(const Model& model, Data& data, const ConstVectorRef& q) {
  chainPass<PassMode::kGravity>(model, data, q, nullptr);
  return data.G;
}

SOFTSHAPE_ISA_CLONES const VectorX& forwardDynamics(const Model& model,
                                                    Data& data,
                                                    const ConstVectorRef& q,
                                                    const ConstVectorRef& v,
                                                    const ConstVectorRef& tau) {
  equationTerms(model, data, q, v, CoriolisTerms::kProduct);
  data.qdd = tau - data.Cv - data.Dv - data.G - data.Kq;
  if (!factorizeMass(model, data)) {
    data.qdd.setConstant(std::numeric_limits<double>::quiet_NaN());
    return data.qdd;
  }
  math::choleskySolveInPlace(data.M_factor.data(), model.nq, data.qdd.data());
  return data.qdd;
}

const VectorX& inverseDynamics(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v,
                               const ConstVectorRef& a) {
  equationTerms(model, data, q, v, CoriolisTerms::kProduct);
  data.tau.noalias() = data.M * a;
  data.tau += data.Cv + data.Dv + data.G + data.Kq;
  return data.tau;
}

double computeMechanicalEnergy(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v) {
  computeDynamicsTerms(model, data, q, v, CoriolisTerms::kProduct);
  return data.kinetic_energy + data.gravity_energy + data.elastic_energy;
}

void velocityJacobian(const Model& model,
                      Data& data,
                      const ConstVectorRef& q,
                      const ConstVectorRef& v,
                      Eigen::Ref<MatrixX> out) {
  SOFTSHAPE_ASSERT(out.rows() == model.nq && out.cols() == model.nq);
  equationTerms(model, data, q, v, CoriolisTerms::kMatrix);
  if (!factorizeMass(model, data)) {
    out.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  out = -2.0 * data.C;
  out.diagonal() -= model.damping;
  for (Index c = 0; c < model.nq; ++c) {
    math::choleskySolveInPlace(data.M_factor.data(), model.nq, out.col(c).data());
  }
}

}  // namespace softshape
