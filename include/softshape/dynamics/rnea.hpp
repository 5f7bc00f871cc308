#pragma once
// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + D q̇ + G(q) + K q of the PCC chain as a recursive
// Newton–Euler pass, written for a generic scalar T (double, std::complex<double>, math::Dual<W>)
// (docs/model.md §5, "Derivatives"). Base → tip: frame poses, velocities and accelerations, with
// gravity as an upward acceleration of the base; every mass element's acceleration p̈ − g,
// projected on its own segment's coordinates. Tip → base: the wrench of everything beyond each
// tip, projected on the spatial columns. No M, no C matrix, no storage beyond the recursion's
// stack frames (one per segment): evaluated on dual numbers it gives ∂τ/∂q, ∂τ/∂q̇ and ∂τ/∂q̈ = M
// exactly; on complex numbers, the complex-step derivative. The double instantiation is an
// independent check of dynamics.cpp's M, C q̇ and G (the same model, a different algorithm).
//
// Input: in.q(j), in.v(j), in.a(j) return coordinate j as a T; optionally in.active(i) (segment
// i's coordinates carry tangents) and in.tangentsOnly() (only τ's tangents are read), which let a
// derivative pass evaluate the local maps of the other segments in double and skip what carries no
// tangent. Output: out(j, τ_j) once per j.

#include <cmath>
#include <cstddef>

#include "softshape/core/isa_dispatch.hpp"
#include "softshape/math/dual.hpp"
#include "softshape/math/pcc_functions.hpp"
#include "softshape/model/model.hpp"

namespace softshape::rnea {

template <class T>
struct Vec3 {
  T x[3];
  T& operator[](int i) noexcept { return x[i]; }
  const T& operator[](int i) const noexcept { return x[i]; }
};
template <class T>
inline Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) noexcept {
  return {{a[0] + b[0], a[1] + b[1], a[2] + b[2]}};
}
template <class T>
inline Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) noexcept {
  return {{a[0] - b[0], a[1] - b[1], a[2] - b[2]}};
}
template <class T, class S>
inline Vec3<T> scaled(const S& s, const Vec3<T>& a) noexcept {
  return {{s * a[0], s * a[1], s * a[2]}};
}
template <class T>
inline Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) noexcept {
  return {{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}
template <class T>
inline T dot(const Vec3<T>& a, const Vec3<T>& b) noexcept {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <class T>
inline Vec3<T> zero3() noexcept {
  return {{T(0.0), T(0.0), T(0.0)}};
}

/// Rotation as rows: m[r][c].
template <class T>
struct Mat3 {
  T m[3][3];
  [[nodiscard]] Vec3<T> operator*(const Vec3<T>& a) const noexcept {
    Vec3<T> r;
    for (int i = 0; i < 3; ++i) r[i] = m[i][0] * a[0] + m[i][1] * a[1] + m[i][2] * a[2];
    return r;
  }
  /// mᵀ a
  [[nodiscard]] Vec3<T> transposeTimes(const Vec3<T>& a) const noexcept {
    Vec3<T> r;
    for (int i = 0; i < 3; ++i) r[i] = m[0][i] * a[0] + m[1][i] * a[1] + m[2][i] * a[2];
    return r;
  }
  [[nodiscard]] Mat3 operator*(const Mat3& b) const noexcept {
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        r.m[i][j] = m[i][0] * b.m[0][j] + m[i][1] * b.m[1][j] + m[i][2] * b.m[2][j];
    return r;
  }
};
template <class T>
inline Vec3<T> vectorFrom(const Vector3& a) noexcept {
  return {{T(a[0]), T(a[1]), T(a[2])}};
}
template <class T>
inline Mat3<T> matrixFrom(const Matrix3& a) noexcept {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = T(a(i, j));
  return r;
}

/// A scalar function of a segment's own coordinates c = (Δx, Δy, δL) along the trajectory
/// c(t) = c + ċ t + c̈ t²/2: value, gradient in c, rate and second rate (with c̈).
template <class T>
struct LocalJet {
  T v;
  T g[3];
  T d;
  T dd;
};
template <class T>
inline LocalJet<T> operator*(const LocalJet<T>& a, const LocalJet<T>& b) noexcept {
  LocalJet<T> r;
  r.v = a.v * b.v;
  for (int k = 0; k < 3; ++k) r.g[k] = a.v * b.g[k] + b.v * a.g[k];
  r.d = a.v * b.d + b.v * a.d;
  r.dd = a.dd * b.v + 2.0 * (a.d * b.d) + a.v * b.dd;
  return r;
}
template <class T>
inline LocalJet<T> negated(const LocalJet<T>& a) noexcept {
  return {-a.v, {-a.g[0], -a.g[1], -a.g[2]}, -a.d, -a.dd};
}
template <class T>
inline LocalJet<T> oneMinus(const LocalJet<T>& a) noexcept {
  return {1.0 - a.v, {-a.g[0], -a.g[1], -a.g[2]}, -a.d, -a.dd};
}
/// a · c_k for coordinate k with value c, rate cd and acceleration ca.
template <class T>
inline LocalJet<T> timesCoordinate(
    const LocalJet<T>& a, const T& c, const T& cd, const T& ca, int k) noexcept {
  LocalJet<T> r;
  r.v = c * a.v;
  for (int j = 0; j < 3; ++j) r.g[j] = c * a.g[j];
  r.g[k] = r.g[k] + a.v;
  r.d = c * a.d + cd * a.v;
  r.dd = c * a.dd + 2.0 * (cd * a.d) + ca * a.v;
  return r;
}

/// The local PCC map at σ (docs/model.md §1) as LocalJets: rotation R[r][c] (third column only
/// with full_rotation) and translation t[r].
template <class T>
struct LocalMap {
  LocalJet<T> R[3][3];
  LocalJet<T> t[3];
};
template <class T>
inline void localMap(double rest_length,
                     double sigma,
                     const Vec3<T>& c,
                     const Vec3<T>& cd,
                     const Vec3<T>& ca,
                     bool full_rotation,
                     LocalMap<T>& out) noexcept {
  const T& x = c[0];
  const T& y = c[1];
  const T len = rest_length + c[2];
  LocalJet<T> u;
  u.v = x * x + y * y;
  u.g[0] = 2.0 * x;
  u.g[1] = 2.0 * y;
  u.g[2] = T(0.0);
  u.d = 2.0 * (x * cd[0] + y * cd[1]);
  u.dd = 2.0 * (cd[0] * cd[0] + cd[1] * cd[1] + x * ca[0] + y * ca[1]);
  const double s2 = sigma * sigma;
  T fa[3];
  T fb[3];
  math::alphaBetaOf(s2 * u.v, fa, fb);
  // A = σ²α(σ²u), B = σβ(σ²u) as functions of u: f(u) with u-derivatives f1, f2.
  const auto function_of = [&u](const T& f0, const T& f1, const T& f2) {
    LocalJet<T> r;
    r.v = f0;
    for (int k = 0; k < 3; ++k) r.g[k] = f1 * u.g[k];
    r.d = f1 * u.d;
    r.dd = f2 * (u.d * u.d) + f1 * u.dd;
    return r;
  };
  const double s4 = s2 * s2;
  const LocalJet<T> A = function_of(s2 * fa[0], s4 * fa[1], (s4 * s2) * fa[2]);
  const LocalJet<T> B = function_of(sigma * fb[0], (sigma * s2) * fb[1], (sigma * s4) * fb[2]);
  const LocalJet<T> Ax = timesCoordinate(A, x, cd[0], ca[0], 0);
  const LocalJet<T> Ay = timesCoordinate(A, y, cd[1], ca[1], 1);
  const LocalJet<T> Axy = timesCoordinate(Ax, y, cd[1], ca[1], 1);
  const LocalJet<T> Bx = timesCoordinate(B, x, cd[0], ca[0], 0);
  const LocalJet<T> By = timesCoordinate(B, y, cd[1], ca[1], 1);
  out.R[0][0] = oneMinus(timesCoordinate(Ax, x, cd[0], ca[0], 0));
  out.R[0][1] = negated(Axy);
  out.R[1][0] = out.R[0][1];
  out.R[1][1] = oneMinus(timesCoordinate(Ay, y, cd[1], ca[1], 1));
  out.R[2][0] = negated(Bx);
  out.R[2][1] = negated(By);
  if (full_rotation) {
    out.R[0][2] = Bx;
    out.R[1][2] = By;
    out.R[2][2] = oneMinus(A * u);
  }
  out.t[0] = timesCoordinate(Ax, len, cd[2], ca[2], 2);
  out.t[1] = timesCoordinate(Ay, len, cd[2], ca[2], 2);
  out.t[2] = timesCoordinate(B, len, cd[2], ca[2], 2);
}

/// vee of the skew part of A Bᵀ, A and B picked from the rotation jets by `a`, `b`.
template <class T, class PartA, class PartB>
inline Vec3<T> veeOfProduct(const LocalMap<T>& map, PartA a, PartB b) noexcept {
  const auto entry = [&](int i, int j) {
    T s = a(map.R[i][0]) * b(map.R[j][0]);
    for (int c = 1; c < 3; ++c) s = s + a(map.R[i][c]) * b(map.R[j][c]);
    return s;
  };
  return {{0.5 * (entry(2, 1) - entry(1, 2)),
           0.5 * (entry(0, 2) - entry(2, 0)),
           0.5 * (entry(1, 0) - entry(0, 1))}};
}

/// Pose, velocity and acceleration of a frame: rotation R, origin o, angular velocity w and
/// acceleration aw, origin velocity od and acceleration ao (world; ao carries −g).
template <class T>
struct FrameMotion {
  Mat3<T> R;
  Vec3<T> o, w, od, aw, ao;
};

/// A wrench about the world origin: force f and moment n.
template <class T>
struct Wrench {
  Vec3<T> f, n;
};

namespace detail {

// flatten: the dual-number operations are small loops over the tangents that only pay off inlined
// into one body (an out-of-line cross product of a Dual costs more than its arithmetic).
// The per-segment bodies (ownMass, tipMotion, with the local maps: ≈ 20 kB of Dual<3> jets) are
// kept out of line, so that a recursion frame of segmentPass holds only the frame motion and the
// columns (≈ 5 kB with Dual<3>): hundreds of segments stay well within a thread's stack. In
// portable builds with runtime dispatch the three are compiled for each instruction set
// (SOFTSHAPE_ISA_CLONES, which includes flatten).
#if SOFTSHAPE_ISA_DISPATCH_ACTIVE
#define SOFTSHAPE_RNEA_FLATTEN SOFTSHAPE_ISA_CLONES
#define SOFTSHAPE_RNEA_BODY SOFTSHAPE_ISA_CLONES __attribute__((noinline))
#elif defined(__GNUC__)
#define SOFTSHAPE_RNEA_FLATTEN __attribute__((flatten))
#define SOFTSHAPE_RNEA_BODY __attribute__((flatten, noinline))
#else
#define SOFTSHAPE_RNEA_FLATTEN
#define SOFTSHAPE_RNEA_BODY
#endif

template <class T, class U>
inline Vec3<T> promoted(const Vec3<U>& a) noexcept {
  return {{T(a[0]), T(a[1]), T(a[2])}};
}

// Optional hints of an Input (C++20 requires): active(i) is false when segment i's own
// coordinates carry no tangent (its local maps are then evaluated in double), and tangentsOnly()
// is true when the caller reads only the tangents of τ (the own mass of segments upstream of
// every active one then contributes nothing and is skipped).
template <class Input>
bool segmentActive(const Input& in, std::size_t i) {
  if constexpr (requires { in.active(i); }) {
    return in.active(i);
  } else {
    return true;
  }
}
template <class Input>
bool tangentsOnly(const Input& in) {
  if constexpr (requires { in.tangentsOnly(); }) {
    return in.tangentsOnly();
  } else {
    return false;
  }
}

// Own mass of a segment: Gauss points t(σ) (weight dm) and directors R_l e_x, R_l e_y (weight
// wd), accelerations in the base frame; the local maps in U (T, or double when the segment's
// coordinates carry no tangent).
template <class T, class U>
SOFTSHAPE_RNEA_BODY void ownMass(const Model& model,
                                 const SegmentModel& seg,
                                 const FrameMotion<T>& frame,
                                 const Vec3<U>& c,
                                 const Vec3<U>& cd,
                                 const Vec3<U>& ca,
                                 T tau_own[3],
                                 Wrench<T>& own) {
  const Vec3<T> omega = frame.R.transposeTimes(frame.w);
  const Vec3<T> alpha = frame.R.transposeTimes(frame.aw);
  const Vec3<T> a0 = frame.R.transposeTimes(frame.ao);
  Vec3<T> force = zero3<T>();
  Vec3<T> moment = zero3<T>();
  LocalMap<U> map;
  for (std::size_t gp = 0; gp < model.quadrature_nodes.size(); ++gp) {
    localMap(seg.rest_length, model.quadrature_nodes[gp], c, cd, ca, false, map);
    const double weight = model.quadrature_weights[gp];
    const auto element = [&](const LocalJet<U>* p[3], double w, bool point) {
      Vec3<T> x;
      Vec3<T> xd;
      Vec3<T> xdd;
      for (int r = 0; r < 3; ++r) {
        x[r] = T(p[r]->v);
        xd[r] = T(p[r]->d);
        xdd[r] = T(p[r]->dd);
      }
      Vec3<T> acc = cross(alpha, x) + cross(omega, cross(omega, x) + scaled(2.0, xd)) + xdd;
      if (point) acc = acc + a0;
      for (int k = 0; k < 3; ++k) {
        tau_own[k] =
            tau_own[k] + w * (p[0]->g[k] * acc[0] + p[1]->g[k] * acc[1] + p[2]->g[k] * acc[2]);
      }
      if (point) force = force + scaled(w, acc);
      moment = moment + scaled(w, cross(x, acc));
    };
    const LocalJet<U>* t[3] = {&map.t[0], &map.t[1], &map.t[2]};
    element(t, weight * seg.mass, true);
    for (int e = 0; e < 2; ++e) {
      const LocalJet<U>* d[3] = {&map.R[0][e], &map.R[1][e], &map.R[2][e]};
      element(d, weight * seg.director_weight, false);
    }
  }
  own.f = frame.R * force;
  own.n = cross(frame.o, own.f) + frame.R * moment;
}

// The tip frame's motion and the spatial columns (col_v, col_w) of the own coordinates there.
template <class T, class U>
SOFTSHAPE_RNEA_BODY void tipMotion(const SegmentModel& seg,
                                   const FrameMotion<T>& frame,
                                   const Vec3<U>& c,
                                   const Vec3<U>& cd,
                                   const Vec3<U>& ca,
                                   FrameMotion<T>& next,
                                   Vec3<T> col_v[3],
                                   Vec3<T> col_w[3]) {
  LocalMap<U> tip;
  localMap(seg.rest_length, 1.0, c, cd, ca, true, tip);
  Vec3<T> tl;
  Vec3<T> tld;
  Vec3<T> tldd;
  Mat3<T> Rl;
  for (int r = 0; r < 3; ++r) {
    tl[r] = T(tip.t[r].v);
    tld[r] = T(tip.t[r].d);
    tldd[r] = T(tip.t[r].dd);
    for (int cc = 0; cc < 3; ++cc) Rl.m[r][cc] = T(tip.R[r][cc].v);
  }
  const auto value = [](const LocalJet<U>& j) { return j.v; };
  const auto rate = [](const LocalJet<U>& j) { return j.d; };
  const auto second_rate = [](const LocalJet<U>& j) { return j.dd; };
  const Vec3<T> Rt = frame.R * tl;
  const Vec3<T> Rtd = frame.R * tld;
  next.o = frame.o + Rt;
  next.od = frame.od + cross(frame.w, Rt) + Rtd;
  next.ao = frame.ao + cross(frame.aw, Rt) + cross(frame.w, cross(frame.w, Rt) + scaled(2.0, Rtd)) +
            frame.R * tldd;
  // R vee(Ṙ_l R_lᵀ)
  const Vec3<T> w_rel = frame.R * promoted<T>(veeOfProduct(tip, rate, value));
  next.w = frame.w + w_rel;
  // vee(R̈_l R_lᵀ) is the relative angular acceleration (Ṙ_l Ṙ_lᵀ is symmetric)
  next.aw = frame.aw + cross(frame.w, w_rel) +
            frame.R * promoted<T>(veeOfProduct(tip, second_rate, value));
  next.R = frame.R * Rl;
  for (int k = 0; k < 3; ++k) {
    if (seg.q_index[static_cast<std::size_t>(k)] < 0) continue;
    const auto gradient = [k](const LocalJet<U>& j) { return j.g[k]; };
    col_w[k] = frame.R * promoted<T>(veeOfProduct(tip, gradient, value));
    Vec3<T> dt;
    for (int r = 0; r < 3; ++r) dt[r] = T(tip.t[r].g[k]);
    col_v[k] = frame.R * dt - cross(col_w[k], next.o);
  }
}

// frame_has_tangents: some segment upstream (or this one) carries tangents.
template <class T, class Input, class Output>
SOFTSHAPE_RNEA_FLATTEN Wrench<T> segmentPass(const Model& model,
                                             std::size_t i,
                                             FrameMotion<T> frame,
                                             bool frame_has_tangents,
                                             const Input& in,
                                             Output& out) {
  const SegmentModel& seg = model.segments[i];
  // mount: a fixed transform from the previous tip
  {
    const Vec3<T> offset = frame.R * vectorFrom<T>(seg.mount.translation());
    frame.o = frame.o + offset;
    frame.od = frame.od + cross(frame.w, offset);
    frame.ao = frame.ao + cross(frame.aw, offset) + cross(frame.w, cross(frame.w, offset));
    frame.R = frame.R * matrixFrom<T>(Matrix3(seg.mount.linear()));
  }
  Vec3<T> c = zero3<T>();
  Vec3<T> cd = zero3<T>();
  Vec3<T> ca = zero3<T>();
  for (int k = 0; k < 3; ++k) {
    const int a = seg.q_index[static_cast<std::size_t>(k)];
    if (a < 0) continue;
    c[k] = in.q(a);
    cd[k] = in.v(a);
    ca[k] = in.a(a);
  }
  const bool active = segmentActive(in, i);
  frame_has_tangents = frame_has_tangents || active;

  T tau_own[3] = {T(0.0), T(0.0), T(0.0)};
  Wrench<T> own{zero3<T>(), zero3<T>()};
  FrameMotion<T> next;
  Vec3<T> col_w[3];
  Vec3<T> col_v[3];
  if (active) {
    if (seg.mass > 0.0) ownMass(model, seg, frame, c, cd, ca, tau_own, own);
    tipMotion(seg, frame, c, cd, ca, next, col_v, col_w);
  } else {
    const auto real = [](const Vec3<T>& x) {
      return Vec3<double>{{math::realValue(x[0]), math::realValue(x[1]), math::realValue(x[2])}};
    };
    const Vec3<double> cr = real(c);
    const Vec3<double> cdr = real(cd);
    const Vec3<double> car = real(ca);
    if (seg.mass > 0.0 && (frame_has_tangents || !tangentsOnly(in))) {
      ownMass(model, seg, frame, cr, cdr, car, tau_own, own);
    }
    tipMotion(seg, frame, cr, cdr, car, next, col_v, col_w);
  }

  // Everything beyond the tip: the rigid bodies fixed in it, then the next segments.
  Wrench<T> beyond{zero3<T>(), zero3<T>()};
  for (const RigidBodyModel& body : model.bodies) {
    if (body.segment != static_cast<int>(i)) continue;
    const Vec3<T> r = next.R * vectorFrom<T>(body.com);
    const Vec3<T> p = next.o + r;
    const Vec3<T> acc = next.ao + cross(next.aw, r) + cross(next.w, cross(next.w, r));
    beyond.f = beyond.f + scaled(body.mass, acc);
    beyond.n = beyond.n + scaled(body.mass, cross(p, acc));
    for (int e = 0; e < 3; ++e) {
      const Vec3<T> d = next.R * vectorFrom<T>(Vector3(body.directors.col(e)));
      const Vec3<T> dacc = cross(next.aw, d) + cross(next.w, cross(next.w, d));
      beyond.n = beyond.n + scaled(body.director_weights[e], cross(d, dacc));
    }
  }
  if (i + 1 < model.segments.size()) {
    const Wrench<T> rest = segmentPass<T>(model, i + 1, next, frame_has_tangents, in, out);
    beyond.f = beyond.f + rest.f;
    beyond.n = beyond.n + rest.n;
  }
  for (int k = 0; k < 3; ++k) {
    const int a = seg.q_index[static_cast<std::size_t>(k)];
    if (a < 0) continue;
    out(a,
        tau_own[k] + dot(col_v[k], beyond.f) + dot(col_w[k], beyond.n) + model.stiffness[a] * c[k] +
            model.damping[a] * cd[k]);
  }
  return {beyond.f + own.f, beyond.n + own.n};
}

}  // namespace detail

/// τ = M q̈ + C q̇ + D q̇ + G + K q at (in.q, in.v, in.a), out(j, τ_j) for every coordinate j.
template <class T, class Input, class Output>
void inverseDynamics(const Model& model, const Input& in, Output& out) {
  if (model.segments.empty()) return;
  FrameMotion<T> base;
  base.R = matrixFrom<T>(Matrix3(model.base.linear()));
  base.o = vectorFrom<T>(Vector3(model.base.translation()));
  base.w = zero3<T>();
  base.od = zero3<T>();
  base.aw = zero3<T>();
  base.ao = vectorFrom<T>(Vector3(-model.gravity));  // gravity as an upward base acceleration
  (void)detail::segmentPass<T>(model, 0, base, false, in, out);
}

}  // namespace softshape::rnea
