// Fixed-step RK4, fixed-step implicit Euler, the error-controlled SDIRK, and the name table.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "softshape/core/assert.hpp"
#include "softshape/sim/integrator.hpp"

namespace softshape::sim {

std::unique_ptr<Integrator> makeCvodeIntegrator(int state_size, IntegratorOptions options);

namespace {

bool allFinite(const ConstVectorRef& x) noexcept {
  return x.allFinite();
}

/// Number of equal sub-steps of at most `max_step` covering [t0, t1].
long numSubsteps(double t0, double t1, double max_step) noexcept {
  const double n = std::ceil((t1 - t0) / max_step - 1e-9);
  return std::max(1L, static_cast<long>(n));
}

// ------------------------------------------------------------------------------------ RK4
class Rk4Integrator final : public Integrator {
 public:
  Rk4Integrator(int n, IntegratorOptions options)
      : Integrator(options), k1_(n), k2_(n), k3_(n), k4_(n), tmp_(n) {}

  AdvanceStatus advance(
      Plant& plant, VectorRef x, double t0, double t1, const Input& input) override {
    plant.setInput(input);
    const long n = numSubsteps(t0, t1, options_.fixed_step);
    if (n > options_.max_steps) return AdvanceStatus::kTooManySteps;
    const double h = (t1 - t0) / static_cast<double>(n);
    for (long s = 0; s < n; ++s) {
      plant.rhs(x, k1_);
      tmp_ = x + 0.5 * h * k1_;
      plant.rhs(tmp_, k2_);
      tmp_ = x + 0.5 * h * k2_;
      plant.rhs(tmp_, k3_);
      tmp_ = x + h * k3_;
      plant.rhs(tmp_, k4_);
      x += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
      stats_.rhs_evals += 4;
      ++stats_.steps;
      if (!allFinite(x)) return AdvanceStatus::kNonFinite;
    }
    return AdvanceStatus::kOk;
  }
  void reset() override { stats_ = {}; }
  [[nodiscard]] IntegratorKind kind() const noexcept override { return IntegratorKind::kRk4; }

 private:
  VectorX k1_, k2_, k3_, k4_, tmp_;
};

// -------------------------------------------------------------------------- implicit Euler
class ImplicitEulerIntegrator final : public Integrator {
 public:
  ImplicitEulerIntegrator(int n, IntegratorOptions options)
      : Integrator(options), jac_(n, n), iter_(n, n), lu_(n), z_(n), fz_(n), r_(n), dz_(n) {}

  AdvanceStatus advance(
      Plant& plant, VectorRef x, double t0, double t1, const Input& input) override {
    plant.setInput(input);
    const long n = numSubsteps(t0, t1, options_.fixed_step);
    if (n > options_.max_steps) return AdvanceStatus::kTooManySteps;
    const double h = (t1 - t0) / static_cast<double>(n);
    for (long s = 0; s < n; ++s) {
      bool done = false;
      for (int attempt = 0; attempt < 2 && !done; ++attempt) {
        bool fresh = false;
        if (!jac_valid_ || attempt > 0) {
          plant.jacobian(x, jac_);
          ++stats_.jacobian_evals;
          jac_valid_ = true;
          fresh = true;
          h_lu_ = -1.0;
        }
        if (h != h_lu_) {
          iter_ = -h * jac_;
          iter_.diagonal().array() += 1.0;
          lu_.compute(iter_);
          ++stats_.factorizations;
          h_lu_ = h;
        }
        z_ = x;
        const double scale = 1.0 + x.cwiseAbs().maxCoeff();
        double prev = std::numeric_limits<double>::infinity();
        for (int it = 0; it < 4 * options_.max_newton_iterations; ++it) {
          plant.rhs(z_, fz_);
          ++stats_.rhs_evals;
          ++stats_.newton_iterations;
          r_ = z_ - x - h * fz_;
          dz_ = lu_.solve(r_);
          z_ -= dz_;
          const double dn = dz_.cwiseAbs().maxCoeff();
          if (!std::isfinite(dn) || dn > prev) break;  // diverging
          prev = dn;
          if (dn <= options_.newton_tolerance * scale) {
            done = true;
            break;
          }
        }
        if (!done && fresh) return AdvanceStatus::kSolverFailure;
      }
      if (!done) return AdvanceStatus::kSolverFailure;
      x = z_;
      ++stats_.steps;
      if (!allFinite(x)) return AdvanceStatus::kNonFinite;
    }
    return AdvanceStatus::kOk;
  }
  void reset() override {
    stats_ = {};
    jac_valid_ = false;
    h_lu_ = -1.0;
  }
  [[nodiscard]] IntegratorKind kind() const noexcept override {
    return IntegratorKind::kImplicitEuler;
  }

 private:
  MatrixX jac_, iter_;
  Eigen::PartialPivLU<MatrixX> lu_;
  VectorX z_, fz_, r_, dz_;
  bool jac_valid_{false};
  double h_lu_{-1.0};
};

// ----------------------------------------------------------------------------------- SDIRK
// Alexander's L-stable, stiffly accurate 3-stage SDIRK of order 3 (Alexander 1977):
//   γ = 0.4358665215…, c = (γ, (1+γ)/2, 1), b = last row of A.
// Embedded order-2 solution from stages 1 and 2 (b̂ below), error estimate
// filtered by (I − hγJ)⁻¹ (Shampine) so stiff components do not force tiny steps.
constexpr double kGamma = 0.43586652150845899942;
constexpr double kA21 = (1.0 - kGamma) / 2.0;
constexpr double kB1 = -(6.0 * kGamma * kGamma - 16.0 * kGamma + 1.0) / 4.0;
constexpr double kB2 = (6.0 * kGamma * kGamma - 20.0 * kGamma + 5.0) / 4.0;
constexpr double kB3 = kGamma;
// b̂: Σ b̂ = 1, Σ b̂ c = 1/2 with b̂3 = 0.
constexpr double kBh2 = (1.0 - 2.0 * kGamma) / (1.0 - kGamma);
constexpr double kBh1 = 1.0 - kBh2;
constexpr double kE1 = kB1 - kBh1;
constexpr double kE2 = kB2 - kBh2;
constexpr double kE3 = kB3;

class SdirkIntegrator final : public Integrator {
 public:
  SdirkIntegrator(int n, IntegratorOptions options)
      : Integrator(options),
        jac_(n, n),
        iter_(n, n),
        lu_(n),
        k0_(n),
        k1_(n),
        k2_(n),
        k3_(n),
        base_(n),
        z_(n),
        fz_(n),
        r_(n),
        dz_(n),
        err_(n),
        w_(n) {}

  AdvanceStatus advance(
      Plant& plant, VectorRef x, double t0, double t1, const Input& input) override {
    plant.setInput(input);
    if (!k0_valid_) {  // f at the current state: the first stage's predictor
      plant.rhs(x, k0_);
      ++stats_.rhs_evals;
      k0_valid_ = true;
    }  // else: f at the end of the last step (old input), good enough as a predictor
    double t = t0;
    double h = h_ > 0.0 ? h_ : options_.initial_step;
    if (options_.max_step > 0.0) h = std::min(h, options_.max_step);
    const double t_eps = 1e-12 * (std::abs(t1) + 1.0);
    long steps = 0;
    bool after_reject = false;
    while (t1 - t > t_eps) {
      if (++steps > options_.max_steps) return AdvanceStatus::kTooManySteps;
      const bool last = t + h >= t1 - t_eps;
      const double h_try = last ? t1 - t : h;
      if (h_try < 1e-14 * (std::abs(t) + 1.0)) return AdvanceStatus::kStepTooSmall;

      bool fresh = false;
      if (!jac_valid_) {
        plant.jacobian(x, jac_);
        ++stats_.jacobian_evals;
        jac_valid_ = true;
        fresh = true;
        h_lu_ = -1.0;
      }
      if (h_try != h_lu_) {
        iter_ = -(h_try * kGamma) * jac_;
        iter_.diagonal().array() += 1.0;
        lu_.compute(iter_);
        ++stats_.factorizations;
        h_lu_ = h_try;
      }
      for (Index i = 0; i < x.size(); ++i)
        w_[i] = 1.0 / (options_.atol + options_.rtol * std::abs(x[i]));

      const double hg = h_try * kGamma;
      bool ok = solveStage(plant, x, x, k0_, hg, k1_);
      if (ok) {
        base_ = x + (h_try * kA21) * k1_;
        ok = solveStage(plant, x, base_, k1_, hg, k2_);
      }
      if (ok) {
        base_ = x + (h_try * kB1) * k1_ + (h_try * kB2) * k2_;
        ok = solveStage(plant, x, base_, k2_, hg, k3_);
      }
      if (!ok) {
        if (!fresh) {
          jac_valid_ = false;  // retry the same step with a fresh Jacobian
        } else {
          ++stats_.rejected_steps;
          h = 0.25 * h_try;
          after_reject = true;
        }
        continue;
      }
      // z_ holds the stage-3 value = the new solution (stiffly accurate).
      r_ = (h_try * kE1) * k1_ + (h_try * kE2) * k2_ + (h_try * kE3) * k3_;
      err_.noalias() = lu_.solve(r_);  // filtered estimate, into its own buffer (no temporary)
      double sum = 0.0;
      const Index nq = x.size() / 2;
      for (Index i = 0; i < x.size(); ++i) {
        // q̇'s error counts as the q error it causes over one step (h·e_q̇) when
        // position_error_only; otherwise with its own weight.
        const Index iw = (options_.position_error_only && i >= nq) ? i - nq : i;
        const double scale = (options_.position_error_only && i >= nq) ? h_try : 1.0;
        const double wi =
            1.0 / (options_.atol + options_.rtol * std::max(std::abs(x[iw]), std::abs(z_[iw])));
        sum += (scale * err_[i] * wi) * (scale * err_[i] * wi);
      }
      const double err = std::sqrt(sum / static_cast<double>(x.size()));
      if (!std::isfinite(err)) {
        ++stats_.rejected_steps;
        h = 0.25 * h_try;
        after_reject = true;
        continue;
      }
      double fac = 0.9 * std::pow(std::max(err, 1e-10), -1.0 / 3.0);
      fac = std::clamp(fac, 0.2, after_reject ? 1.0 : 5.0);
      if (err <= 1.0) {
        t = last ? t1 : t + h_try;
        x = z_;
        k0_ = k3_;
        ++stats_.steps;
        after_reject = false;
        // A step truncated to land on t1 keeps the untruncated step for the next hold.
        if (!(last && h_try < h)) h = h_try * fac;
      } else {
        ++stats_.rejected_steps;
        h = h_try * fac;
        after_reject = true;
      }
      if (options_.max_step > 0.0) h = std::min(h, options_.max_step);
    }
    h_ = h;
    return allFinite(x) ? AdvanceStatus::kOk : AdvanceStatus::kNonFinite;
  }

  void reset() override {
    stats_ = {};
    jac_valid_ = false;
    h_lu_ = -1.0;
    h_ = 0.0;
    eta_ = 1.0;
    k0_valid_ = false;
  }
  [[nodiscard]] IntegratorKind kind() const noexcept override { return IntegratorKind::kSdirk; }

 private:
  /// Solves z − hγ f(z) = base by simplified Newton from z = base + hγ·guess; k = (z − base)/(hγ).
  bool solveStage(Plant& plant,
                  const ConstVectorRef& x,
                  const ConstVectorRef& base,
                  const VectorX& guess,
                  double hg,
                  VectorX& k) {
    (void)x;
    z_ = base + hg * guess;
    double prev = 0.0;
    // Stop when the estimated remaining error η·‖Δ‖ (weighted norm, 1 = tolerance) is below κ;
    // on the first iteration η is carried from the previous stage (Hairer & Wanner, SDIRK4).
    constexpr double kKappa = 0.05;
    eta_ = std::pow(std::max(eta_, 1e-16), 0.8);
    for (int it = 0; it < options_.max_newton_iterations; ++it) {
      plant.rhs(z_, fz_);
      ++stats_.rhs_evals;
      ++stats_.newton_iterations;
      r_ = z_ - base - hg * fz_;
      dz_ = lu_.solve(r_);
      z_ -= dz_;
      const double dn =
          std::sqrt(dz_.cwiseProduct(w_).squaredNorm() / static_cast<double>(dz_.size()));
      if (!std::isfinite(dn)) return false;
      if (it > 0) {
        const double theta = dn / prev;
        if (theta >= 0.9) {
          eta_ = 1.0;
          return false;
        }
        eta_ = theta / (1.0 - theta);
      }
      if (eta_ * dn <= kKappa || dn <= 1e-3 * kKappa) break;
      prev = dn;
      if (it + 1 == options_.max_newton_iterations) {
        eta_ = 1.0;
        return false;
      }
    }
    k = (z_ - base) / hg;
    return true;
  }

  MatrixX jac_, iter_;
  Eigen::PartialPivLU<MatrixX> lu_;
  VectorX k0_, k1_, k2_, k3_, base_, z_, fz_, r_, dz_, err_, w_;
  bool jac_valid_{false};
  bool k0_valid_{false};
  double h_lu_{-1.0};
  double h_{0.0};
  double eta_{1.0};
};

}  // namespace

std::string_view integratorName(IntegratorKind kind) noexcept {
  switch (kind) {
    case IntegratorKind::kCvode:
      return "cvode";
    case IntegratorKind::kSdirk:
      return "sdirk";
    case IntegratorKind::kRk4:
      return "rk4";
    case IntegratorKind::kImplicitEuler:
      return "implicit-euler";
    case IntegratorKind::kRosenbrock:
      return "rosenbrock";
    case IntegratorKind::kRosenbrock2:
      return "rosenbrock2";
  }
  return "unknown";
}

std::optional<IntegratorKind> integratorFromName(std::string_view name) noexcept {
  for (const auto kind : {IntegratorKind::kRosenbrock,
                          IntegratorKind::kRosenbrock2,
                          IntegratorKind::kSdirk,
                          IntegratorKind::kCvode,
                          IntegratorKind::kRk4,
                          IntegratorKind::kImplicitEuler}) {
    if (name == integratorName(kind)) return kind;
  }
  return std::nullopt;
}

std::string_view integratorNameList() noexcept {
  return "rosenbrock (default), rosenbrock2, sdirk, cvode, rk4, implicit-euler";
}

std::unique_ptr<Integrator> makeIntegrator(IntegratorKind kind,
                                           int state_size,
                                           IntegratorOptions options) {
  SOFTSHAPE_DEMAND(state_size > 0);
  switch (kind) {
    case IntegratorKind::kCvode:
      return makeCvodeIntegrator(state_size, options);
    case IntegratorKind::kSdirk:
      return std::make_unique<SdirkIntegrator>(state_size, options);
    case IntegratorKind::kRk4:
      return std::make_unique<Rk4Integrator>(state_size, options);
    case IntegratorKind::kImplicitEuler:
      return std::make_unique<ImplicitEulerIntegrator>(state_size, options);
    case IntegratorKind::kRosenbrock:
    case IntegratorKind::kRosenbrock2:
      return makeRosenbrockIntegrator(state_size, options, {}, kind);
  }
  return nullptr;
}

}  // namespace softshape::sim
