#include "core/backend/backend.hpp"

#include "core/cpu/run.hpp"
#include "core/forces/forces.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace {

// What both backends share: the plain velocity Verlet step over their own
// force call (verlet::step).
template <ForceCall Forces>
class PlainSteps : public Backend {
 public:
  ForceTally forces(System& s, bool tally) const override { return Forces(s, tally); }
  void setup(System& s, Integrator& integ) const override { verlet::setup(s, integ, Forces); }
  ForceTally step(System& s, Integrator& integ, bool tally) const override {
    return verlet::step(s, integ, tally, Forces);
  }
};

class ReferenceBackend final : public PlainSteps<&reference_forces> {
 public:
  std::string_view name() const override { return "reference"; }
  // step() after step(), the guard's judgement after each
  ForceTally run(System& s, Integrator& integ, std::int64_t steps, const ExplosionGuard* guard) const override {
    ForceTally t;
    for (std::int64_t k = 0; k < steps; ++k) {
      t = step(s, integ, k + 1 == steps && integ.tally_last);
      if (guard) guard->require_stable(s, integ);
    }
    return t;
  }
};

class CpuBackend final : public PlainSteps<&cpu_step_forces> {
 public:
  std::string_view name() const override { return "cpu"; }
  // fused and folded where nothing looks between two steps
  ForceTally run(System& s, Integrator& integ, std::int64_t steps, const ExplosionGuard* guard) const override {
    return cpu_run(s, integ, steps, guard);
  }
};

const Backend& backend_of(const Integrator& integ) { return integ.backend ? *integ.backend : cpu_backend(); }

}  // namespace
const Backend& reference_backend() {
  static const ReferenceBackend b;
  return b;
}

const Backend& cpu_backend() {
  static const CpuBackend b;
  return b;
}

ForceTally compute_forces(System& s, bool tally) { return cpu_step_forces(s, tally); }

void Integrator::setup(System& s) { backend_of(*this).setup(s, *this); }

ForceTally Integrator::step(System& s, bool tally) { return backend_of(*this).step(s, *this, tally); }

ForceTally Integrator::run(System& s, std::int64_t steps, const ExplosionGuard* guard, bool tally) {
  tally_last = tally;
  struct Restore {
    bool& flag;
    ~Restore() { flag = true; }
  } restore{tally_last};  // also when the guard throws
  return backend_of(*this).run(s, *this, steps, guard);
}

}  // namespace gp
