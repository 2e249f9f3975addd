#include "core/integrate/explosion_guard.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "core/forces/exact_sum.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace {

std::string format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

}  // namespace

std::string Instability::message() const {
  std::string m = "unstable at step " + std::to_string(step) + ": ";
  if (non_finite) m += "particle " + std::to_string(particle_id) + " has a non-finite velocity";
  else
    m += "particle " + std::to_string(particle_id) + " moved " + format("%.3g", displacement) +
         " d in one step (a sound run moves far less than 0.1 d)";
  m += "; likely cause: " + cause;
  if (cause == "timestep too large") {
    m += " (dt = " + format("%g", dt) +
         " tau; velocity Verlet with the pair damping is stable on this bond network "
         "only below about " +
         format("%.3g", dt_limit) + " tau; the paper uses 0.1)";
  } else if (cause == "strain rate too fast or compaction too far") {
    m += " (the compaction at " + format("%g", rate) + " per tau has pushed unbonded particles " +
         format("%.3g", max_overlap) + " d into each other, where the cubic term makes a contact " +
         format("%.3g", contact_stiffness) + " k stiff, too stiff for dt = " + format("%g", dt) +
         " tau; lower the rate, stop the compaction earlier or lower the timestep)";
  } else {
    m += " (the box is not compacting: unbonded particles overlap by " + format("%.3g", max_overlap) +
         " d, a contact " + format("%.3g", contact_stiffness) + " k stiff, too stiff for dt = " + format("%g", dt) +
         " tau; check the input for particles too close or lower the timestep)";
  }
  return m;
}

ExplosionGuard::ExplosionGuard(const System& s, ExplosionGuardOptions o) : opt_(o), d_(s.model.d) {
  if (!(o.max_step > 0)) throw std::invalid_argument("explosion guard: max_step must be positive");
  dt_limit_ = std::numeric_limits<double>::infinity();
  if (!s.effects.bonds || s.bonds.empty() || s.size() == 0) return;
  // mu_max of N = sum_b (e_i - e_j)(e_i - e_j)^T (x) n n^T by power
  // iteration: (N u)_i = sum over i's row of n (n . (u_i - u_j)). The
  // Rayleigh quotient approaches mu_max from below.
  const std::size_t n = s.size();
  const Bonds& b = s.bonds;
  std::vector<Vec3> dir(b.partner.size());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = b.row_begin(i); k < b.row_end(i); ++k) {
      const Vec3 d = s.box.minimum_image(s.particles.x[b.partner[k]] - s.particles.x[i]);
      const double r = norm(d);
      dir[k] = r > 0 ? (1.0 / r) * d : Vec3{1, 0, 0};
    }
  std::vector<Vec3> u(n), w(n);
  std::uint64_t h = 0x9e3779b97f4a7c15ull;  // a fixed start: the estimate has the same bits every run
  auto next = [&h] {
    h ^= h << 13;
    h ^= h >> 7;
    h ^= h << 17;
    return double(h >> 11) * 0x1.0p-53 - 0.5;
  };
  for (Vec3& x : u) x = {next(), next(), next()};
  double mu = 0.0;
  for (int it = 0; it < std::max(1, o.power_iterations); ++it) {
    // exact sums per thread: the same estimate for any thread count,
    // memory order or split of the particles
    std::vector<ExactSum> sums(3 * std::size_t(omp_get_max_threads()));
#pragma omp parallel if (n >= parallel_min_particles)
    {
      ExactSum* c = sums.data() + 3 * std::size_t(omp_get_thread_num());
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        Vec3 acc{0, 0, 0};
        for (std::size_t k = b.row_begin(i); k < b.row_end(i); ++k) acc += dot(dir[k], u[i] - u[b.partner[k]]) * dir[k];
        w[i] = acc;
        c[0].add(norm2(u[i]));
        c[1].add(dot(u[i], acc));
        c[2].add(norm2(acc));
      }
    }
    for (std::size_t k = 3; k < sums.size(); ++k) sums[k % 3].merge(sums[k]);
    const double uu = sums[0].value(), uw = sums[1].value(), ww = sums[2].value();
    if (!(ww > 0)) break;
    mu = uw / uu;
    const double scale = 1.0 / std::sqrt(ww);
    for (std::size_t i = 0; i < n; ++i) u[i] = scale * w[i];
  }
  mu_max_ = mu;
  if (!(mu > 0)) return;
  // mu (k dt^2 + 2 Gamma dt) = 4 m  =>  dt = (-Gamma + sqrt(Gamma^2 + 4 k m / mu)) / k
  const double k = s.model.k, m = s.model.mass, g = s.effects.damping ? s.model.gamma : 0.0;
  dt_limit_ = (-g + std::sqrt(g * g + 4.0 * k * m / mu)) / k;
}

double ExplosionGuard::v2_limit(double dt) const {
  const double vlim = opt_.max_step * d_ / dt;
  return vlim * vlim;
}

bool ExplosionGuard::sound(double v2_max, bool non_finite, double dt) const {
  // |v| dt > max_step  <=>  |v|^2 > (max_step / dt)^2; written so that NaN fails
  return !non_finite && v2_max <= v2_limit(dt);
}

bool ExplosionGuard::check(const System& s, const Integrator& integ, Instability* found) const {
  const std::vector<Vec3>& v = s.particles.v;
  const std::size_t n = s.size();
  // |v| dt > max_step  <=>  |v|^2 > (max_step / dt)^2; written so that NaN fails
  const double vlim = opt_.max_step * d_ / integ.dt;
  const double vlim2 = vlim * vlim;
  int bad = 0;
  const Integrator::EndSpeed& e = integ.end_speed;
  if (e.system == &s && e.velocities == v.data() && e.step == s.step) {
    // measured by the step's last kick: some |v|^2 > vlim2 or non-finite,
    // the same judgement as the pass below
    bad = !sound(e.v2_max, e.non_finite, integ.dt);
  } else {
#pragma omp parallel for reduction(| : bad) schedule(static) if (n >= parallel_min_particles)
    for (std::size_t i = 0; i < n; ++i) bad |= !(norm2(v[i]) <= vlim2);
  }
  if (!bad) return true;
  if (found) {
    // the slow path: the worst particle, non-finite first
    Instability in;
    std::size_t worst = 0;
    double worst_v2 = -1.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v2 = norm2(v[i]);
      if (!std::isfinite(v2)) {
        worst = i;
        in.non_finite = true;
        break;
      }
      if (v2 > worst_v2) {
        worst_v2 = v2;
        worst = i;
      }
    }
    in.step = s.step;
    in.particle_id = s.particles.id[worst];
    in.displacement = std::sqrt(norm2(v[worst])) * integ.dt;
    in.dt = integ.dt;
    in.dt_limit = dt_limit_;
    in.rate = integ.deformation.compaction.rate_at(s.time - integ.deformation.t_reference);
    // the deepest overlap of unbonded particles (the contact list holds
    // every such pair closer than d) and the stiffness of that contact,
    // d/d(delta) of k delta + k_cubic delta^3
    if (s.effects.contacts && s.contacts.valid()) {
      double r2 = s.model.d * s.model.d;
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t k = s.contacts.offset[i]; k < s.contacts.offset[i + 1]; ++k) {
          const ContactEntry& e = s.contacts.entries[k];
          const Vec3 shift = s.box.h_times({double(e.ix), double(e.iy), double(e.iz)});
          const double q = norm2(s.particles.x[e.j] + shift - s.particles.x[i]);
          if (q < r2) r2 = q;  // NaN never wins
        }
      in.max_overlap = s.model.d - std::sqrt(r2);
      in.contact_stiffness =
          s.model.k_contact + (s.effects.contact_cubic ? 3.0 * s.model.k_cubic * in.max_overlap * in.max_overlap : 0.0);
    }
    // mu_max is estimated from below (dt_limit from above) and contacts only
    // lower the true limit: a dt within 10% of the estimate counts as beyond it
    if (integ.dt > 0.9 * dt_limit_) in.cause = "timestep too large";
    else if (in.rate != 0) in.cause = "strain rate too fast or compaction too far";
    else in.cause = "overlapping particles";
    *found = std::move(in);
  }
  return false;
}

void ExplosionGuard::require_stable(const System& s, const Integrator& integ) const {
  Instability in;
  if (!check(s, integ, &in)) throw InstabilityError(std::move(in));
}

}  // namespace gp
