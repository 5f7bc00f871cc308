// The error-controlled Rosenbrock-W integrators: ROS34PW2 (kRosenbrock, the default) and ROS2
// (kRosenbrock2). Linearly implicit, one LU of W = I − hγJ per step size, no Newton iteration;
// the Jacobian may be stale (W-methods: the order holds for any J).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "softshape/core/assert.hpp"
#include "softshape/math/small_dense.hpp"
#include "softshape/sim/integrator.hpp"

namespace softshape::sim {
namespace {

// ROS34PW2 of Rang & Angermann (2005), Table 4: 4 stages, order 3 for any W (W-method), L-stable
// (R(∞) = 0), stiffly accurate; embedded order-2 solution, strongly A-stable (R̂(∞) = 0.48).
// Published form, with k_i the stage increments and J any approximation of ∂f/∂x:
//   (I − hγJ) k_i = h f(x + Σ_{j<i} α_ij k_j) + hJ Σ_{j<i} γ_ij k_j,
//   x⁺ = x + Σ b_i k_i,   x̂⁺ = x + Σ b̂_i k_i.
constexpr int kStages = 4;
constexpr double kGamma = 4.3586652150845900e-01;
constexpr double kAlpha[kStages][kStages] = {
    {0.0, 0.0, 0.0, 0.0},
    {8.7173304301691801e-01, 0.0, 0.0, 0.0},
    {8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0},
    {0.0, 0.0, 1.0, 0.0}};
constexpr double kGammaTable[kStages][kStages] = {
    {kGamma, 0.0, 0.0, 0.0},
    {-8.7173304301691801e-01, kGamma, 0.0, 0.0},
    {-9.0338057013044082e-01, 5.4180672388095326e-02, kGamma, 0.0},
    {2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, kGamma}};
constexpr double kB[kStages] = {
    2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, kGamma};
constexpr double kBHat[kStages] = {
    3.7810903145819369e-01, -9.6042292212423178e-02, 5.0e-01, 2.1793326075422950e-01};

// The same method in the variables u_i = Σ_{j≤i} γ_ij k_j (Hairer & Wanner II, §IV.7), which needs
// no product with J:
//   (I − hγJ) u_i = hγ (f(x + Σ_{j<i} a_ij u_j) + Σ_{j<i} (c_ij / h) u_j),
//   x⁺ = x + Σ m_i u_i,   x⁺ − x̂⁺ = Σ e_i u_i,
// with a = αΓ⁻¹, c = diag(Γ)⁻¹ − Γ⁻¹, m = bᵀΓ⁻¹, e = (b − b̂)ᵀΓ⁻¹.
struct TransformedTableau {
  double a[kStages][kStages]{};
  double c[kStages][kStages]{};
  double m[kStages]{};
  double e[kStages]{};
};

constexpr TransformedTableau transformTableau() {
  double inv[kStages][kStages]{};  // Γ⁻¹ (lower triangular) by forward substitution
  for (int j = 0; j < kStages; ++j) {
    inv[j][j] = 1.0 / kGammaTable[j][j];
    for (int i = j + 1; i < kStages; ++i) {
      double s = 0.0;
      for (int k = j; k < i; ++k) s += kGammaTable[i][k] * inv[k][j];
      inv[i][j] = -s / kGammaTable[i][i];
    }
  }
  TransformedTableau t;
  for (int i = 0; i < kStages; ++i) {
    for (int j = 0; j < i; ++j) {
      for (int k = j; k < i; ++k) t.a[i][j] += kAlpha[i][k] * inv[k][j];
      t.c[i][j] = -inv[i][j];
    }
  }
  for (int j = 0; j < kStages; ++j) {
    for (int k = j; k < kStages; ++k) {
      t.m[j] += kB[k] * inv[k][j];
      t.e[j] += (kB[k] - kBHat[k]) * inv[k][j];
    }
  }
  return t;
}

// A method in the transformed variables: its stages, γ and the error estimate's order.
struct Method {
  int stages;
  double gamma;
  TransformedTableau tableau;
  double error_exponent;  ///< 1/(p̂ + 1), p̂ the embedded solution's order: err ∝ h^(p̂+1)
};

constexpr Method kRos34pw2{kStages, kGamma, transformTableau(), 1.0 / 3.0};

// ROS2 of Verwer, Spee, Blom & Hundsdorfer (1999): 2 stages, order 2 for any J (W-method),
// L-stable, γ = 1 + 1/√2; embedded order-1 solution x + h k₁. Published form (k_i slopes):
//   (I − γhJ) k₁ = f(x),  (I − γhJ) k₂ = f(x + h k₁) − 2k₁,  x⁺ = x + (3/2) h k₁ + (1/2) h k₂.
// With u_i = γh k_i: a₂₁ = 1/γ, c₂₁ = −2/γ, m = (3/2, 1/2)/γ, e = m − (1, 0)/γ = (1/2, 1/2)/γ.
constexpr double kGammaRos2 = 1.7071067811865475;
constexpr TransformedTableau ros2Tableau() {
  TransformedTableau t;
  t.a[1][0] = 1.0 / kGammaRos2;
  t.c[1][0] = -2.0 / kGammaRos2;
  t.m[0] = 1.5 / kGammaRos2;
  t.m[1] = 0.5 / kGammaRos2;
  t.e[0] = 0.5 / kGammaRos2;
  t.e[1] = 0.5 / kGammaRos2;
  return t;
}
constexpr Method kRos2{2, kGammaRos2, ros2Tableau(), 0.5};

/// Number of equal sub-steps of at most `max_step` covering [t0, t1].
long numFixedSteps(double t0, double t1, double max_step) noexcept {
  const double n = std::ceil((t1 - t0) / max_step - 1e-9);
  return std::max(1L, static_cast<long>(n));
}

class RosenbrockIntegrator final : public Integrator {
 public:
  RosenbrockIntegrator(int n,
                       IntegratorOptions options,
                       JacobianTransform transform,
                       IntegratorKind kind)
      : Integrator(options),
        kind_(kind),
        method_(kind == IntegratorKind::kRosenbrock2 ? kRos2 : kRos34pw2),
        transform_(std::move(transform)),
        jac_raw_(MatrixX::Zero(n, n)),
        jac_(MatrixX::Zero(n, n)),
        w_(MatrixX::Zero(n, n)),
        pivots_(static_cast<std::size_t>(n), 0),
        f0_(VectorX::Zero(n)),
        stage_(VectorX::Zero(n)),
        f_(VectorX::Zero(n)),
        x1_(VectorX::Zero(n)),
        err_(VectorX::Zero(n)),
        x_jac_(VectorX::Zero(n)) {
    for (VectorX& u : u_) u = VectorX::Zero(n);
  }

  AdvanceStatus advance(
      Plant& plant, VectorRef x, double t0, double t1, const Input& input) override {
    plant.setInput(input);
    if (!options_.adaptive) return advanceFixed(plant, x, t0, t1);

    // Two step-size memories: the first step of a hold starts from the input's jump, whose error
    // behaves differently from the rest of the hold (measured on the SV2 PD run: the step carried
    // over from the previous hold's end was rejected twice at almost every hold of the transient).
    // h_first_ is the controller's proposal from the last hold's first step, h_ from its last one.
    double t = t0;
    double h = h_first_ > 0.0 ? h_first_ : (h_ > 0.0 ? h_ : options_.initial_step);
    const double t_eps = 1e-12 * (std::abs(t1) + 1.0);
    long steps = 0;
    int rejections_in_row = 0;
    bool first_step = true;  // no step of this hold accepted yet
    bool f0_valid = false;   // f0_ = f(x) with this hold's input (kept across rejections)
    while (t1 - t > t_eps) {
      if (++steps > options_.max_steps) return AdvanceStatus::kTooManySteps;
      if (options_.max_step > 0.0) h = std::min(h, options_.max_step);
      // Cover the rest of the hold by equal steps close to h, stretching h by up to kStretch
      // rather than leaving a short last step: one step per hold once h ≳ the hold. Never
      // stretched after a rejection (that could undo the reduction).
      const double rest = t1 - t;
      const double pieces = std::ceil(rest / ((rejections_in_row > 0 ? 1.0 : kStretch) * h));
      const bool last = pieces <= 1.0;
      const double h_try = last ? rest : rest / pieces;
      if (h_try < 1e-14 * (std::abs(t) + 1.0)) return AdvanceStatus::kStepTooSmall;

      if (!f0_valid) {
        plant.rhs(x, f0_);
        ++stats_.rhs_evals;
        f0_valid = true;
      }
      updateJacobian(plant, x, rejections_in_row);
      prepareIterationMatrix(h_try);
      step(plant, x, h_try);
      const double err = errorNorm(x, h_try);
      if (!std::isfinite(err)) {
        ++stats_.rejected_steps;
        ++rejections_in_row;
        h = 0.25 * h_try;
        continue;
      }
      // Elementary controller on the embedded estimate: err ∝ h^(p̂+1).
      const double fac =
          std::clamp(kSafety * std::pow(std::max(err, 1e-10), -method_.error_exponent),
                     kMinFactor,
                     rejections_in_row > 0 ? 1.0 : kMaxFactor);
      h = h_try * fac;
      if (err <= 1.0) {
        t = last ? t1 : t + h_try;
        x = x1_;
        f0_valid = false;
        ++stats_.steps;
        rejections_in_row = 0;
        jac_fresh_ = false;
        if (first_step) {
          h_first_ = h;
          // inside the hold the input is smooth: resume from the previous hold's inner step
          if (h_ > h) h = h_;
          first_step = false;
        }
      } else {
        ++stats_.rejected_steps;
        ++rejections_in_row;
      }
    }
    h_ = h;
    return x.allFinite() ? AdvanceStatus::kOk : AdvanceStatus::kNonFinite;
  }

  void reset() override {
    stats_ = {};
    jac_valid_ = false;
    jac_fresh_ = false;
    h_lu_ = -1.0;
    h_ = 0.0;
    h_first_ = 0.0;
  }
  [[nodiscard]] IntegratorKind kind() const noexcept override { return kind_; }

 private:
  /// Largest relative change of h for which the factorised W of an earlier step size is kept:
  /// W = I − h_lu γJ is I − hγJ' with J' = (h_lu / h) J, and a W-method is of order 3 for any J'.
  static constexpr double kStepReuse = 0.2;
  static constexpr double kStretch = 1.1;
  static constexpr double kSafety = 0.9;
  static constexpr double kMinFactor = 0.2;
  static constexpr double kMaxFactor = 5.0;
  /// Consecutive rejections after which a stale Jacobian is evaluated anew (whole ∂f/∂x).
  static constexpr int kRejectionsBeforeNewJacobian = 3;
  /// Largest change of any q [rad, m] since ∂q̈/∂q̇ was last evaluated. The order conditions of a
  /// W-method hold for any J, but the stiff components (hλ ≈ −100 for δL at a 10 ms step) lose
  /// accuracy linearly in the error of J's stiff block, ∂q̈/∂q̇ = −M(q)⁻¹(D + …), which moves with
  /// M(q); ∂q̈/∂q can stay stale (measured on the SV2 PD run: a whole-Jacobian refresh buys
  /// nothing over this block's).
  static constexpr double kVelocityBlockMove = 2e-3;

  AdvanceStatus advanceFixed(Plant& plant, VectorRef x, double t0, double t1) {
    const long n = numFixedSteps(t0, t1, options_.fixed_step);
    if (n > options_.max_steps) return AdvanceStatus::kTooManySteps;
    const double h = (t1 - t0) / static_cast<double>(n);
    if (!jac_valid_) evaluateJacobian(plant, x);
    prepareIterationMatrix(h);
    for (long s = 0; s < n; ++s) {
      plant.rhs(x, f0_);
      ++stats_.rhs_evals;
      step(plant, x, h);
      x = x1_;
      ++stats_.steps;
      if (!x.allFinite()) return AdvanceStatus::kNonFinite;
    }
    return AdvanceStatus::kOk;
  }

  /// The Jacobian policy of the adaptive mode (needs f0_ = f(x)).
  void updateJacobian(Plant& plant, const ConstVectorRef& x, int rejections_in_row) {
    if (!jac_valid_ || (rejections_in_row >= kRejectionsBeforeNewJacobian && !jac_fresh_)) {
      evaluateJacobian(plant, x);
      return;
    }
    const Index nq = x.size() / 2;
    if ((x.head(nq) - x_jac_.head(nq)).cwiseAbs().maxCoeff() > kVelocityBlockMove) {
      refreshVelocityBlock(plant, x);
    }
  }

  void evaluateJacobian(Plant& plant, const ConstVectorRef& x) {
    plant.jacobian(x, jac_raw_);
    useJacobian();
    ++stats_.jacobian_evals;
    jac_valid_ = true;
    jac_fresh_ = true;
    x_jac_ = x;
    h_lu_ = -1.0;
  }

  /// Re-evaluates ∂q̈/∂q̇ = −M⁻¹(2C + D) exactly (Plant::velocityJacobian: one evaluation of the
  /// C matrix, about 1.5 rhs evaluations; counts as a Jacobian evaluation).
  void refreshVelocityBlock(Plant& plant, const ConstVectorRef& x) {
    const Index nq = x.size() / 2;
    plant.velocityJacobian(x, jac_raw_.bottomRightCorner(nq, nq));
    useJacobian();
    ++stats_.jacobian_evals;
    x_jac_ = x;
    h_lu_ = -1.0;
  }

  /// jac_ = transform(jac_raw_).
  void useJacobian() {
    jac_ = jac_raw_;
    if (transform_) transform_(jac_);
  }

  /// Factorises W = I − hγJ unless (adaptive mode) the last factorisation is within kStepReuse.
  void prepareIterationMatrix(double h) {
    if (h == h_lu_) return;
    if (options_.adaptive && h_lu_ > 0.0 && std::abs(h - h_lu_) <= kStepReuse * h_lu_) return;
    w_ = -(h * method_.gamma) * jac_;
    w_.diagonal().array() += 1.0;
    // A singular W (a corrupt Jacobian) leaves NaN in the stages: the step is rejected as
    // non-finite and h shrinks.
    lu_ok_ = math::luInPlace(w_.data(), static_cast<int>(w_.rows()), pivots_.data());
    ++stats_.factorizations;
    h_lu_ = h;
  }

  /// One step of size h from x (f0_ = f(x)): x1_ = x⁺, err_ = x⁺ − x̂⁺.
  void step(Plant& plant, const ConstVectorRef& x, double h) {
    const TransformedTableau& tableau = method_.tableau;
    const double hg = h * method_.gamma;
    for (int i = 0; i < method_.stages; ++i) {
      if (i == 0) {
        f_ = f0_;
      } else {
        stage_ = x;
        for (int j = 0; j < i; ++j) stage_ += tableau.a[i][j] * u_[static_cast<std::size_t>(j)];
        plant.rhs(stage_, f_);
        for (int j = 0; j < i; ++j) {
          f_ += (tableau.c[i][j] / h) * u_[static_cast<std::size_t>(j)];
        }
      }
      VectorX& u = u_[static_cast<std::size_t>(i)];
      u = hg * f_;
      if (lu_ok_) {
        math::luSolveInPlace(w_.data(), pivots_.data(), static_cast<int>(u.size()), u.data());
      } else {
        u.setConstant(std::numeric_limits<double>::quiet_NaN());
      }
    }
    stats_.rhs_evals += method_.stages - 1;
    x1_ = x;
    err_.setZero();
    for (int j = 0; j < method_.stages; ++j) {
      x1_ += tableau.m[j] * u_[static_cast<std::size_t>(j)];
      err_ += tableau.e[j] * u_[static_cast<std::size_t>(j)];
    }
  }

  /// Weighted RMS of err_ (1 = at tolerance). With position_error_only, q̇'s error enters as the q
  /// error it causes over the step (h·e_q̇), weighted by q's tolerance (as the SDIRK does).
  [[nodiscard]] double errorNorm(const ConstVectorRef& x, double h) const {
    const Index n = x.size();
    const Index nq = n / 2;
    double sum = 0.0;
    for (Index i = 0; i < n; ++i) {
      const bool velocity = options_.position_error_only && i >= nq;
      const Index iw = velocity ? i - nq : i;
      const double scale = velocity ? h : 1.0;
      const double wi =
          1.0 / (options_.atol + options_.rtol * std::max(std::abs(x[iw]), std::abs(x1_[iw])));
      const double ei = scale * err_[i] * wi;
      sum += ei * ei;
    }
    return std::sqrt(sum / static_cast<double>(n));
  }

  IntegratorKind kind_;
  const Method& method_;
  JacobianTransform transform_;
  MatrixX jac_raw_;          ///< ∂f/∂x as evaluated (possibly stale)
  MatrixX jac_;              ///< the J of W = I − hγJ: transform(jac_raw_)
  MatrixX w_;                ///< LU factors of W = I − hγJ (math::luInPlace)
  std::vector<int> pivots_;  ///< W's row interchanges
  bool lu_ok_{false};
  std::array<VectorX, kStages> u_;
  VectorX f0_, stage_, f_, x1_, err_, x_jac_;
  double h_first_{0.0};  ///< step-size proposal for the first step of the next hold [s]
  bool jac_valid_{false};
  bool jac_fresh_{false};  ///< evaluated at the current step's start, no step accepted since
  double h_lu_{-1.0};
  double h_{0.0};
};

}  // namespace

std::unique_ptr<Integrator> makeRosenbrockIntegrator(int state_size,
                                                     IntegratorOptions options,
                                                     JacobianTransform transform,
                                                     IntegratorKind kind) {
  SOFTSHAPE_DEMAND(state_size > 0);
  SOFTSHAPE_DEMAND(kind == IntegratorKind::kRosenbrock || kind == IntegratorKind::kRosenbrock2);
  return std::make_unique<RosenbrockIntegrator>(state_size, options, std::move(transform), kind);
}

}  // namespace softshape::sim
