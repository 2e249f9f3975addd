#pragma once
// FIRE, the fast inertial relaxation engine (Bitzek, Koskinen, Gaehler,
// Moseler, Gumbsch, PRL 97, 170201 (2006)): velocity Verlet dynamics whose
// velocity is turned towards the force, sped up while the power F.v stays
// positive and stopped dead when it turns negative. The builders use it to
// quench packings: it reaches the same mechanical equilibrium (the energy
// minimum nearest the start) as damped dynamics, in far fewer steps.
//
// It runs whatever effects the system names (contacts, walls, bonds) through
// compute_forces; drag should be off (a minimiser needs no friction). On
// return the velocities are zero and forces are those of the final state.
#include <cstdint>

namespace gp {

struct System;

struct FireOptions {
  // Bitzek et al. 2006's parameters.
  int n_min = 5;             // steps with F.v > 0 before dt may grow
  double f_inc = 1.1;        // dt growth factor
  double f_dec = 0.5;        // dt cut when F.v <= 0
  double alpha_start = 0.1;  // initial velocity mixing
  double f_alpha = 0.99;     // mixing decay
  // Timesteps, units of tau. The paper says dt_max ~ 10 dt_MD; 10 x 0.1 tau is
  // beyond velocity Verlet's stability for a jammed harmonic packing (highest
  // frequency ~ sqrt(2 Z k/m) ~ 4/tau at Z ~ 6-8), so the default stops at
  // 0.5 tau, still 5 x the MD step.
  double dt_start = 0.1;
  double dt_max = 0.5;
  double max_move = 0.1;  // no particle moves more than this per step, units of d (LAMMPS's dmax)
  double f_tol = 1e-10;   // converged when every |f_i| < f_tol, units of k d
  std::int64_t max_steps = 2'000'000;
};

struct FireResult {
  std::int64_t steps = 0;
  double max_force = 0.0;  // largest |f_i| at the end, units of k d
  bool converged = false;
};

// Minimises in place; throws std::runtime_error if max_steps pass without
// convergence (the message says how far it got).
FireResult fire_minimise(System& s, const FireOptions& o = {});

// Largest |f_i| of the current forces.
double max_force(const System& s);

// Builds/refreshes the contact list if it may be incomplete (contacts at
// range model.d), as the integrator does.
void refresh_contacts(System& s);

}  // namespace gp
