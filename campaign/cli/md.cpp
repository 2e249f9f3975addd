// grainpress md --data FILE.data --steps N [--dt 0.1] [--eps-p X] [--rate R]
//               [--threads T] [--thermo M] [--thermo-exact] [--dump OUT.dump]
// Loads a LAMMPS data file (each bond with the r0 and e_p the file records,
// as `grainpress export` writes them, else stress-free at its length:
// core/io/lammps_data.hpp; the clock starts at step 0, time 0), runs N
// steps of the full model (bonds,
// plasticity, contacts with the cubic term, damping; --rate compacts
// isotropically at that per-edge true strain rate), prints a thermo table
// and writes the final state as a LAMMPS dump. Every step is checked by the
// explosion guard (core/integrate/explosion_guard.hpp): a run going unstable
// stops within a few steps with the likely cause on stderr and exit status 3,
// before a bad row is printed, and no dump is written (a dump file of an
// earlier run is left as it was); so does a state that is non-finite from
// the start (two particles at the same place), before its first row. Every
// numeric option is checked (options.hpp): a bad one exits 2.
//
// Under mpirun (or with --grid) the system is decomposed over the ranks
// (domain/decomposition.hpp): the same positions, velocities, forces and
// e_p as one process, and the same thermo rows to the bit (--thermo-exact
// prints them so); rank 0 prints and writes the dump. A grid too fine
// for the scene is refused before the first step (exit 2, naming the most
// ranks that fit); any other error on one rank stops every rank
// (MPI_Abort) with its message.
#include "campaign/cli/md.hpp"

#include <mpi.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "campaign/cli/mpi_world.hpp"
#include "campaign/cli/options.hpp"
#include "core/backend/backend.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/io/lammps_data.hpp"
#include "core/io/lammps_dump.hpp"
#include "core/measure/thermo.hpp"
#include "core/system/system.hpp"
#include "domain/decomposition.hpp"

namespace gp::cli {

namespace {

struct MdOptions {
  std::string data, dump;
  std::int64_t steps = 0;
  double dt = 0.1, eps_p = 1.0, rate = 0.0, skin = 0.3;
  int threads = 0;
  std::int64_t thermo = 0;
  bool thermo_exact = false;
  std::string cap = "r0";
  std::string grid;  // PxQxR, empty: chosen when decomposed
};

void print_header() {
  std::printf("%10s %12s %14s %14s %14s %14s %14s %14s %14s %14s %14s %14s %14s %9s %12s %12s\n", "step", "time",
              "volume", "pressure", "pxx", "pyy", "pzz", "pxy", "pxz", "pyz", "ke", "e_bond", "e_contact", "contacts",
              "frac_plastic", "max_strain");
}

// With `exact`, every double with 17 significant digits (%.17g: the bits
// round-trip), for comparing tables to the bit.
void print_row(const Thermo& t, bool exact) {
  if (exact) {
    std::printf("%10lld", static_cast<long long>(t.step));
    for (double x : {t.time, t.volume, t.pressure, t.stress.v[0], t.stress.v[1], t.stress.v[2], t.stress.v[3],
                     t.stress.v[4], t.stress.v[5], t.e_kinetic, t.e_bond, t.e_contact})
      std::printf(" %.17g", x);
    std::printf(" %llu %.17g %.17g\n", static_cast<unsigned long long>(t.contacts), t.frac_plastic, t.max_strain);
    std::fflush(stdout);
    return;
  }
  std::printf(
      "%10lld %12.6g %14.8g %14.7g %14.7g %14.7g %14.7g %14.7g %14.7g %14.7g %14.7g %14.7g %14.7g %9llu %12.6g "
      "%12.6g\n",
      static_cast<long long>(t.step), t.time, t.volume, t.pressure, t.stress.v[0], t.stress.v[1], t.stress.v[2],
      t.stress.v[3], t.stress.v[4], t.stress.v[5], t.e_kinetic, t.e_bond, t.e_contact,
      static_cast<unsigned long long>(t.contacts), t.frac_plastic, t.max_strain);
  std::fflush(stdout);
}

bool finite(const Thermo& t) {
  // every printed column
  for (double x : {t.time, t.volume, t.pressure, t.e_kinetic, t.e_bond, t.e_contact, t.frac_plastic, t.max_strain})
    if (!std::isfinite(x)) return false;
  for (double c : t.stress.v)
    if (!std::isfinite(c)) return false;
  return true;
}

int run_md(const MdOptions& o, const World& w) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  const bool root = w.rank == 0;
  System s = read_lammps_data(o.data);
  s.effects = Effects::paper();
  s.model.eps_p = o.eps_p;
  s.model.cap = o.cap == "r_eq" ? PlasticCap::r_eq : PlasticCap::r0;
  s.contacts.skin = o.skin;
  s.check();
  s.sort_spatially();

  Integrator integ;
  integ.dt = o.dt;
  // decomposed over the ranks when there are several or a grid is asked for
  std::unique_ptr<DomainBackend> domain;
  if (w.size > 1 || !o.grid.empty()) {
    if (!w.mpi) throw DomainError("--grid needs MPI: run under mpirun");
    std::optional<ProcessorGrid> grid;
    if (!o.grid.empty()) grid = parse_grid(o.grid);
    domain = std::make_unique<DomainBackend>(MPI_COMM_WORLD, grid);
    const ProcessorGrid g = domain->grid_for(s);  // refused here, before the run
    if (root)
      std::fprintf(stderr, "grainpress md: %d ranks, grid %s, communication distance %g d\n", w.size, g.text().c_str(),
                   communication_distance(s));
    integ.backend = domain.get();
  }
  const Backend& backend = domain ? static_cast<const Backend&>(*domain) : cpu_backend();
  if (o.rate != 0.0) {
    integ.deformation.reference = s.box;
    integ.deformation.t_reference = s.time;
    integ.deformation.compaction = StrainSchedule::constant(o.rate);
  }
  integ.setup(s);
  const ExplosionGuard guard(s);
  if (root) print_header();
  const std::int64_t every = o.thermo > 0 ? o.thermo : std::max<std::int64_t>(1, o.steps);
  // a row is judged before it is printed: the table holds finite rows only
  const auto print_if_finite = [&](const Thermo& th) {
    if (finite(th)) {
      if (root) print_row(th, o.thermo_exact);
      return true;
    }
    if (!root) return false;
    if (s.step == 0)
      std::fprintf(
          stderr,
          "grainpress md: the state read from %s is non-finite at step 0 (pressure %g, bond energy %g, contact "
          "energy %g): overlapping particles, e.g. two at the same place, or a bond of zero length?\n",
          o.data.c_str(), th.pressure, th.e_bond, th.e_contact);
    else
      std::fprintf(stderr,
                   "grainpress md: the state became non-finite at step %lld (timestep %g too large, or "
                   "overlapping particles in the data file?); no dump written\n",
                   static_cast<long long>(s.step), o.dt);
    return false;
  };
  if (!print_if_finite(measure_thermo(s, backend.forces(s, true)))) return 3;
  // stretches of steps up to each thermo row (Integrator::run: the guard
  // judges every step)
  for (std::int64_t k = 0; k < o.steps;) {
    const std::int64_t stretch = std::min(every - k % every, o.steps - k);
    k += stretch;
    const bool want = (k % every == 0) || k == o.steps;
    ForceTally t;
    try {
      t = integ.run(s, stretch, &guard, want);
    } catch (const InstabilityError& e) {
      // judged on the whole state, alike on every rank
      if (root) std::fprintf(stderr, "grainpress md: %s; no dump written\n", e.info().message().c_str());
      return 3;
    }
    if (want && !print_if_finite(measure_thermo(s, t))) return 3;
  }
  if (!o.dump.empty() && root) write_lammps_dump(s, o.dump);
  if (root)
    std::fprintf(stderr, "grainpress md: %lld steps, %llu contact list builds\n", static_cast<long long>(o.steps),
                 static_cast<unsigned long long>(s.contacts.builds));
  return 0;
}

}  // namespace

void setup_md(CLI::App& app) {
  auto o = std::make_shared<MdOptions>();
  CLI::App* sub = app.add_subcommand("md", "Run the full model on a LAMMPS data file");
  sub->add_option("--data", o->data, "LAMMPS data file (atom_style bond or bpm/sphere, with Bonds)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--steps", o->steps, "number of steps")->required()->check(count(0, max_steps));
  sub->add_option("--dt", o->dt, "timestep, tau")->check(finite_positive());
  sub->add_option("--eps-p", o->eps_p, "plastic yield strain eps_p")->check(finite_positive());
  sub->add_option("--cap", o->cap, "plastic cap relative to r0 (LAMMPS) or r_eq (paper's wording)")
      ->check(CLI::IsMember({"r0", "r_eq"}));
  sub->add_option("--rate", o->rate, "per-edge true strain rate of isotropic compaction, 1/tau")
      ->check(finite_number());
  // as the campaign schema's protocol.skin
  sub->add_option("--skin", o->skin, "neighbour skin, d (at most 5)")->check(finite_positive(5.0));
  sub->add_option("--threads", o->threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)")
      ->check(count(0, max_threads));
  sub->add_option("--thermo", o->thermo, "print thermo every M steps (default: first and last)")
      ->check(count(0, max_steps));
  sub->add_flag("--thermo-exact", o->thermo_exact, "print thermo values with 17 significant digits (to the bit)");
  sub->add_option("--dump", o->dump, "write the final state as a LAMMPS dump");
  sub->add_option("--grid", o->grid, "processor grid PxQxR under mpirun (default: the least surface that fits)")
      ->check(CLI::Validator(
          [](std::string& text) {
            try {
              parse_grid(text);
              return std::string();
            } catch (const std::exception& e) {
              return std::string(e.what());
            }
          },
          "PxQxR", "grid"));
  sub->callback([o]() {
    const World w = World::start();
    int rc = 0;
    try {
      rc = run_md(*o, w);
    } catch (const DomainError& e) {
      // every rank has it, with the same message
      if (w.rank == 0) std::fprintf(stderr, "grainpress md: %s\n", e.what());
      rc = 2;
    } catch (const std::exception& e) {
      if (w.size > 1) {
        std::fprintf(stderr, "grainpress md (rank %d of %d): %s\n", w.rank, w.size, e.what());
        // perhaps this rank's alone: stop the others rather than leave them waiting
        std::fflush(stderr);
        MPI_Abort(MPI_COMM_WORLD, 2);
      }
      std::fprintf(stderr, "grainpress md: %s\n", e.what());
      rc = 2;
    }
    w.finish();
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace gp::cli
