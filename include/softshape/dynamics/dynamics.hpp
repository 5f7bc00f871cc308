#pragma once
// Euler–Lagrange dynamics of the PCC chain (docs/model.md):
//   M(q) q̈ + C(q, q̇) q̇ + D q̇ + G(q) + K q = τ
// M by Gauss–Legendre quadrature over each segment plus the rigid bodies; C from the Christoffel
// symbols of the exact ∂M/∂q (computed as Σ Jᵀ W J̇, which equals the Christoffel form because every
// mass element is a point or a director whose Jacobian is a gradient); G = ∂U_g/∂q; K, D diagonal.

#include "softshape/core/types.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

/// How computeDynamicsTerms evaluates the velocity-product term.
enum class CoriolisTerms {
  kMatrix,   ///< the full Christoffel matrix C (data.C) and Cv = C q̇
  kProduct,  ///< Cv = C q̇ only, from the bias accelerations (q̈ = 0) of every mass element, a
             ///< recursive Newton–Euler pass about 2× cheaper; data.C is left untouched
};

/// Computes M, C (or only C q̇), G, Kq, Dv, Cv and the energies at (q, v) into data. No allocation.
void computeDynamicsTerms(const Model& model,
                          Data& data,
                          const ConstVectorRef& q,
                          const ConstVectorRef& v,
                          CoriolisTerms coriolis = CoriolisTerms::kMatrix);

/// q̈ = M⁻¹(τ − C q̇ − D q̇ − G − K q), τ over all nq coordinates; result in data.qdd. Evaluates
/// C q̇ only (CoriolisTerms::kProduct): data.C is not updated.
const VectorX& forwardDynamics(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v,
                               const ConstVectorRef& tau);

/// τ = M q̈ + C q̇ + D q̇ + G + K q; result in data.tau (C q̇ only, as forwardDynamics).
const VectorX& inverseDynamics(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v,
                               const ConstVectorRef& a);

/// Gravity force G(q) only (cheaper than computeDynamicsTerms); result in data.G.
const VectorX& computeGravity(const Model& model, Data& data, const ConstVectorRef& q);

/// Total mechanical energy T + U_g + U_e [J] at (q, v); also fills data's energies.
double computeMechanicalEnergy(const Model& model,
                               Data& data,
                               const ConstVectorRef& q,
                               const ConstVectorRef& v);

/// ∂q̈/∂q̇ = −M⁻¹(2C + D) at (q, v) (exact: the Christoffel symbols are symmetric in their last two
/// indices), nq × nq into `out`. Evaluates the C matrix; no allocation. Leaves data's M, C and
/// M_llt at (q, v).
void velocityJacobian(const Model& model,
                      Data& data,
                      const ConstVectorRef& q,
                      const ConstVectorRef& v,
                      Eigen::Ref<MatrixX> out);

/// How forwardDynamicsJacobians evaluates ∂q̈/∂q.
enum class DerivativeMethod {
  kAnalytic,  ///< exact: −M⁻¹ ∂τ/∂q of inverseDynamicsDerivatives at q̈ (dual numbers)
  kCentralDifferences,  ///< central differences of forwardDynamics, step 1e-6 max(1, |q_k|)
};

/// Jacobians of q̈ = f(q, q̇, τ): ∂q̈/∂q (DerivativeMethod) and ∂q̈/∂q̇ = −M⁻¹(2C + D) (exact: the
/// Christoffel symbols are symmetric in their last two indices). Both nq × nq. No allocation;
/// leaves data at (q, v) as forwardDynamics does (data.qdd = q̈) and data.C at (q, v) as well.
void forwardDynamicsJacobians(const Model& model,
                              Data& data,
                              const ConstVectorRef& q,
                              const ConstVectorRef& v,
                              const ConstVectorRef& tau,
                              Eigen::Ref<MatrixX> dqdd_dq,
                              Eigen::Ref<MatrixX> dqdd_dv,
                              DerivativeMethod method = DerivativeMethod::kAnalytic);

/// Exact partial derivatives of inverse dynamics τ = M q̈ + C q̇ + D q̇ + G + K q at (q, q̇, q̈):
/// ∂τ/∂q, ∂τ/∂q̇ (= 2C + D) and ∂τ/∂q̈ (= M), each nq × nq, column k the derivative along
/// coordinate k. Forward-mode dual numbers through the recursive Newton–Euler pass of rnea.hpp,
/// one pass a segment seeding its own coordinates: rounding-level exact, no allocation. Any
/// output may be an empty (0 × 0) matrix to skip it.
void inverseDynamicsDerivatives(const Model& model,
                                const ConstVectorRef& q,
                                const ConstVectorRef& v,
                                const ConstVectorRef& a,
                                Eigen::Ref<MatrixX> dtau_dq,
                                Eigen::Ref<MatrixX> dtau_dv,
                                Eigen::Ref<MatrixX> dtau_da);

/// τ of the recursive Newton–Euler pass (rnea.hpp) in double: the same as inverseDynamics to
/// rounding by a different algorithm, for checks. No allocation.
void inverseDynamicsRecursive(const Model& model,
                              const ConstVectorRef& q,
                              const ConstVectorRef& v,
                              const ConstVectorRef& a,
                              VectorRef tau);

}  // namespace softshape
