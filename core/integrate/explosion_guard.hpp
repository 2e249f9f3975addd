#pragma once
// Detects a run that is blowing up, within a few steps of the start of the
// trouble: a timestep beyond velocity Verlet's stability, a strain rate that
// rams particles into overlaps faster than the contacts can push back, or
// overlapping particles in the input. Campaign jobs and `grainpress md` call
// it after every step, before anything of that step is written.
//
// The test is one pass over the velocities: the run is judged unstable when
// some particle moved more than `max_step` (default d/10) in one step,
// |v| dt > max_step, or when a velocity is NaN or infinite. After a step of
// Integrator::step the pass is that step's second half kick, which keeps
// the largest |v|^2 and whether one was not finite (Integrator::end_speed). A sound run stays
// far below: compaction moves particles by ~1e-3 d per step, and contact
// forces are only resolved while a step is a small fraction of d. An unstable
// Verlet mode grows by a factor of about (omega dt)^2 + c dt - 2 per step far
// beyond the limit (x70 at dt = 2 on a bonded lattice; x1.5 at 1.2 times the
// limit), so from thermal noise it crosses d/10 within a few steps (a few
// tens just beyond the limit). A velocity is non-finite one step after a force is, and a
// position one step after its velocity, so a velocity check every step also
// keeps NaN out of every output.
//
// The likely cause is named from the stability limit of the bond network,
// estimated once when the guard is made. Velocity Verlet with the pair
// damping on half-step velocities maps a mode of frequency omega and damping
// rate c (x'' = -omega^2 x - c x') by a matrix whose eigenvalues stay in the
// unit circle iff (omega dt)^2 + 2 c dt < 4. Springs k and dampers Gamma on
// the same bonds share their modes: omega^2 = k mu / m, c = Gamma mu / m,
// with mu an eigenvalue of N = sum over bonds of (e_i - e_j)(e_i - e_j)^T
// (x) n n^T. So the bonds are stable for dt < dt_limit, the root of
// mu_max (k dt^2 + 2 Gamma dt) = 4 m (mu_max from power iteration; 0.155
// tau for the paper's parameters on an 18-bond simple cubic lattice, where
// mu_max = 12; 0.18 tau for the amorphous solid and packings of grains, so
// the paper's 0.1 is 0.55 of the limit). A dt beyond that limit is named as
// the cause; below it the contacts are (their stiffness k + 3 k_cubic
// (d - r)^2 grows without bound as particles overlap): the compaction when
// the box is compacting (the rate, or how far it went: the strain at which
// overlaps get too stiff hardly depends on the rate), and overlaps in the
// input when it is not. The message gives the deepest overlap and its
// stiffness.
//
// Cost: after Integrator::step the check reads the kick's record instead
// of a pass of its own; the constructor makes 60 passes over the bond rows,
// once per run (measured: docs/performance.md).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace gp {

struct System;
struct Integrator;

struct ExplosionGuardOptions {
  double max_step = 0.1;      // largest displacement per step allowed, units of model.d
  int power_iterations = 60;  // for mu_max (the estimate is from below; 60 gets within a few %)
};

// What the guard found when a run went unstable.
struct Instability {
  std::int64_t step = 0;           // System::step of the state judged unstable
  std::int64_t particle_id = 0;    // global id of the fastest particle
  double displacement = 0.0;       // |v| dt of that particle, units of d (NaN or inf if not finite)
  bool non_finite = false;         // a velocity was NaN or infinite
  double dt = 0.0;                 // timestep, tau
  double dt_limit = 0.0;           // stability limit of the bond network, tau (inf without bonds)
  double rate = 0.0;               // compaction rate at that time, 1/tau
  double max_overlap = 0.0;        // deepest overlap d - r of unbonded particles, d (0 without contacts)
  double contact_stiffness = 0.0;  // that contact's stiffness k + 3 k_cubic (d - r)^2, k
  // "timestep too large", "strain rate too fast or compaction too far" or "overlapping particles"
  std::string cause;
  std::string message() const;  // for a user: what happened, where, the likely cause, what to change
};

class InstabilityError : public std::runtime_error {
 public:
  explicit InstabilityError(Instability i) : std::runtime_error(i.message()), info_(std::move(i)) {}
  const Instability& info() const { return info_; }

 private:
  Instability info_;
};

class ExplosionGuard {
 public:
  // Estimates the bond network's stability limit from `s` (its positions,
  // bonds, model.k, model.gamma, model.mass and effects).
  explicit ExplosionGuard(const System& s, ExplosionGuardOptions o = {});

  // Checks the state after a step of `integ`: true when the run is sound;
  // otherwise false, with the diagnosis in `*found` if given.
  bool check(const System& s, const Integrator& integ, Instability* found = nullptr) const;
  // The same, throwing InstabilityError when the run is unstable.
  void require_stable(const System& s, const Integrator& integ) const;
  // The judgement of check() from the largest |v|^2 after a step and
  // whether a velocity was not finite (Integrator::EndSpeed), at timestep dt.
  bool sound(double v2_max, bool non_finite, double dt) const;
  // The largest |v|^2 that judgement allows at timestep dt, (max_step d / dt)^2.
  double v2_limit(double dt) const;

  double mu_max() const { return mu_max_; }      // largest eigenvalue of N (0 without bonds)
  double dt_limit() const { return dt_limit_; }  // tau
  const ExplosionGuardOptions& options() const { return opt_; }

 private:
  ExplosionGuardOptions opt_;
  double mu_max_ = 0.0;
  double dt_limit_ = 0.0;
  double d_ = 1.0;
};

}  // namespace gp
