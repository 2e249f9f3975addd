#pragma once
// A tiny campaign for the planner, runner and MPI tests: a bulk cube of side
// 6 d (~270 particles), two eps_p (0.02 yields within the run, 1.0 never),
// compacted at a per-edge rate of 2e-4 to a volumetric strain of 0.09
// (1,500 steps), rows every 50 steps, checkpoints every 0.005 of strain,
// measurements at two packing fractions the compaction passes (phi goes
// from ~0.650 to ~0.70 on the way; tracked phi is within ~0.004).
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

namespace gp_test {

namespace fs = std::filesystem;

// This process's scratch root, removed when the test process exits.
struct ScratchRoot {
  fs::path path = fs::temp_directory_path() / ("gp_run_test_" + std::to_string(getpid()));
  ~ScratchRoot() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

inline fs::path scratch_dir(const std::string& name) {
  static const ScratchRoot root;
  const fs::path p = root.path / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// eps_p list as YAML, e.g. "[1.0, 0.02]".
inline std::string tiny_campaign_text(const std::string& eps_p, const std::string& targets = "[0.665, 0.68]",
                                      double every_seconds = 900, const std::string& rate = "2.0e-4") {
  return "name: tiny\n"
         "scene:\n  bulk:\n    side: 6.0\n"
         "effects: [bonds, plasticity, contacts, contact_cubic, damping]\n"
         "sweep:\n  eps_p: " +
         eps_p +
         "\n  seeds: [3]\n"
         "protocol:\n  dt: 0.1\n  schedule:\n    - {rate: " +
         rate +
         "}\n  stop:\n    volumetric_strain: 0.09\n"
         "  thermo_every: 50\n"
         "measure:\n  targets: " +
         targets +
         "\n  phi:\n    points: 20000\n  moduli: {}\n  strains:\n    bins: 20\n"
         "  snapshot: true\n"
         "checkpoint:\n  every_seconds: " +
         std::to_string(every_seconds) + "\n  every_strain: 0.005\n  keep: 3\n";
}

inline fs::path write_campaign(const fs::path& dir, const std::string& text, const std::string& name = "tiny.yaml") {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

// Runs the grainpress binary with arguments (a shell line); returns the exit status.
inline int grainpress(const std::string& args, const std::string& env = "") {
  const std::string cmd = env + (env.empty() ? "" : " ") + std::string(GP_BINARY) + " " + args + " >/dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  if (!WIFEXITED(rc)) return -1;
  return WEXITSTATUS(rc) == 128 + SIGKILL ? -1 : WEXITSTATUS(rc);  // a shell reports a killed child as 137
}

}  // namespace gp_test

#include <csignal>
#include <cstring>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/cli/format.hpp"
#include "campaign/store/store.hpp"

namespace gp_test {

// Everything a run stored that must not depend on interruptions, ranks or
// wall clocks: the time series, measurements and histograms (every column
// but the creation time), and which jobs are done. Paths, timings, hosts,
// attempts and events are left out on purpose.
// With `sharing` false the marks of shared trajectories (timeseries.shared_from)
// are left out too, to compare a branched run with one from step 0.
inline std::string results_of(const fs::path& db, bool sharing = true) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  std::string out;
  out += gp::cli::to_csv(s.query(
      std::string("SELECT job_id, step, time, strain, phi, pressure, pxx, pyy, pzz, pxy, pxz, pyz, e_kinetic, e_bond, "
                  "e_contact, contacts, frac_plastic, max_strain, phi_err, phi_points") +
      (sharing ? ", shared_from" : "") + " FROM timeseries ORDER BY job_id, step"));
  out += gp::cli::to_csv(s.query(
      "SELECT job_id, target_phi, step, strain, phi, phi_err, phi_points, pressure, K_P, K_P_err, G_P, G_P_err, nu_P, "
      "nu_P_err, frac_plastic, mean_strain, rms_strain, max_strain FROM measurements ORDER BY job_id, target_phi"));
  out += gp::cli::to_csv(s.query("SELECT * FROM histograms ORDER BY job_id, target_phi, kind, bin_lo"));
  out += gp::cli::to_csv(s.query("SELECT id, kind, status, eps_p, seed, parent_id FROM jobs ORDER BY id"));
  return out;
}

inline std::int64_t count(const fs::path& db, const std::string& sql) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  const auto r = s.query(sql);
  return r.rows.empty() ? 0 : std::stoll(r.rows[0][0].value);
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The final states of every compaction in two work directories agree to the bit.
inline bool same_final_states(const fs::path& w1, const fs::path& w2, std::string* why) {
  gp::store::Store s = gp::store::Store::open((w1 / "results.sqlite").string(), gp::store::OpenMode::read_only);
  int compared = 0;
  for (const auto& j : s.all_jobs()) {
    if (j.row.kind != gp::store::JobKind::compact) continue;
    const auto a = gp::checkpoint::CheckpointSet(w1 / "checkpoints", j.row.id).latest_good();
    const auto b = gp::checkpoint::CheckpointSet(w2 / "checkpoints", j.row.id).latest_good();
    if (!a.found() || !b.found()) {
      *why = "no checkpoint of " + j.row.id;
      return false;
    }
    const gp::System &x = a.checkpoint->system, &y = b.checkpoint->system;
    if (x.step != y.step || !same_bits(x.particles.x, y.particles.x) || !same_bits(x.particles.v, y.particles.v) ||
        !same_bits(x.particles.f, y.particles.f) || !same_bits(x.bonds.e_p, y.bonds.e_p) ||
        !same_bits(x.bonds.activated, y.bonds.activated) || std::memcmp(&x.box, &y.box, sizeof x.box) != 0) {
      *why = "final state of " + j.row.id + " differs (steps " + std::to_string(x.step) + ", " +
             std::to_string(y.step) + ")";
      return false;
    }
    ++compared;
  }
  if (compared == 0) *why = "no compaction to compare";
  return compared > 0;
}

// Starts grainpress in the background; returns its pid.
inline pid_t spawn_grainpress(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string bin = GP_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int devnull = ::open("/dev/null", 1);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

inline int wait_status(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
}

// Waits until the database holds at least `rows` time-series rows (or 60 s).
inline bool wait_for_rows(const fs::path& db, std::int64_t rows) {
  for (int k = 0; k < 600; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    try {
      if (fs::exists(db) && count(db, "SELECT COUNT(*) FROM timeseries") >= rows) return true;
    } catch (const std::exception&) {
    }
  }
  return false;
}

}  // namespace gp_test
