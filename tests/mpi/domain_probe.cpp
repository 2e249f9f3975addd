// Runs a scene of tests/domain_scenes.hpp under the domain decomposition
// (mpirun -np N domain_probe SCENE STEPS STRETCH OUT [PxQxR]) and writes
// the final state as raw doubles for tests/test_domain.cpp to compare to
// the bit: x, v, f of every particle, every bond entry's e_p and the
// tracked non-affine displacements, in the whole system's order; OUT.tally
// the tally of each stretch's last step (tally_words below). OUT.stats gets
// each rank's counts. A refused grid
// or any error: the message on stderr, MPI_Abort with status 2.
#include <mpi.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "domain/decomposition.hpp"
#include "domain_scenes.hpp"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int rc = 0;
  try {
    if (argc < 5 || argc > 6) throw std::invalid_argument("usage: domain_probe SCENE STEPS STRETCH OUT [PxQxR]");
    gp::test::DomainScene scene = gp::test::domain_scene(argv[1]);
    const std::int64_t steps = std::stoll(argv[2]), stretch = std::stoll(argv[3]);
    const std::string out = argv[4];
    std::optional<gp::ProcessorGrid> grid;
    if (argc == 6) grid = gp::parse_grid(argv[5]);
    const gp::DomainBackend backend(MPI_COMM_WORLD, grid);
    gp::System& s = scene.system;
    gp::Integrator& integ = scene.integ;
    integ.backend = &backend;
    integ.setup(s);
    std::uint64_t arrived = 0, builds = 0, forward_bytes = 0, far = 0;
    std::size_t ghosts_max = 0, owned_min = s.size();
    std::vector<double> tallies;
    for (std::int64_t k = 0; k < steps; k += stretch) {
      gp::test::put_tally(integ.run(s, std::min(stretch, steps - k), nullptr), tallies);
      const gp::DomainStats& st = *gp::domain_stats(s);
      arrived += st.arrived;
      builds += st.builds;
      forward_bytes += st.forward_bytes;
      far += st.far_migrations;
      ghosts_max = std::max(ghosts_max, st.ghosts);
      owned_min = std::min(owned_min, st.owned);
    }
    const gp::DomainStats& st = *gp::domain_stats(s);
    // each rank's counts, one line each, on rank 0
    double mine[7] = {double(st.owned), double(ghosts_max),    double(owned_min), double(arrived),
                      double(builds),   double(forward_bytes), double(far)};
    std::vector<double> all(7 * std::size_t(size));
    MPI_Gather(mine, 7, MPI_DOUBLE, all.data(), 7, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    if (rank == 0) {
      std::ofstream f(out, std::ios::binary);
      const gp::Particles& p = s.particles;
      f.write(reinterpret_cast<const char*>(p.x.data()), std::streamsize(p.x.size() * sizeof(gp::Vec3)));
      f.write(reinterpret_cast<const char*>(p.v.data()), std::streamsize(p.v.size() * sizeof(gp::Vec3)));
      f.write(reinterpret_cast<const char*>(p.f.data()), std::streamsize(p.f.size() * sizeof(gp::Vec3)));
      f.write(reinterpret_cast<const char*>(s.bonds.e_p.data()), std::streamsize(s.bonds.e_p.size() * sizeof(double)));
      f.write(reinterpret_cast<const char*>(s.nonaffine.data()),
              std::streamsize(s.nonaffine.size() * sizeof(gp::Vec3)));
      std::ofstream(out + ".tally", std::ios::binary)
          .write(reinterpret_cast<const char*>(tallies.data()), std::streamsize(tallies.size() * sizeof(double)));
      std::ofstream t(out + ".stats");
      t << "grid " << st.grid.n[0] << " " << st.grid.n[1] << " " << st.grid.n[2] << "\n";
      t << "builds_total " << s.contacts.builds << "\n";
      t << "activated " << s.bonds.count_activated() << "\n";
      for (int r = 0; r < size; ++r)
        t << "rank " << r << " owned " << all[7 * r] << " ghosts_max " << all[7 * r + 1] << " owned_min "
          << all[7 * r + 2] << " arrived " << all[7 * r + 3] << " builds " << all[7 * r + 4] << " forward_bytes "
          << all[7 * r + 5] << " far_migrations " << all[7 * r + 6] << "\n";
    }
  } catch (const std::exception& e) {
    // the decomposition's own errors are every rank's, others perhaps one
    // rank's: stop all of them, never hang the rest
    std::fprintf(stderr, "domain_probe (rank %d): %s\n", rank, e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  MPI_Finalize();
  return rc;
}
