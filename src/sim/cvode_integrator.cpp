// SUNDIALS CVODE BDF with the dense direct solver and the plant's Jacobian; one CVODE instance per
// run, re-initialised with CVodeReInit at every hold (the input is discontinuous there).
#include <Eigen/Core>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "softshape/core/assert.hpp"
#include "softshape/sim/integrator.hpp"

namespace softshape::sim {

namespace {

class CvodeIntegrator final : public Integrator {
 public:
  CvodeIntegrator(int n, IntegratorOptions options) : Integrator(options), n_(n), jac_(n, n) {
    SOFTSHAPE_DEMAND(SUNContext_Create(nullptr, &ctx_) == 0);
    y_ = N_VNew_Serial(n_, ctx_);
    a_ = SUNDenseMatrix(n_, n_, ctx_);
    ls_ = SUNLinSol_Dense(y_, a_, ctx_);
    SOFTSHAPE_DEMAND(y_ != nullptr && a_ != nullptr && ls_ != nullptr);
  }
  ~CvodeIntegrator() override {
    if (mem_ != nullptr) CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(a_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  AdvanceStatus advance(
      Plant& plant, VectorRef x, double t0, double t1, const Input& input) override {
    SOFTSHAPE_DEMAND(x.size() == n_);
    plant.setInput(input);
    plant_ = &plant;
    Eigen::Map<VectorX>(N_VGetArrayPointer(y_), n_) = x;
    if (mem_ == nullptr) {
      mem_ = CVodeCreate(CV_BDF, ctx_);
      SOFTSHAPE_DEMAND(mem_ != nullptr);
      SOFTSHAPE_DEMAND(CVodeInit(mem_, &CvodeIntegrator::rhsFn, t0, y_) == CV_SUCCESS);
      SOFTSHAPE_DEMAND(CVodeSetErrHandlerFn(mem_, &CvodeIntegrator::silentErr, nullptr) ==
                       CV_SUCCESS);
      SOFTSHAPE_DEMAND(CVodeSStolerances(mem_, options_.rtol, options_.atol) == CV_SUCCESS);
      SOFTSHAPE_DEMAND(CVodeSetUserData(mem_, this) == CV_SUCCESS);
      SOFTSHAPE_DEMAND(CVodeSetLinearSolver(mem_, ls_, a_) == CV_SUCCESS);
      SOFTSHAPE_DEMAND(CVodeSetJacFn(mem_, &CvodeIntegrator::jacFn) == CV_SUCCESS);
      SOFTSHAPE_DEMAND(CVodeSetMaxNumSteps(mem_, options_.max_steps) == CV_SUCCESS);
      if (options_.max_step > 0.0) (void)CVodeSetMaxStep(mem_, options_.max_step);
    } else if (CVodeReInit(mem_, t0, y_) != CV_SUCCESS) {
      return AdvanceStatus::kSolverFailure;
    }
    if (CVodeSetStopTime(mem_, t1) != CV_SUCCESS) return AdvanceStatus::kSolverFailure;
    sunrealtype t = t0;
    const int flag = CVode(mem_, t1, y_, &t, CV_NORMAL);
    accumulateStats();
    x = Eigen::Map<VectorX>(N_VGetArrayPointer(y_), n_);
    plant_ = nullptr;
    if (flag < 0) {
      if (flag == CV_TOO_MUCH_WORK) return AdvanceStatus::kTooManySteps;
      if (flag == CV_TOO_CLOSE) return AdvanceStatus::kStepTooSmall;
      return AdvanceStatus::kSolverFailure;
    }
    return x.allFinite() ? AdvanceStatus::kOk : AdvanceStatus::kNonFinite;
  }

  void reset() override {
    stats_ = {};
    if (mem_ != nullptr) CVodeFree(&mem_);
    mem_ = nullptr;
  }
  [[nodiscard]] IntegratorKind kind() const noexcept override { return IntegratorKind::kCvode; }

 private:
  void accumulateStats() {
    long nst = 0, nfe = 0, netf = 0, nni = 0, ncfn = 0, nje = 0, nsetups = 0, nfels = 0;
    (void)CVodeGetNumSteps(mem_, &nst);
    (void)CVodeGetNumRhsEvals(mem_, &nfe);
    (void)CVodeGetNumErrTestFails(mem_, &netf);
    (void)CVodeGetNumNonlinSolvIters(mem_, &nni);
    (void)CVodeGetNumNonlinSolvConvFails(mem_, &ncfn);
    (void)CVodeGetNumJacEvals(mem_, &nje);
    (void)CVodeGetNumLinSolvSetups(mem_, &nsetups);
    (void)CVodeGetNumLinRhsEvals(mem_, &nfels);
    // CVodeReInit zeroes CVODE's counters: add this hold's counts.
    stats_.steps += nst;
    stats_.rhs_evals += nfe + nfels;
    stats_.rejected_steps += netf + ncfn;
    stats_.newton_iterations += nni;
    stats_.jacobian_evals += nje;
    stats_.factorizations += nsetups;
  }

  static int rhsFn(sunrealtype /*t*/, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<CvodeIntegrator*>(user);
    const Eigen::Map<const VectorX> ym(N_VGetArrayPointer(y), self->n_);
    Eigen::Map<VectorX> yd(N_VGetArrayPointer(ydot), self->n_);
    self->plant_->rhs(ym, yd);
    return yd.allFinite() ? 0 : 1;  // recoverable: CVODE retries with a smaller step
  }

  static int jacFn(sunrealtype /*t*/,
                   N_Vector y,
                   N_Vector /*fy*/,
                   SUNMatrix jac,
                   void* user,
                   N_Vector /*tmp1*/,
                   N_Vector /*tmp2*/,
                   N_Vector /*tmp3*/) {
    auto* self = static_cast<CvodeIntegrator*>(user);
    const Eigen::Map<const VectorX> ym(N_VGetArrayPointer(y), self->n_);
    self->plant_->jacobian(ym, self->jac_);
    // SUNDenseMatrix is column-major with leading dimension n, like Eigen's default.
    Eigen::Map<MatrixX>(SUNDenseMatrix_Data(jac), self->n_, self->n_) = self->jac_;
    return self->jac_.allFinite() ? 0 : 1;
  }

  static void silentErr(int /*code*/,
                        const char* /*module*/,
                        const char* /*function*/,
                        char* /*msg*/,
                        void* /*data*/) {}

  int n_;
  MatrixX jac_;
  SUNContext ctx_{nullptr};
  N_Vector y_{nullptr};
  SUNMatrix a_{nullptr};
  SUNLinearSolver ls_{nullptr};
  void* mem_{nullptr};
  Plant* plant_{nullptr};
};

}  // namespace

std::unique_ptr<Integrator> makeCvodeIntegrator(int state_size, IntegratorOptions options) {
  return std::make_unique<CvodeIntegrator>(state_size, options);
}

}  // namespace softshape::sim
