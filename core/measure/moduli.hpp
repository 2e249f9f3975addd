#pragma once
// Moduli of a confined packing (paper Sec. 3.1 and Clemmer et al. 2024): from
// a given state, apply a small additional deformation, follow the stress
// during it, and fit the stress change against the strain by least squares.
//   K_P = -dP/d(ln V): isotropic compaction, positive under compression
//         (LAMMPS's pressure is positive in compression).
//   G_P = d(sigma_xy)/d(gamma): shear of the xy tilt, gamma = xy/ly the
//         engineering shear strain, sigma_xy = -p_xy the Cauchy shear stress.
//   nu_P = (3 K_P - 2 G_P)/(6 K_P + 2 G_P).
// Units: K_P, G_P in k/d; strains dimensionless.
//
// Strain sizes. The paper says "compacting 0.06% strain for K_P": we read it
// as a volumetric true strain |ln(V/V0)| = 6e-4 (per-edge 2e-4), the same
// strain measure as the paper's pressure-strain curves (Fig. 10, "true
// (logarithmic) volumetric strain") and the variable K_P is the slope against;
// the shear is gamma = 4e-4.
//
// Protocol. The deformation is continuous, at a constant rate, through the
// integrator's Deformation (the same box updater, affine remap and clock as
// compaction itself), not step-wise apply_strain + relax: a sudden strain
// step launches elastic waves that must be damped out before each sample
// (the relaxation time grows with the system size and is not known in
// advance), and can push the most strained bonds transiently past eps_p so
// that the measurement itself yields bonds; a slow ramp keeps the packing
// near mechanical equilibrium at every step and gives many samples for the
// regression for free. Slow enough means rate x (sound crossing time L/c)
// much smaller than the strain: the fit then sees the quasi-static slope.
//
// The state passed in is copied, never modified. Both deformations start
// from the same (optionally relaxed) copy.
#include <cstdint>

namespace gp {

struct System;
class Backend;

struct ModuliOptions {
  double bulk_strain = 6e-4;   // volumetric true strain |ln(V/V0)| of the compaction for K_P
  double shear_strain = 4e-4;  // engineering shear gamma of the xy tilt for G_P
  // Rate of the fitted strain variable, 1/tau: volumetric for compaction
  // (per-edge rate = rate/3), d(gamma)/dt for shear. Ignored when steps > 0.
  double rate = 1e-5;
  std::int64_t steps = 0;        // > 0: each deformation takes exactly this many steps
  double dt = 0.1;               // timestep, tau
  std::int64_t relax_steps = 0;  // steps without deformation before measuring
  std::int64_t samples = 50;     // stress samples per deformation (>= 3), evenly in strain, plus the start
  bool bulk = true;              // measure K_P
  bool shear = true;             // measure G_P
  // Fit the stress minus that of an undeformed copy run alongside (twice the
  // cost): removes the relaxation of a state that is not quite at rest.
  bool subtract_control = true;
  // Who steps the copies and computes their forces (core/backend): null,
  // the CPU layer; a DomainBackend spreads them over MPI ranks (every rank
  // calls with the same state and gets the same result).
  const Backend* backend = nullptr;
};

// A least-squares line y = intercept + slope x with the standard error of the
// slope from the residuals (assumes independent errors; samples along one
// trajectory are correlated, so treat it as a lower bound on the true error).
struct LinearFit {
  double slope = 0.0, slope_err = 0.0, intercept = 0.0;
  std::int64_t points = 0;
};
LinearFit least_squares(const double* x, const double* y, std::size_t n);

struct ModuliResult {
  double K_P = 0.0, K_P_err = 0.0;               // k/d
  double G_P = 0.0, G_P_err = 0.0;               // k/d
  double nu_P = 0.0, nu_P_err = 0.0;             // errors of K_P and G_P propagated as independent
  double P0 = 0.0;                               // pressure of the (relaxed) state before deforming, k/d
  double sigma_xy0 = 0.0;                        // shear stress before shearing, k/d
  std::int64_t steps_bulk = 0, steps_shear = 0;  // steps each deformation took
  std::uint64_t yielded_bonds = 0;               // bonds that became plastically active during the measurement
};

// Throws std::invalid_argument for bad options.
ModuliResult measure_moduli(const System& s, const ModuliOptions& o = {});

// nu_P from K_P and G_P, and its error propagated from independent errors.
double poisson_ratio(double K, double G);
double poisson_ratio_err(double K, double K_err, double G, double G_err);

}  // namespace gp
