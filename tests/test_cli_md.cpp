// `grainpress md` end to end: a LAMMPS data file in, a thermo table and a
// dump out; a malformed file gets a non-zero exit and a message naming file
// and line.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

std::string fresh_dir() {
  char tmpl[] = "/tmp/gp_test_cli_md_XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  return tmpl;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs the command with stdout and stderr to files; returns the exit status.
int run(const std::string& args, const std::string& out, const std::string& err) {
  const std::string cmd = std::string(GP_BINARY) + " " + args + " >" + out + " 2>" + err;
  const int rc = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(rc));
  return WEXITSTATUS(rc);
}

// A simple cubic lattice of 4^3 particles, spacing 1 d, in a periodic cube of
// side 4, slightly perturbed, bonded to every particle within 1.5 d (6 edge
// and 12 face-diagonal neighbours), with random velocities (normal, standard
// deviation v_sigma per component). Returns the kinetic energy of the
// centre-of-mass motion and the total, m = 1.
struct LatticeFile {
  double ke_total = 0, ke_com = 0, sum_vv = 0;
  double sum_bond_dv = 0;  // sum over bonds of d . (v_j - v_i), d = x_j - x_i (minimum image)
  std::string text;
  explicit LatticeFile(double v_sigma = 0.05) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> jitter(-0.02, 0.02);
    std::normal_distribution<double> vel(0.0, v_sigma);
    const int n = 4;
    const double L = 4.0;
    std::vector<std::array<double, 3>> x, v;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          x.push_back({i + 0.5 + jitter(rng), j + 0.5 + jitter(rng), k + 0.5 + jitter(rng)});
          v.push_back({vel(rng), vel(rng), vel(rng)});
        }
    std::vector<std::pair<int, int>> bonds;
    for (std::size_t a = 0; a < x.size(); ++a)
      for (std::size_t b = a + 1; b < x.size(); ++b) {
        double r2 = 0, dv = 0;
        for (int c = 0; c < 3; ++c) {
          const double d = x[b][c] - x[a][c];
          const double m = d - L * std::nearbyint(d / L);
          r2 += m * m;
          dv += m * (v[b][c] - v[a][c]);
        }
        if (r2 < 1.5 * 1.5) {
          bonds.emplace_back(int(a) + 1, int(b) + 1);
          sum_bond_dv += dv;
        }
      }
    REQUIRE(bonds.size() == 64 * 18 / 2);
    double p[3] = {0, 0, 0};
    for (const auto& u : v)
      for (int c = 0; c < 3; ++c) {
        sum_vv += u[c] * u[c];
        p[c] += u[c];
      }
    ke_total = 0.5 * sum_vv;
    ke_com = 0.5 * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / double(x.size());
    char buf[200];
    std::ostringstream o;
    o << "sc lattice\n\n"
      << x.size() << " atoms\n"
      << bonds.size() << " bonds\n1 atom types\n1 bond types\n\n"
      << "0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\nMasses\n\n1 1\n\nAtoms # bond\n\n";
    for (std::size_t a = 0; a < x.size(); ++a) {
      std::snprintf(buf, sizeof buf, "%zu 1 1 %.17g %.17g %.17g 0 0 0\n", a + 1, x[a][0], x[a][1], x[a][2]);
      o << buf;
    }
    o << "\nVelocities\n\n";
    for (std::size_t a = 0; a < v.size(); ++a) {
      std::snprintf(buf, sizeof buf, "%zu %.17g %.17g %.17g\n", a + 1, v[a][0], v[a][1], v[a][2]);
      o << buf;
    }
    o << "\nBonds\n\n";
    for (std::size_t b = 0; b < bonds.size(); ++b)
      o << b + 1 << " 1 " << bonds[b].first << " " << bonds[b].second << "\n";
    text = o.str();
  }
};

// Thermo rows: step time volume pressure pxx pyy pzz pxy pxz pyz ke e_bond e_contact contacts frac_plastic max_strain.
std::vector<std::vector<double>> thermo_rows(const std::string& out) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(out);
  std::string line;
  std::getline(in, line);  // header
  REQUIRE(line.find("pressure") != std::string::npos);
  while (std::getline(in, line)) {
    std::istringstream w(line);
    std::vector<double> r;
    for (double v; w >> v;) r.push_back(v);
    REQUIRE(r.size() == 16);
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST_CASE("grainpress md runs a bonded lattice: damping dissipates all but the centre-of-mass energy", "[io][cli]") {
  const std::string dir = fresh_dir();
  const LatticeFile lat;
  {
    std::ofstream f(dir + "/sc.data");
    f << lat.text;
  }
  const int rc = run("md --data " + dir + "/sc.data --steps 20 --thermo 5 --threads 2 --dump " + dir + "/out.dump",
                     dir + "/out.txt", dir + "/err.txt");
  INFO(slurp(dir + "/err.txt"));
  REQUIRE(rc == 0);

  // The dump: timestep 20, 64 atoms, 64 atom lines.
  std::ifstream dump(dir + "/out.dump");
  REQUIRE(dump.good());
  std::vector<std::string> lines;
  for (std::string l; std::getline(dump, l);) lines.push_back(l);
  REQUIRE(lines.size() >= 9);
  REQUIRE(lines[0].rfind("ITEM: TIMESTEP", 0) == 0);  // then "# grainpress <version>"
  REQUIRE(lines[1] == "20");
  REQUIRE(lines[3] == "64");
  REQUIRE(lines[8].rfind("ITEM: ATOMS id type mol x y z", 0) == 0);
  REQUIRE(lines.size() - 9 == 64);

  const auto rows = thermo_rows(slurp(dir + "/out.txt"));
  REQUIRE(rows.size() == 5);  // steps 0, 5, 10, 15, 20
  const auto& first = rows.front();
  const auto& last = rows.back();
  REQUIRE(first[0] == 0);
  REQUIRE(last[0] == 20);
  REQUIRE(first[2] == Approx(64.0));  // no deformation: V = 4^3
  // At step 0 the bonds are at r0 and no unbonded pair is closer than d, so
  // the springs carry no force and only bond damping Gamma rdot (Gamma = 1)
  // adds to the kinetic part: P = (sum m v^2 - Gamma sum_bonds d . v_ij) / (3V),
  // E = KE. The table prints 7 significant digits: relative 1e-6.
  REQUIRE(first[3] == Approx((lat.sum_vv - lat.sum_bond_dv) / (3.0 * 64.0)).epsilon(1e-6));
  REQUIRE(first[10] == Approx(lat.ke_total).epsilon(1e-6));
  REQUIRE(first[11] == Approx(0.0).margin(1e-12));
  REQUIRE(first[13] == 0);  // contacts
  // Pair damping dissipates relative motion only; momentum is conserved, so
  // the energy falls but never below the centre-of-mass kinetic energy.
  const double e_first = first[10] + first[11] + first[12];
  const double e_last = last[10] + last[11] + last[12];
  REQUIRE(e_last < 0.5 * e_first);               // damping ratio ~0.5 per bond: by t = 2 tau well over half is gone
  REQUIRE(last[10] >= lat.ke_com * (1 - 1e-6));  // 7 printed digits
  REQUIRE(last[15] < 0.1);                       // strains stay small: elastic regime
  std::filesystem::remove_all(dir);
}

TEST_CASE("grainpress md refuses a malformed data file naming the file and the line", "[io][cli]") {
  const std::string dir = fresh_dir();
  LatticeFile lat;
  // Break the 10th atom line: drop its z and image flags.
  std::istringstream in(lat.text);
  std::ostringstream o;
  std::size_t number = 0, bad = 0, atoms_seen = 0;
  bool in_atoms = false;
  for (std::string l; std::getline(in, l);) {
    ++number;
    if (l.rfind("Atoms", 0) == 0) in_atoms = true;
    else if (in_atoms && !l.empty() && ++atoms_seen == 10) {
      l = l.substr(0, l.rfind(' ', l.rfind(' ', l.rfind(' ', l.rfind(' ') - 1) - 1) - 1));
      bad = number;
    }
    o << l << "\n";
  }
  REQUIRE(bad > 0);
  {
    std::ofstream f(dir + "/bad.data");
    f << o.str();
  }
  const int rc =
      run("md --data " + dir + "/bad.data --steps 20 --dump " + dir + "/out.dump", dir + "/out.txt", dir + "/err.txt");
  const std::string err = slurp(dir + "/err.txt");
  INFO(err);
  REQUIRE(rc != 0);
  REQUIRE(err.find(dir + "/bad.data:" + std::to_string(bad) + ": expected 6 or 9 columns") != std::string::npos);
  REQUIRE_FALSE(std::filesystem::exists(dir + "/out.dump"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("grainpress md stops a too-large timestep within a few steps naming it and leaves the last dump untouched",
          "[io][cli][hard]") {
  // The lattice's stiffest mode (mu = 12, see test_hard_cases.cpp) with the
  // pair damping is stable only for dt < 0.155 tau. At dt = 2 it grows by
  // |lambda| = 70 per step (lambda^2 + 70 lambda - 23 = 0), at dt = 0.5 by
  // 7.7 (lambda^2 + 7 lambda - 5 = 0). Thermal noise of 1e-3 d/tau per
  // component makes a first step of ~4e-3 d at dt = 2 and ~1e-3 d at 0.5;
  // the guard's 0.1 d is then crossed after ln(25)/ln(70) = 0.8 and
  // ln(100)/ln(7.7) = 2.3 steps if the noise were all in that mode, and its
  // share of random noise (1/sqrt(192)) costs ln(14)/ln(70) = 0.6 and
  // ln(14)/ln(7.7) = 1.3 more: bounds 3 and 7 steps (measured: 1 and 3).
  const std::string dir = fresh_dir();
  const LatticeFile lat(1e-3);
  {
    std::ofstream f(dir + "/sc.data");
    f << lat.text;
  }
  for (const auto& [dt, within] : {std::pair{"2.0", 3}, std::pair{"0.5", 7}}) {
    INFO("dt " << dt);
    const std::string previous = "ITEM: TIMESTEP\n0\n(the dump of an earlier, good run)\n";
    {
      std::ofstream f(dir + "/out.dump");
      f << previous;
    }
    const int rc = run(
        "md --data " + dir + "/sc.data --steps 500 --dt " + dt + " --thermo 1 --threads 1 --dump " + dir + "/out.dump",
        dir + "/out.txt", dir + "/err.txt");
    const std::string err = slurp(dir + "/err.txt");
    INFO(err);
    CHECK(rc == 3);
    CHECK(err.find("likely cause: timestep too large") != std::string::npos);
    CHECK(err.find("dt = " + std::string(dt == std::string("2.0") ? "2" : "0.5") + " tau") != std::string::npos);
    // detected within a few steps: "unstable at step N"
    const std::size_t at = err.find("unstable at step ");
    REQUIRE(at != std::string::npos);
    const int step = std::stoi(err.substr(at + 17));
    CHECK(step >= 1);
    CHECK(step <= within);
    // the table ends with the last good step and holds finite numbers only
    const auto rows = thermo_rows(slurp(dir + "/out.txt"));
    REQUIRE(!rows.empty());
    CHECK(rows.back()[0] == step - 1);
    for (const auto& r : rows)
      for (double x : r) CHECK(std::isfinite(x));
    // the dump of the earlier run is not overwritten
    CHECK(slurp(dir + "/out.dump") == previous);
  }
  // the same file at the paper's dt = 0.1 runs to the end
  CHECK(run("md --data " + dir + "/sc.data --steps 500 --threads 1", dir + "/out.txt", dir + "/err.txt") == 0);
  std::filesystem::remove_all(dir);
}
