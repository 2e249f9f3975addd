#include "core/measure/moduli.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/backend/backend.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/thermo.hpp"
#include "core/system/system.hpp"

namespace gp {

LinearFit least_squares(const double* x, const double* y, std::size_t n) {
  LinearFit f;
  f.points = std::int64_t(n);
  if (n < 2) throw std::invalid_argument("least_squares: need at least 2 points, got " + std::to_string(n));
  // centred sums: no cancellation between large means and small slopes
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= double(n);
  my /= double(n);
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0)) throw std::invalid_argument("least_squares: all x are equal");
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  if (n > 2) {
    double ss = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = y[i] - (f.intercept + f.slope * x[i]);
      ss += r * r;
    }
    f.slope_err = std::sqrt(ss / double(n - 2) / sxx);
  }
  return f;
}

double poisson_ratio(double K, double G) { return (3 * K - 2 * G) / (6 * K + 2 * G); }

double poisson_ratio_err(double K, double K_err, double G, double G_err) {
  // d nu/dK = 18 G/(6K + 2G)^2, d nu/dG = -18 K/(6K + 2G)^2
  const double q = (6 * K + 2 * G) * (6 * K + 2 * G);
  return 18.0 * std::sqrt(G * G * K_err * K_err + K * K * G_err * G_err) / q;
}

namespace {

struct Ramp {
  LinearFit fit;
  double y0 = 0.0;
  std::int64_t steps = 0;
  std::uint64_t yielded = 0;
};

// Stress of the current state from a tally of its force call: LAMMPS's
// pressure tensor (sum m v v + virial)/V, positive in compression.
Sym6 stress_of(const System& s, const ForceTally& t) {
  const Sym6 kin = kinetic_tensor(s);
  Sym6 p;
  const double V = s.box.volume();
  for (int k = 0; k < 6; ++k) p.v[k] = (kin.v[k] + t.virial.v[k]) / V;
  return p;
}

// Deforms a copy continuously by `strain` (volumetric true strain, or xy
// shear), sampling (strain, P) or (gamma, sigma_xy) evenly along the way.
Ramp ramp(System c, const ModuliOptions& o, bool shear, double strain) {
  const Backend& be = o.backend ? *o.backend : cpu_backend();
  Integrator integ;
  integ.dt = o.dt;
  integ.backend = o.backend;
  integ.setup(c);
  const std::int64_t steps = o.steps > 0 ? o.steps : std::max<std::int64_t>(1, std::llround(strain / (o.rate * o.dt)));
  // the rate that reaches exactly `strain` after `steps` steps
  const double rate = strain / (double(steps) * o.dt);
  Deformation& def = integ.deformation;
  def.reference = c.box;
  def.t_reference = c.time;
  if (shear) def.shear_rate_xy = rate;
  else def.compaction = StrainSchedule::constant(rate / 3.0);  // per-edge true strain rate

  // The fitted strain at time t, computed from the elapsed time as the box is.
  auto strain_at = [&](double t) { return shear ? rate * (t - def.t_reference) : 3.0 * def.strain_at(t); };
  // A step's force call sees the box from before that step's deformation (the
  // box changes at the end of the step), so its virial belongs to the strain
  // and volume of the start of the step: pairing it with the box after the
  // step would shift every sample but the first by one step of strain.
  auto stress_of_box = [&](const ForceTally& t, const Box& box) {
    const Sym6 kin = kinetic_tensor(c);
    const double V = box.volume();
    const double pxy = (kin.v[3] + t.virial.v[3]) / V;
    const double P = (kin.trace() + t.virial.trace()) / (3.0 * V);
    return shear ? -pxy : P;
  };
  // The control: the same state run alongside without deformation. A state
  // taken from a compaction is still relaxing; subtracting the control's
  // stress removes that drift, which at compaction rates faster than
  // quasi-static can exceed the stress the probe strain adds.
  System ctrl;
  Integrator integ_ctrl;
  integ_ctrl.dt = o.dt;
  integ_ctrl.backend = o.backend;
  if (o.subtract_control) ctrl = c;
  auto stress_of_ctrl = [&](const ForceTally& t) {
    const Sym6 kin = kinetic_tensor(ctrl);
    const double V = ctrl.box.volume();
    return shear ? -(kin.v[3] + t.virial.v[3]) / V : (kin.trace() + t.virial.trace()) / (3.0 * V);
  };
  const std::uint64_t act0 = c.bonds.count_activated();
  std::vector<double> x, y;
  x.push_back(strain_at(c.time));
  y.push_back(stress_of_box(be.forces(c, true), c.box));
  const double y_start = y.back();  // the state's own stress, before any subtraction
  if (o.subtract_control) y.back() -= stress_of_ctrl(be.forces(ctrl, true));
  const std::int64_t samples = std::min(o.samples, steps);
  // sample `next` at step ceil(next * steps / samples); the steps between
  // two samples as one stretch (one backend call: fused on the CPU, one
  // distribution over the ranks under decomposition), the same bits as
  // step by step
  std::int64_t done = 0;
  for (std::int64_t next = 1; next <= samples; ++next) {
    const std::int64_t at = (next * steps + samples - 1) / samples;
    if (at - 1 > done) {
      integ.run(c, at - 1 - done);
      if (o.subtract_control) integ_ctrl.run(ctrl, at - 1 - done);
    }
    const Box box_before = c.box;
    const double t_before = c.time;
    const ForceTally t = integ.step(c, true);
    ForceTally tc;
    if (o.subtract_control) tc = integ_ctrl.step(ctrl, true);
    x.push_back(strain_at(t_before));
    y.push_back(stress_of_box(t, box_before) - (o.subtract_control ? stress_of_ctrl(tc) : 0.0));
    done = at;
  }
  Ramp r;
  r.fit = least_squares(x.data(), y.data(), x.size());
  r.y0 = y_start;
  r.steps = steps;
  r.yielded = c.bonds.count_activated() - act0;
  return r;
}

}  // namespace

ModuliResult measure_moduli(const System& s, const ModuliOptions& o) {
  if (!(o.dt > 0)) throw std::invalid_argument("moduli: dt must be positive");
  if (o.steps <= 0 && !(o.rate > 0)) throw std::invalid_argument("moduli: rate must be positive (or give steps)");
  if (o.samples < 2) throw std::invalid_argument("moduli: need at least 2 samples per deformation");
  if (o.relax_steps < 0) throw std::invalid_argument("moduli: relax_steps must be non-negative");
  if (o.bulk && !(o.bulk_strain > 0)) throw std::invalid_argument("moduli: bulk_strain must be positive");
  if (o.shear && !(o.shear_strain > 0)) throw std::invalid_argument("moduli: shear_strain must be positive");

  // the state is copied once, relaxed if asked, and each deformation runs on
  // its own copy of that
  System base = s;
  Integrator relax;
  relax.dt = o.dt;
  relax.backend = o.backend;
  relax.setup(base);
  if (o.relax_steps > 0) relax.run(base, o.relax_steps);

  ModuliResult out;
  out.P0 = stress_of(base, (o.backend ? *o.backend : cpu_backend()).forces(base, true)).trace() / 3.0;
  if (o.bulk) {
    const Ramp r = ramp(base, o, false, o.bulk_strain);
    out.K_P = r.fit.slope;  // dP/d(-ln V)
    out.K_P_err = r.fit.slope_err;
    out.steps_bulk = r.steps;
    out.yielded_bonds += r.yielded;
  }
  if (o.shear) {
    const Ramp r = ramp(base, o, true, o.shear_strain);
    out.G_P = r.fit.slope;
    out.G_P_err = r.fit.slope_err;
    out.sigma_xy0 = r.y0;
    out.steps_shear = r.steps;
    out.yielded_bonds += r.yielded;
  }
  if (o.bulk && o.shear) {
    out.nu_P = poisson_ratio(out.K_P, out.G_P);
    out.nu_P_err = poisson_ratio_err(out.K_P, out.K_P_err, out.G_P, out.G_P_err);
  }
  return out;
}

}  // namespace gp
