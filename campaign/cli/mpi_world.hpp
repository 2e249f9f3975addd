#pragma once
// The MPI world of a command that runs under mpirun (md, measure): MPI is
// initialised only when a launcher started the process, so the command
// runs as one plain process otherwise.
#include <mpi.h>

#include <cstdlib>

namespace gp::cli {

inline bool launched_by_mpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

// This process's rank and the world's size (0 and 1 without MPI).
struct World {
  bool mpi = false;
  int rank = 0, size = 1;

  // MPI_Init when launched by mpirun.
  static World start() {
    World w;
    if (launched_by_mpi()) {
      MPI_Init(nullptr, nullptr);
      w.mpi = true;
      MPI_Comm_rank(MPI_COMM_WORLD, &w.rank);
      MPI_Comm_size(MPI_COMM_WORLD, &w.size);
    }
    return w;
  }
  void finish() const {
    if (mpi) MPI_Finalize();
  }
};

}  // namespace gp::cli
