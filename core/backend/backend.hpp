#pragma once
// The seam between what a simulation asks for and who computes it: a
// step's forces and its integration, through one interface. Two backends
// today, which give the same bits:
//   reference_backend(): the reference force call (core/forces: every row,
//     each bond twice) and the plain velocity Verlet step, step after step;
//   cpu_backend(): the CPU layer (core/cpu: each bond once over measured
//     thread ranges, steps fused and folded into the force call).
// The domain decomposition over MPI is a third (DomainBackend, in the
// layer that links MPI, domain/decomposition.hpp; core/ stays MPI-free);
// a GPU backend would be a fourth (tests/test_backends.cpp runs one body
// against each in one process, tests/test_domain.cpp the decomposition
// under mpirun). A backend is called once per force call or per stretch of steps,
// never per particle or bond; it holds no state of its own (what it keeps
// between calls lives with the system, System::scratch, or the integrator).
#include <cstdint>
#include <string_view>

#include "core/forces/tally.hpp"

namespace gp {

struct System;
struct Integrator;
class ExplosionGuard;

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string_view name() const = 0;
  // Forces into s.particles.f (and plasticity); with `tally` also energies,
  // virial and counts, else the tally is left zero.
  virtual ForceTally forces(System& s, bool tally) const = 0;
  // Integrator::setup, step and run (core/integrate/velocity_verlet.hpp).
  virtual void setup(System& s, Integrator& integ) const = 0;
  virtual ForceTally step(System& s, Integrator& integ, bool tally) const = 0;
  virtual ForceTally run(System& s, Integrator& integ, std::int64_t steps, const ExplosionGuard* guard) const = 0;
};

const Backend& reference_backend();
const Backend& cpu_backend();

// The force call of the default backend (the CPU layer's).
ForceTally compute_forces(System& s, bool tally);

}  // namespace gp
