#pragma once
// Bond plasticity: before its force is taken, every step, a bond moves its
// plastic strain e_p just enough that its elastic strain never exceeds eps_p.
//   cap r0 (LAMMPS bpm/spring/plastic): e = (r - r0)/r0;
//     e_p = min(max(e_p, e - eps_p), e + eps_p)
//   cap r_eq (the paper's wording): |(r - r_eq)/r_eq| <= eps_p with r_eq = (1 + e_p) r0.
// r_eq = (1 + e_p) r0 either way; with e_p = 0 that is r0 exactly, so an
// unyielded bond computes the same bits as an elastic one.
// BondHarmonicPlastic is the bond law (bond_law.hpp) of harmonic bonds that
// yield so: the cap r0 as the loops' vectorised clamp, the cap r_eq screened.
#include <algorithm>
#include <cstdint>

#include "core/effects/bond_harmonic.hpp"
#include "core/effects/bond_law.hpp"
#include "core/state/model.hpp"

namespace gp {

struct BondPlastic {
  double eps_p;
  PlasticCap cap;

  // Updates e_p for a bond of current length r; returns true if it moved.
  bool update(double r, double r0, double& e_p) const {
    if (cap == PlasticCap::r0) {
      const double moved = clamp_r0(r, r0, e_p);
      const bool changed = moved != e_p;
      e_p = moved;
      return changed;
    }
    const double r_eq = (1.0 + e_p) * r0;
    const double s = (r - r_eq) / r_eq;
    if (s > eps_p) {
      e_p = r / ((1.0 + eps_p) * r0) - 1.0;
      return true;
    }
    if (s < -eps_p) {
      e_p = r / ((1.0 - eps_p) * r0) - 1.0;
      return true;
    }
    return false;
  }
  // The cap r0 rule as a clamp, e_p' = min(max(e_p, e - eps_p), e + eps_p):
  // branch-free, so the bond loop applies it to every bond in its vector
  // pass. It returns e_p's own bits when the bond does not yield, and an
  // unyielded bond (e_p = 0) yields exactly when |e| > eps_p, since
  // fl(e - eps_p) > 0 iff e > eps_p.
  double clamp_r0(double r, double r0, double e_p) const {
    const double e = (r - r0) / r0;
    return std::min(std::max(e_p, e - eps_p), e + eps_p);
  }
  static double r_eq(double r0, double e_p) { return (1.0 + e_p) * r0; }

  // Lengths outside which update() may move e_p, widened by a relative
  // margin so that a screen with them never misses a bond update() would
  // move (round-off of the two forms differs by a few ulps).
  double upper(double r0, double e_p) const {
    const double hi = cap == PlasticCap::r0 ? r0 + (e_p + eps_p) * r0 : r_eq(r0, e_p) * (1.0 + eps_p);
    return hi - screen_margin * r0;
  }
  double lower(double r0, double e_p) const {
    const double lo = cap == PlasticCap::r0 ? r0 + (e_p - eps_p) * r0 : r_eq(r0, e_p) * (1.0 - eps_p);
    return lo + screen_margin * r0;
  }
  static constexpr double screen_margin = 1e-12;
};

template <PlasticCap Cap>
struct BondHarmonicPlastic {
  static constexpr PlasticRule rule = Cap == PlasticCap::r0 ? PlasticRule::clamp : PlasticRule::screened;
  static bool chosen(const Effects& fx, const Model& m) { return fx.plasticity && m.cap == Cap; }
  BondHarmonic spring;
  BondPlastic plastic;
  explicit BondHarmonicPlastic(const Model& m) : spring{m.k}, plastic{m.eps_p, Cap} {}
  double clamp(double r, double r0, double e_p) const { return plastic.clamp_r0(r, r0, e_p); }
  std::int64_t screen(double r, double r0, double e_p) const {
    return (r > plastic.upper(r0, e_p)) | (r < plastic.lower(r0, e_p));
  }
  bool update(double r, double r0, double& e_p) const { return plastic.update(r, r0, e_p); }
  static double r_eq(double r0, double e_p) { return BondPlastic::r_eq(r0, e_p); }
  double force(double r, double r_eq) const { return spring.force(r, r_eq); }
  double energy(double r, double r_eq) const { return spring.energy(r, r_eq); }
};

}  // namespace gp
