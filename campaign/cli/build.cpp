// grainpress build bulk    --side L [--seed S] --out FILE.data
// grainpress build grain   --radius R [--seed S] --out FILE.data
// grainpress build packing --grains N --radius R [--seed S] --out FILE.data
// Builds a scene (core/build/), writes it as a LAMMPS data file (atom ids,
// grain id as molecule id, bonds) and prints what was built: particles,
// bonds, bonds per particle, phi, the residual pressure of the quench. With
// --json one JSON object on stdout instead (keys particles, bonds,
// bonds_per_particle, phi, and the extras named below).
//
// phi: by default the Monte Carlo measurement of core/measure (--phi-points
// points, 1e6: error ~5e-4); --phi-points 0 prints the cheap estimate only
// (bulk: N (pi/6) d^3 / V; grain: the same within its sphere; packing:
// N (4/3) pi R^3 / V).
// Every numeric option is checked (options.hpp: exit 2 for a bad one). The
// data file is written beside --out and renamed: --out is the old file or
// the complete new one, and a full disk is reported as such (exit 2).
#include "campaign/cli/build.hpp"

#include <fcntl.h>
#include <omp.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "campaign/cli/json_number.hpp"
#include "campaign/cli/options.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/build/grain.hpp"
#include "core/build/grain_packing.hpp"
#include "core/io/io_error.hpp"
#include "core/io/lammps_data.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/system/system.hpp"

namespace gp::cli {

namespace {

struct BuildCommon {
  std::string out;
  std::uint64_t seed = 1;
  bool json = false;
  int threads = 0;
  std::size_t phi_points = 1'000'000;
};

struct BulkCmd {
  BuildCommon c;
  double side = 10.0;
};
struct GrainCmd {
  BuildCommon c;
  double radius = 4.0;
  double wall_radius = 0.0;
};
struct PackingCmd {
  BuildCommon c;
  std::size_t grains = 16;
  double radius = 4.0;
  std::size_t templates = 4;
  double p_target = 1e-4;
  double wall_radius = 0.0;
};

// A number for JSON: the shortest round-trip form, null if not finite.
std::string num(double x) { return json_number(x); }

// The file the data file is written to before it is renamed to --out.
std::string temporary_out(const std::string& out) { return out + ".tmp." + std::to_string(::getpid()); }

// Writes the data file beside --out and renames it, so --out is the old file
// or the complete new one; a failed write says why (full disk, ...).
void write_out(const System& s, const std::string& out) {
  const std::string tmp = temporary_out(out);
  errno = 0;
  try {
    write_lammps_data(s, tmp);
  } catch (const std::exception& e) {
    const int err = errno;
    ::unlink(tmp.c_str());
    std::string why = e.what();
    if (err == ENOSPC || err == EDQUOT || err == EFBIG || err == EIO) why += ": " + io_error_text(err);
    throw std::runtime_error(out + ": " + why);
  }
  if (::rename(tmp.c_str(), out.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(out + ": cannot rename " + tmp + " to it: " + io_error_text(err));
  }
}

// Writes the scene, measures phi if asked, prints the summary.
void finish(const char* kind, const BuildCommon& c, const System& s, const BuildReport& r,
            const std::string& extra_json, const std::string& extra_text) {
  write_out(s, c.out);
  double phi = r.phi, phi_err = 0.0;
  std::string method = r.phi_method;
  if (c.phi_points > 0) {
    PhiOptions po;
    po.points = c.phi_points;
    po.seed = c.seed;
    const PhiResult pr = measure_phi(s, po);
    require_finite("phi of the built scene", pr.phi, "the builder made a broken state (a bug: please report it)");
    phi = pr.phi;
    phi_err = pr.phi_err;
    method = "Monte Carlo, " + std::to_string(pr.points) + " random points";
  }
  if (c.json) {
    std::printf(
        "{\"kind\": \"%s\", \"particles\": %zu, \"bonds\": %zu, \"bonds_per_particle\": %s, \"phi\": %s, "
        "\"phi_err\": %s, \"phi_estimate\": %s, \"pressure\": %s, \"seed\": %llu%s}\n",
        kind, r.particles, r.bonds, num(r.bonds_per_particle).c_str(), num(phi).c_str(), num(phi_err).c_str(),
        num(r.phi).c_str(), num(r.pressure).c_str(), static_cast<unsigned long long>(c.seed), extra_json.c_str());
  } else {
    std::printf("built %s (seed %llu) -> %s\n", kind, static_cast<unsigned long long>(c.seed), c.out.c_str());
    std::printf("  particles           %zu\n", r.particles);
    std::printf("  bonds               %zu\n", r.bonds);
    std::printf("  bonds per particle  %.4f\n", r.bonds_per_particle);
    if (c.phi_points > 0) std::printf("  phi                 %.5f +- %.5f (%s)\n", phi, phi_err, method.c_str());
    std::printf("  phi estimate        %.5f (%s)\n", r.phi, r.phi_method.c_str());
    std::printf("  residual pressure   %.4g k/d (quench before bonding, %lld steps)\n", r.pressure,
                static_cast<long long>(r.quench_steps));
    std::printf("%s", extra_text.c_str());
  }
  std::fflush(stdout);
}

void common_options(CLI::App* sub, BuildCommon& c) {
  sub->add_option("--out", c.out, "LAMMPS data file to write")->required();
  sub->add_option("--seed", c.seed, "random seed (the same seed gives the same scene, bit for bit)")
      ->check(count(0, max_seed));
  sub->add_flag("--json", c.json, "print one JSON object instead of text");
  sub->add_option("--threads", c.threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)")
      ->check(count(0, max_threads));
  sub->add_option("--phi-points", c.phi_points, "Monte Carlo points for phi (0: the cheap estimate only)")
      ->check(count(0, max_points));
}

// Fails before a long build if the output cannot be written (by creating
// and removing its temporary: --out itself is not touched).
void check_writable(const std::string& path) {
  const std::string tmp = temporary_out(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": cannot write the output data file here: " + io_error_text(errno));
  ::close(fd);
  ::unlink(tmp.c_str());
}

// Runs a build, turning exceptions into a message and exit code 2.
template <class F>
void guarded(const char* name, const BuildCommon& c, F&& f) {
  int rc = 0;
  try {
    if (c.threads > 0) omp_set_num_threads(c.threads);
    check_writable(c.out);
    f();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grainpress build %s: %s\n", name, e.what());
    rc = 2;
  }
  if (rc != 0) throw CLI::RuntimeError(rc);
}

}  // namespace

void setup_build(CLI::App& app) {
  CLI::App* build =
      app.add_subcommand("build", "Build a scene (bulk solid, grain, packing of grains) as a LAMMPS data file");
  build->require_subcommand(1);

  auto bulk = std::make_shared<BulkCmd>();
  CLI::App* b = build->add_subcommand("bulk", "Periodic cube of the bonded amorphous solid (the paper's appendix)");
  b->add_option("--side", bulk->side, "cube edge L, units of d (N = round(1.23 L^3); more than 3 d)")
      ->required()
      ->check(finite_range(3.0, 1e4, true));  // at most the campaign schema's 10,000 d
  common_options(b, bulk->c);
  b->callback([bulk]() {
    guarded("bulk", bulk->c, [&] {
      BuildReport r;
      const System s = bulk_solid(bulk->side, bulk->c.seed, &r);
      finish("bulk", bulk->c, s, r, ", \"side\": " + num(bulk->side), "");
    });
  });

  auto grain_cmd = std::make_shared<GrainCmd>();
  CLI::App* g = build->add_subcommand("grain", "One grain: a sphere cut from the amorphous solid, smoothed, bonded");
  // radii and counts at most the campaign schema's (scene.grains: R <= 1000 d, N <= 1e6)
  g->add_option("--radius", grain_cmd->radius, "grain radius R, units of d")
      ->required()
      ->check(finite_positive(1000.0));
  g->add_option("--wall-radius", grain_cmd->wall_radius,
                "smoothing wall radius, units of d (default R + d/2: centres stay within R, density kept)")
      ->check(finite_positive(1001.0));
  common_options(g, grain_cmd->c);
  g->callback([grain_cmd]() {
    guarded("grain", grain_cmd->c, [&] {
      BuildReport r;
      GrainOptions o;
      o.radius = grain_cmd->radius;
      o.seed = grain_cmd->c.seed;
      o.wall_radius = grain_cmd->wall_radius;
      const System s = grain(o, &r);
      finish("grain", grain_cmd->c, s, r, ", \"radius\": " + num(grain_cmd->radius), "");
    });
  });

  auto pk = std::make_shared<PackingCmd>();
  CLI::App* p = build->add_subcommand("packing", "Jammed packing of N grains, expanded until no two grains touch");
  p->add_option("--grains", pk->grains, "number of grains N")->required()->check(count(1, 1000000));
  p->add_option("--radius", pk->radius, "grain radius R, units of d")->required()->check(finite_positive(1000.0));
  p->add_option("--templates", pk->templates, "distinct grains built and copied (at most N)")->check(count(1, 1000000));
  p->add_option("--pressure", pk->p_target, "target pressure of the DEM sphere packing, k_sphere/(2R)")
      ->check(finite_positive());
  p->add_option("--wall-radius", pk->wall_radius, "smoothing wall radius of the grains, units of d (default R + d/2)")
      ->check(finite_positive(1001.0));
  common_options(p, pk->c);
  p->callback([pk]() {
    guarded("packing", pk->c, [&] {
      GrainPackingOptions o;
      o.grains = pk->grains;
      o.radius = pk->radius;
      o.seed = pk->c.seed;
      o.templates = pk->templates;
      o.p_target = pk->p_target;
      o.grain.wall_radius = pk->wall_radius;
      GrainPackingReport r;
      const System s = grain_packing(o, &r);
      char text[512];
      std::snprintf(text, sizeof text,
                    "  particles per grain %.1f\n  DEM spheres         phi %.5f at P (2R)/k = %.3g\n"
                    "  box expansion       x %.6f per edge (no two grains closer than d)\n",
                    r.grain_particles, r.dem_phi, r.dem_pressure, r.expansion);
      finish("packing", pk->c, s, r,
             ", \"grains\": " + std::to_string(pk->grains) + ", \"radius\": " + num(pk->radius) +
                 ", \"dem_phi\": " + num(r.dem_phi) + ", \"expansion\": " + num(r.expansion),
             text);
    });
  });
}

}  // namespace gp::cli
