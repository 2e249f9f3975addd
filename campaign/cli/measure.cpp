// grainpress measure phi|moduli|strains --data FILE.data [--json] ...
// Measurements of one LAMMPS data file, printed with their errors; with
// --json one JSON object on stdout instead. A grain is the set of particles
// with the same molecule id (0: no grain).
//   phi      packing fraction by Monte Carlo (random or Sobol points)
//   moduli   K_P, G_P, nu_P from small extra deformations of a copy
//   strains  bond-strain statistics of e = (r - r0)/r0 and histograms
// A data file written by grainpress (build, export) records each bond's r0
// and e_p (core/io/lammps_data.hpp); one without that record (LAMMPS's
// write_data, a hand-written file) reads with r0 = each bond's length in the
// file and e_p = 0. `strains` takes r0 from the file's record, or from
// --reference (the scene as built, matched by atom ids: r0 = the bond
// lengths there) when given; with neither every strain is 0 by
// construction (said on stderr).
// Under mpirun: `moduli` steps its copies decomposed over the ranks
// (domain/decomposition.hpp), with the numbers of one process to the bit;
// `phi` is counted by every rank over its share of the points (each reads
// the whole file; rank 0 adds the integer counts: one process's phi);
// `strains` is computed by rank 0 alone over the whole system. Rank 0 prints. An error on one rank stops every rank
// (MPI_Abort) with its message; a grid too fine for the scene is refused
// by every rank alike (exit 2).
// Every numeric option is checked (options.hpp: exit 2 for a bad one), and a
// result that is not finite (a broken state: overlapping particles, a bond
// of zero length) fails with the quantity named and exit 2; nothing is
// printed then.
#include "campaign/cli/measure.hpp"

#include <mpi.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "campaign/cli/json_number.hpp"
#include "campaign/cli/mpi_world.hpp"
#include "campaign/cli/options.hpp"
#include "core/backend/backend.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/io/lammps_data.hpp"
#include "core/measure/bond_strain.hpp"
#include "core/measure/excess_strain.hpp"
#include "core/measure/moduli.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/measure/thermo.hpp"
#include "core/system/system.hpp"
#include "domain/decomposition.hpp"

namespace gp::cli {

namespace {

struct MeasureCommon {
  std::string data;
  bool json = false;
  int threads = 0;
};

struct PhiCmd {
  MeasureCommon c;
  std::size_t points = 10'000'000;
  std::string sampler = "random";
  std::uint64_t seed = 1;
};

struct ModuliCmd {
  MeasureCommon c;
  double eps_p = 1.0;
  ModuliOptions m;
};

struct StrainsCmd {
  MeasureCommon c;
  std::string reference;
  double eps_p = 1.0;
  StrainHistogramOptions h;
};

// A number for JSON: the shortest round-trip form, null if not finite.
std::string num(double x) { return json_number(x); }

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", ch);
      out += buf;
    } else out += ch;
  }
  return out + "\"";
}

std::string histogram_json(const StrainHistogram& h) {
  std::string s = "{\"edges\": [";
  for (std::size_t k = 0; k < h.edges.size(); ++k) s += (k ? ", " : "") + num(h.edges[k]);
  s += "], \"counts\": [";
  for (std::size_t k = 0; k < h.counts.size(); ++k) s += (k ? ", " : "") + std::to_string(h.counts[k]);
  s += "], \"underflow\": " + std::to_string(h.underflow) + ", \"overflow\": " + std::to_string(h.overflow) + "}";
  return s;
}

void print_histogram(const char* what, const StrainHistogram& h) {
  std::printf("\n%s (%llu below %.6g, %llu at or above %.6g)\n%14s %14s %12s\n", what,
              static_cast<unsigned long long>(h.underflow), h.edges.front(),
              static_cast<unsigned long long>(h.overflow), h.edges.back(), "from", "to", "count");
  for (std::size_t k = 0; k < h.bins(); ++k)
    std::printf("%14.6g %14.6g %12llu\n", h.edges[k], h.edges[k + 1], static_cast<unsigned long long>(h.counts[k]));
}

System load(const MeasureCommon& c, DataFileInfo* info = nullptr) {
  if (c.threads > 0) omp_set_num_threads(c.threads);
  System s = read_lammps_data(c.data, info);
  return s;
}

int run_phi(const PhiCmd& o, const World& w) {
  const System s = load(o.c);
  PhiOptions p;
  p.points = o.points;
  p.sampler = o.sampler == "sobol" ? PhiOptions::Sampler::sobol : PhiOptions::Sampler::random;
  p.seed = o.seed;
  // under mpirun each rank counts its share of the points and rank 0 adds
  // the counts (integers): one process's phi, the points' work split
  PhiCounts counts = count_phi(s, p, w.rank, w.size);
  if (w.size > 1) {
    const int n = int(counts.hits.size());
    MPI_Reduce(w.rank == 0 ? MPI_IN_PLACE : counts.hits.data(), counts.hits.data(), n, MPI_UINT64_T, MPI_SUM, 0,
               MPI_COMM_WORLD);
  }
  if (w.rank != 0) return 0;
  const PhiResult r = phi_from_counts(counts, p);
  require_finite("phi", r.phi, broken_state_cause());
  require_finite("the error of phi", r.phi_err, broken_state_cause());
  if (o.c.json) {
    std::printf(
        "{\"file\": %s, \"phi\": %s, \"phi_err\": %s, \"points\": %zu, \"sampler\": %s, \"seed\": %llu, "
        "\"hulls\": %zu}\n",
        quoted(o.c.data).c_str(), num(r.phi).c_str(), num(r.phi_err).c_str(), r.points, quoted(o.sampler).c_str(),
        static_cast<unsigned long long>(o.seed), r.hulls);
  } else {
    std::printf("%s: phi = %.6f +- %.6f (%zu %s points, seed %llu, %zu grain hulls)\n", o.c.data.c_str(), r.phi,
                r.phi_err, r.points, o.sampler.c_str(), static_cast<unsigned long long>(o.seed), r.hulls);
  }
  if (r.flat_grains > 0)
    std::fprintf(stderr,
                 "grainpress measure phi: %zu grains have fewer than 4 non-coplanar particles (no hull volume)\n",
                 r.flat_grains);
  return 0;
}

int run_moduli(const ModuliCmd& o, const World& w) {
  System s = load(o.c);
  s.effects = Effects::paper();
  s.model.eps_p = o.eps_p;
  s.check();
  s.sort_spatially();
  // decomposed over the ranks under mpirun, as md is
  std::unique_ptr<DomainBackend> domain;
  ModuliOptions mo = o.m;
  if (w.size > 1) {
    domain = std::make_unique<DomainBackend>(MPI_COMM_WORLD);
    const ProcessorGrid g = domain->grid_for(s);  // refused here, before the measurement
    if (w.rank == 0)
      std::fprintf(stderr, "grainpress measure moduli: %d ranks, grid %s, communication distance %g d\n", w.size,
                   g.text().c_str(), communication_distance(s));
    mo.backend = domain.get();
  }
  {
    // a broken state fails now, not after both deformations (a copy: the measurement's bits stay its own)
    System first = s;
    Integrator setup;
    setup.dt = o.m.dt;
    setup.backend = mo.backend;
    setup.setup(first);  // builds the contact list
    const Backend& be = domain ? static_cast<const Backend&>(*domain) : cpu_backend();
    const Thermo th = measure_thermo(first, be.forces(first, true));
    require_finite("the pressure of the state before the moduli are measured", th.pressure, broken_state_cause());
  }
  const ModuliResult r = measure_moduli(s, mo);
  if (w.rank != 0) return 0;  // every rank has the same result; rank 0 prints it
  const std::string cause = std::string(broken_state_cause()) + ", or a deformation too fast for the timestep";
  require_finite("P0", r.P0, cause);
  require_finite("K_P", r.K_P, cause);
  require_finite("the error of K_P", r.K_P_err, cause);
  require_finite("G_P", r.G_P, cause);
  require_finite("the error of G_P", r.G_P_err, cause);
  require_finite("nu_P", r.nu_P, cause);
  require_finite("the error of nu_P", r.nu_P_err, cause);
  if (o.c.json) {
    std::printf(
        "{\"file\": %s, \"eps_p\": %s, \"K_P\": %s, \"K_P_err\": %s, \"G_P\": %s, \"G_P_err\": %s, "
        "\"nu_P\": %s, \"nu_P_err\": %s, \"P0\": %s, \"bulk_strain\": %s, \"shear_strain\": %s, "
        "\"steps_bulk\": %lld, \"steps_shear\": %lld, \"yielded_bonds\": %llu}\n",
        quoted(o.c.data).c_str(), num(o.eps_p).c_str(), num(r.K_P).c_str(), num(r.K_P_err).c_str(), num(r.G_P).c_str(),
        num(r.G_P_err).c_str(), num(r.nu_P).c_str(), num(r.nu_P_err).c_str(), num(r.P0).c_str(),
        num(o.m.bulk_strain).c_str(), num(o.m.shear_strain).c_str(), static_cast<long long>(r.steps_bulk),
        static_cast<long long>(r.steps_shear), static_cast<unsigned long long>(r.yielded_bonds));
  } else {
    std::printf("%s (eps_p = %g, P = %.6g k/d):\n", o.c.data.c_str(), o.eps_p, r.P0);
    std::printf("  K_P  = %.6g +- %.2g k/d   (volumetric strain %g in %lld steps)\n", r.K_P, r.K_P_err, o.m.bulk_strain,
                static_cast<long long>(r.steps_bulk));
    std::printf("  G_P  = %.6g +- %.2g k/d   (xy shear %g in %lld steps)\n", r.G_P, r.G_P_err, o.m.shear_strain,
                static_cast<long long>(r.steps_shear));
    std::printf("  nu_P = %.6g +- %.2g\n", r.nu_P, r.nu_P_err);
    if (r.yielded_bonds > 0)
      std::printf("  (%llu bonds yielded during the measurement)\n", static_cast<unsigned long long>(r.yielded_bonds));
  }
  return 0;
}

// Replaces each bond's r0 by its length in the reference file (same atom ids).
void take_r0_from(System& s, const std::string& path) {
  const System ref = read_lammps_data(path);
  std::unordered_map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < ref.size(); ++i) index.emplace(ref.particles.id[i], i);
  std::vector<BondPair> pairs = s.bonds.pairs();
  for (BondPair& b : pairs) {
    const std::int64_t ii = s.particles.id[b.i], jj = s.particles.id[b.j];
    const auto fi = index.find(ii), fj = index.find(jj);
    if (fi == index.end() || fj == index.end() || ref.bonds.empty() || !ref.bonds.bonded(fi->second, fj->second))
      throw std::runtime_error(path + ": no bond between atoms " + std::to_string(ii) + " and " + std::to_string(jj) +
                               ", which are bonded in the measured file");
    b.r0 = norm(ref.box.minimum_image(ref.particles.x[fj->second] - ref.particles.x[fi->second]));
  }
  s.bonds = Bonds::from_pairs(s.size(), pairs);
}

int run_strains(const StrainsCmd& o, const World& w) {
  if (w.rank != 0) return 0;  // rank 0 alone: over the whole system
  DataFileInfo info;
  System s = load(o.c, &info);
  if (!o.reference.empty()) take_r0_from(s, o.reference);
  else if (!info.bond_history)
    std::fprintf(
        stderr,
        "grainpress measure strains: no --reference and no recorded r0 in %s: r0 is each bond's length there, so "
        "every strain is 0\n",
        o.c.data.c_str());
  s.model.eps_p = o.eps_p;
  const BondStrainStats st = bond_strain_stats(s, o.h);
  // per-particle excess strain above eps_p (the paper's Fig. 2 colouring)
  const std::vector<double> excess = per_particle_excess_strain(s);
  double ex_mean = 0, ex_max = 0;
  for (double e : excess) {
    ex_mean += e;
    ex_max = std::max(ex_max, e);
  }
  if (!excess.empty()) ex_mean /= double(excess.size());
  for (const auto& [name, x] :
       {std::pair{"the mean bond strain", st.mean}, std::pair{"the mean |bond strain|", st.mean_abs},
        std::pair{"the rms bond strain", st.rms}, std::pair{"the largest |bond strain|", st.max},
        std::pair{"frac_plastic", st.frac_plastic}, std::pair{"the mean excess strain", ex_mean},
        std::pair{"the largest excess strain", ex_max}})
    require_finite(name, x,
                   "a bond of zero length (two bonded particles at the same place in --reference?) or a broken state");
  if (o.c.json) {
    std::printf(
        "{\"file\": %s, \"bonds\": %llu, \"compression_bonds\": %llu, \"tension_bonds\": %llu, "
        "\"frac_plastic\": %s, \"mean\": %s, \"mean_abs\": %s, \"rms\": %s, \"max\": %s, \"eps_p\": %s, "
        "\"excess_mean\": %s, \"excess_max\": %s, \"compression\": %s, \"tension\": %s, \"linear\": %s}\n",
        quoted(o.c.data).c_str(), static_cast<unsigned long long>(st.bonds),
        static_cast<unsigned long long>(st.compression_bonds), static_cast<unsigned long long>(st.tension_bonds),
        num(st.frac_plastic).c_str(), num(st.mean).c_str(), num(st.mean_abs).c_str(), num(st.rms).c_str(),
        num(st.max).c_str(), num(o.eps_p).c_str(), num(ex_mean).c_str(), num(ex_max).c_str(),
        histogram_json(st.compression).c_str(), histogram_json(st.tension).c_str(), histogram_json(st.linear).c_str());
  } else {
    std::printf("%s: %llu bonds (%llu in compression, %llu in tension), bond strain e = (r - r0)/r0\n",
                o.c.data.c_str(), static_cast<unsigned long long>(st.bonds),
                static_cast<unsigned long long>(st.compression_bonds),
                static_cast<unsigned long long>(st.tension_bonds));
    std::printf("  mean %.6g  mean |e| %.6g  rms %.6g  max |e| %.6g  frac_plastic %.6g\n", st.mean, st.mean_abs, st.rms,
                st.max, st.frac_plastic);
    std::printf("  excess strain above eps_p = %g per particle: mean %.6g  max %.6g\n", o.eps_p, ex_mean, ex_max);
    print_histogram("compression, |e| (log-spaced)", st.compression);
    print_histogram("tension, e (log-spaced)", st.tension);
    print_histogram("e (linear)", st.linear);
  }
  return 0;
}

void add_common(CLI::App* sub, MeasureCommon& c) {
  sub->add_option("--data", c.data, "LAMMPS data file (atom_style bond, molecular or bpm/sphere)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_flag("--json", c.json, "one JSON object on stdout instead of text");
  sub->add_option("--threads", c.threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)")
      ->check(count(0, max_threads));
}

// Runs a measurement (under mpirun on every rank), turning exceptions into
// a message naming the file and a non-zero exit. An error every rank meets
// alike (DomainError) is printed once; any other may be one rank's: it
// stops all of them (MPI_Abort), never leaving the others waiting.
template <class F>
void guarded(const char* name, const std::string& file, F&& f) {
  const World w = World::start();
  int rc = 0;
  try {
    rc = f(w);
  } catch (const DomainError& e) {
    if (w.rank == 0) std::fprintf(stderr, "grainpress measure %s: %s: %s\n", name, file.c_str(), e.what());
    rc = 2;
  } catch (const std::exception& e) {
    const std::string what = e.what();
    const std::string rank =
        w.size > 1 ? " (rank " + std::to_string(w.rank) + " of " + std::to_string(w.size) + ")" : "";
    if (what.find(file) != std::string::npos)
      std::fprintf(stderr, "grainpress measure %s%s: %s\n", name, rank.c_str(), e.what());
    else std::fprintf(stderr, "grainpress measure %s%s: %s: %s\n", name, rank.c_str(), file.c_str(), e.what());
    rc = 2;
    if (w.size > 1) {
      std::fflush(stderr);
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
  }
  w.finish();
  if (rc != 0) throw CLI::RuntimeError(rc);
}

}  // namespace

void setup_measure(CLI::App& app) {
  CLI::App* measure = app.add_subcommand("measure", "Measure phi, moduli or bond strains of a LAMMPS data file");
  measure->require_subcommand(1);

  auto phi = std::make_shared<PhiCmd>();
  CLI::App* p = measure->add_subcommand("phi", "Packing fraction phi by Monte Carlo, with its standard error");
  add_common(p, phi->c);
  p->add_option("--points", phi->points, "number of sample points (paper: 1e7)")->check(count(1, max_points));
  p->add_option("--sampler", phi->sampler, "random points or a randomised Sobol sequence")
      ->check(CLI::IsMember({"random", "sobol"}));
  p->add_option("--seed", phi->seed, "seed of the point set")->check(count(0, max_seed));
  p->callback([phi]() { guarded("phi", phi->c.data, [&](const World& w) { return run_phi(*phi, w); }); });

  auto mod = std::make_shared<ModuliCmd>();
  CLI::App* m = measure->add_subcommand("moduli", "K_P, G_P and nu_P of a confined packing (least-squares fits)");
  add_common(m, mod->c);
  m->add_option("--eps-p", mod->eps_p, "plastic yield strain eps_p (1: elastic)")->check(finite_positive());
  m->add_option("--bulk-strain", mod->m.bulk_strain, "volumetric true strain of the compaction for K_P (paper: 6e-4)")
      ->check(finite_positive());
  m->add_option("--shear-strain", mod->m.shear_strain, "xy shear strain gamma for G_P (paper: 4e-4)")
      ->check(finite_positive());
  m->add_option("--rate", mod->m.rate, "strain rate of each deformation, 1/tau (volumetric for K_P)")
      ->check(finite_positive());
  m->add_option("--steps", mod->m.steps, "steps per deformation, overriding --rate (default: from --rate)")
      ->check(count(1, max_steps));
  m->add_option("--dt", mod->m.dt, "timestep, tau")->check(finite_positive());
  m->add_option("--relax", mod->m.relax_steps, "steps without deformation first")->check(count(0, max_steps));
  m->add_option("--samples", mod->m.samples, "stress samples per deformation")->check(count(2, 1000000));
  m->callback([mod]() { guarded("moduli", mod->c.data, [&](const World& w) { return run_moduli(*mod, w); }); });

  auto str = std::make_shared<StrainsCmd>();
  CLI::App* s = measure->add_subcommand("strains", "Bond-strain statistics and histograms of e = (r - r0)/r0");
  add_common(s, str->c);
  s->add_option("--reference", str->reference, "data file of the scene as built: r0 = bond lengths there")
      ->check(CLI::ExistingFile);
  s->add_option("--eps-p", str->eps_p, "eps_p for the per-particle excess strain")->check(finite_positive());
  s->add_option("--log-bins", str->h.log_bins, "log-spaced bins in |e|")->check(count(1, 1000000));
  s->add_option("--log-min", str->h.log_min, "lowest edge of the log bins")->check(finite_positive());
  s->add_option("--log-max", str->h.log_max, "highest edge of the log bins")->check(finite_positive());
  s->add_option("--linear-bins", str->h.linear_bins, "linear bins in e")->check(count(1, 1000000));
  s->add_option("--linear-min", str->h.linear_min, "lowest edge of the linear bins")->check(finite_number());
  s->add_option("--linear-max", str->h.linear_max, "highest edge of the linear bins")->check(finite_number());
  s->callback([str]() { guarded("strains", str->c.data, [&](const World& w) { return run_strains(*str, w); }); });
}

}  // namespace gp::cli
