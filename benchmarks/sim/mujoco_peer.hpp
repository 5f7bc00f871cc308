#pragma once
// MuJoCo (Debian libmujoco-dev, 2.2.2) models of the same work as the softshape benchmarks, so that
// sim_benchmark measures both in one run (docs/performance.md "Against MuJoCo"). Built only when
// MuJoCo is found (SOFTSHAPE_HAVE_MUJOCO).
//
// The rigid-link stand-ins for SV2 (robots/sv2.yaml: S1 95 mm, 0.3405 kg + a 0.2025 kg platform,
// K = 3.385 N·m/rad, η = 0.854 s; S2 300 mm, 0.639 kg, K = 0.587 N·m/rad, η = 0.191 s; radius
// 32.5 mm; upright, gravity −z):
//   hinge6  three links, each on two hinges (x then y): S1 as two half-length links (each joint
//           2K, so that the two in series bend as S1), S2 as one link; 6 DOF.
//   ball2   S1 and S2 as one link each on a ball joint; 6 DOF.
//   ballN   N links of 0.1 m on ball joints (the N-segment chains of dynamics_benchmark); 3N DOF.
// Joint stiffness K and damping ηK as MuJoCo joint attributes; inertias from capsule geoms.
// Contacts are disabled (the softshape models have none; with them MuJoCo's collision pass for
// the non-adjacent links costs more than its dynamics).

#include <cstdio>
#include <memory>
#include <mujoco/mujoco.h>
#include <stdexcept>
#include <string>

namespace softshape::bench {

struct MjModelDeleter {
  void operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

/// A capsule link of `length` [m] and `mass` [kg] on the joints `joints` (MJCF), with `inner`
/// bodies attached at its tip.
inline std::string mjLink(const std::string& name,
                          double length,
                          double mass,
                          const std::string& joints,
                          const std::string& inner) {
  char geom[256];
  std::snprintf(geom,
                sizeof geom,
                "<geom type='capsule' fromto='0 0 0 0 0 %.6f' size='0.0325' mass='%.6f'/>",
                length,
                mass);
  char tip[64];
  std::snprintf(tip, sizeof tip, "<body pos='0 0 %.6f'>", length);
  return "<body name='" + name + "'>" + joints + geom +
         (inner.empty() ? "" : tip + inner + "</body>") + "</body>";
}

inline std::string mjJoint(const char* type, const char* axis, double stiffness, double damping) {
  char j[192];
  std::snprintf(j,
                sizeof j,
                "<joint type='%s' axis='%s' stiffness='%.6f' damping='%.6f'/>",
                type,
                axis,
                stiffness,
                damping);
  return j;
}

inline std::string mjHinges(double k, double eta) {
  return mjJoint("hinge", "1 0 0", k, eta * k) + mjJoint("hinge", "0 1 0", k, eta * k);
}

/// MJCF of a model: `body` inside the world body, integrator "Euler" or "implicit", step [s].
inline std::string mjDocument(const std::string& body, const char* integrator, double timestep) {
  char option[200];
  std::snprintf(option,
                sizeof option,
                "<option timestep='%.6f' integrator='%s' gravity='0 0 -9.81'>"
                "<flag contact='disable'/></option>",
                timestep,
                integrator);
  return std::string("<mujoco>") + option + "<worldbody>" + body + "</worldbody></mujoco>";
}

inline std::string mjHinge6(const char* integrator, double timestep) {
  constexpr double kS1 = 3.385, kS2 = 0.587, etaS1 = 0.854, etaS2 = 0.191;
  const std::string platform =
      "<geom type='cylinder' pos='0 0 0' size='0.0325 0.002' mass='0.2025'/>";
  const std::string s2 = mjLink("s2", 0.300, 0.639, mjHinges(kS2, etaS2), "");
  const std::string s1b = mjLink("s1b", 0.0475, 0.17025, mjHinges(2 * kS1, etaS1), platform + s2);
  return mjDocument(
      mjLink("s1a", 0.0475, 0.17025, mjHinges(2 * kS1, etaS1), s1b), integrator, timestep);
}

inline std::string mjBall2() {
  const std::string s2 = mjLink("s2", 0.300, 0.639, mjJoint("ball", "0 0 1", 0.587, 0.112), "");
  return mjDocument(
      mjLink("s1", 0.095, 0.543, mjJoint("ball", "0 0 1", 3.385, 2.89), s2), "Euler", 0.005);
}

inline std::string mjBallChain(int n) {
  std::string inner;
  for (int i = n - 1; i >= 0; --i) {
    inner = mjLink("l" + std::to_string(i), 0.1, 0.3, mjJoint("ball", "0 0 1", 2.0, 0.5), inner);
  }
  return mjDocument(inner, "Euler", 0.005);
}

/// Compiles MJCF text (through MuJoCo's virtual file system); throws with MuJoCo's message.
inline MjModelPtr mjCompile(const std::string& xml) {
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  if (mj_makeEmptyFileVFS(&vfs, "model.xml", static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("MuJoCo VFS: cannot add model.xml");
  }
  const int index = mj_findFileVFS(&vfs, "model.xml");
  std::copy(xml.begin(), xml.end(), static_cast<char*>(vfs.filedata[index]));
  char error[1024] = "";
  MjModelPtr model(mj_loadXML("model.xml", &vfs, error, sizeof error));
  mj_deleteVFS(&vfs);
  if (!model) throw std::runtime_error(std::string("MuJoCo: ") + error);
  return model;
}

}  // namespace softshape::bench
