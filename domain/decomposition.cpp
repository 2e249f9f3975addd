#include "domain/decomposition.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/forces/exact_sum.hpp"
#include "core/forces/forces.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/neighbor/cell_grid.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace {

constexpr int tag_forward = 7301;
constexpr int tag_counts = 7302;
constexpr int tag_exchange = 7303;

// The rank's part of the system, kept with the whole one (System::scratch)
// so that its buffers and the integrator's drift bound survive from call to
// call; refilled from the whole system at the start of every call.
struct DomainPart {
  System sys;                                                  // owned [0, owned), then the ghosts
  std::vector<std::int64_t> key;                               // index in the whole system of each local particle
  std::vector<std::int64_t> partner_key;                       // of each bond entry (rows of the owned particles)
  std::vector<std::pair<std::int64_t, std::uint32_t>> by_key;  // (key, local index), sorted
  std::size_t owned = 0;
  // forward communication: the owned particles each neighbour holds as
  // ghosts, and where the ghosts from each neighbour sit
  std::vector<int> send_to;
  std::vector<std::vector<std::uint32_t>> send_list;
  std::vector<int> recv_from;
  std::vector<std::size_t> recv_at, recv_n;
  std::vector<std::vector<double>> out, in;
  TallySums sums;                  // the owned particles' terms of the last force call
  std::vector<std::int64_t> flat;  // their flat form, summed over the ranks
  DomainStats stats;
};

// A record is doubles: integers (keys, ids, images, counts) are exact in a
// double below 2^53.
struct Writer {
  std::vector<double>& b;
  void put(double x) { b.push_back(x); }
  void put(const Vec3& v) { b.insert(b.end(), {v.x, v.y, v.z}); }
};
struct Reader {
  const double* p;
  double get() { return *p++; }
  std::int64_t integer() { return std::int64_t(*p++); }
  Vec3 vec() {
    const Vec3 v{p[0], p[1], p[2]};
    p += 3;
    return v;
  }
};

class Decomposed {
 public:
  Decomposed(const DomainBackend& backend, System& whole)
      : comm_(backend.comm()), s_(whole), d_(whole.scratch.get<DomainPart>()) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    r_comm_ = communication_distance(whole);
    grid_ = backend.grid_for(whole);
    d_.stats = {};
    d_.stats.grid = grid_;
    d_.stats.r_comm = r_comm_;
    distribute();
  }

  System& local() { return d_.sys; }

  // True when the least-surface grid of the box as it is now (the same
  // box on every rank) is another than this call's: a chosen grid is then
  // chosen afresh between two steps (DomainBackend::run), before the box
  // deforms on until this one no longer fits. None fitting: false (the
  // next build reports the misfit).
  bool another_grid_fits() const {
    try {
      return choose_grid(d_.sys.box, r_comm_, size_) != grid_;
    } catch (const std::runtime_error&) {
      return false;
    }
  }

  // Integrator::setup (verlet::setup, its contact check across the ranks)
  void setup() {
    System& l = d_.sys;
    if (l.forces_current && (!l.effects.contacts || l.contacts.valid())) return;
    if (l.effects.contacts) {
      if (!l.contacts.valid() || l.contacts.s_ref.size() != d_.owned) rebuild();
      else if (l.contacts.rebuild_due(global_max(l.contacts.max_displacement(l.particles, l.box)), l.box)) rebuild();
    }
    forces(false);
    l.forces_current = true;
  }

  // verlet::step with the contact check, ghosts and force call across the ranks
  ForceTally step(Integrator& integ, bool tally) {
    System& l = d_.sys;
    setup();
    const double half = 0.5 * integ.dt / l.model.mass;
    // one reduction: the largest |v|^2 after the kick and whether the drift
    // bound fails to hold on some rank (then every rank runs the exact
    // check; where it holds on all, its state and so the decision are alike
    // on all, being made of these reductions)
    double w[2] = {verlet::kick_drift(l, half, integ.dt), verlet::bound_holds(l, integ) ? 0.0 : 1.0};
    MPI_Allreduce(MPI_IN_PLACE, w, 2, MPI_DOUBLE, MPI_MAX, comm_);
    bool rebuilt = false;
    const bool spared =
        !l.effects.contacts || (w[1] == 0.0 && verlet::check_spared(l, integ, integ.dt * std::sqrt(w[0])));
    if (!spared) {
      ContactList& c = l.contacts;
      ++integ.exact_checks;
      if (!c.valid() || c.s_ref.size() != d_.owned) {
        rebuild();
        verlet::checked(l, integ, 0.0, rebuilt = true);
      } else {
        const double moved = global_max(c.max_displacement(l.particles, l.box));
        rebuilt = c.rebuild_due(moved, l.box);
        if (rebuilt) rebuild();
        verlet::checked(l, integ, moved, rebuilt);
      }
    }
    if (!rebuilt) forward();
    const ForceTally t = forces(tally);
    integ.finish_step(l, half);
    return t;
  }

  // The explosion guard's verdict on the last step, over all ranks.
  bool sound(const ExplosionGuard& guard, const Integrator& integ) {
    // one reduction: the largest |v|^2 and whether any rank saw a non-finite one
    double w[2] = {integ.end_speed.v2_max, integ.end_speed.non_finite ? 1.0 : 0.0};
    MPI_Allreduce(MPI_IN_PLACE, w, 2, MPI_DOUBLE, MPI_MAX, comm_);
    return guard.sound(w[0], w[1] != 0.0, integ.dt);
  }

  // The force call on the owned particles, its tally over the ranks.
  ForceTally forces(bool tally) {
    reference_force_sums(d_.sys, tally, d_.sums);
    return tally ? reduce(d_.sums) : ForceTally{};
  }

  // Every rank's owned particles into the whole system, on every rank.
  void gather();

 private:
  double global_max(double x) {
    MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_DOUBLE, MPI_MAX, comm_);
    return x;
  }

  // Ownership and ghosts on the box as it is now (domain/grid.hpp).
  SubBoxes sub_boxes() const { return SubBoxes(d_.sys.box, grid_, r_comm_); }

  // All ranks throw the same error when one has one.
  void agree(const std::string& error) {
    int first = error.empty() ? INT_MAX : rank_;
    MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, comm_);
    if (first == INT_MAX) return;
    int len = rank_ == first ? int(error.size()) : 0;
    MPI_Bcast(&len, 1, MPI_INT, first, comm_);
    std::string msg(std::size_t(len), ' ');
    if (rank_ == first) msg = error;
    MPI_Bcast(msg.data(), len, MPI_CHAR, first, comm_);
    throw DomainError(msg);
  }

  // out[r] to rank r, for every r; returns what arrived, rank by rank, and
  // the count from each.
  std::vector<double> alltoallv(const std::vector<std::vector<double>>& out, std::vector<int>& counts_in) {
    std::vector<int> counts_out(std::size_t(size_), 0), displ_out(std::size_t(size_), 0),
        displ_in(std::size_t(size_), 0);
    counts_in.assign(std::size_t(size_), 0);
    std::vector<double> flat;
    for (int r = 0; r < size_; ++r) {
      displ_out[r] = int(flat.size());
      counts_out[r] = int(out[r].size());
      flat.insert(flat.end(), out[r].begin(), out[r].end());
    }
    MPI_Alltoall(counts_out.data(), 1, MPI_INT, counts_in.data(), 1, MPI_INT, comm_);
    std::size_t total = 0;
    for (int r = 0; r < size_; ++r) {
      displ_in[r] = int(total);
      total += std::size_t(counts_in[r]);
    }
    std::vector<double> got(total);
    MPI_Alltoallv(flat.data(), counts_out.data(), displ_out.data(), MPI_DOUBLE, got.data(), counts_in.data(),
                  displ_in.data(), MPI_DOUBLE, comm_);
    return got;
  }

  // What alltoallv returns, in the same order, when out[r] is empty for
  // every rank r not in `peers` (sorted): messages to and from the peers
  // alone, so a build costs a rank its neighbours' latency, not the
  // communicator's (the grid's adjacent sub-boxes: ProcessorGrid::adjacent_ranks).
  std::vector<double> exchange(const std::vector<std::vector<double>>& out, std::vector<int>& counts_in,
                               const std::vector<int>& peers) {
    counts_in.assign(std::size_t(size_), 0);
    for (int r = 0; r < size_; ++r)
      if (!out[r].empty() && !std::binary_search(peers.begin(), peers.end(), r))
        throw std::logic_error("domain decomposition: rank " + std::to_string(rank_) + " has data for rank " +
                               std::to_string(r) + ", which is not a neighbour");
    const std::size_t np = peers.size();
    std::vector<int> n_out(np), n_in(np, 0);
    std::vector<MPI_Request> req;
    req.reserve(2 * np);
    for (std::size_t q = 0; q < np; ++q) {
      n_out[q] = int(out[peers[q]].size());
      req.emplace_back();
      MPI_Irecv(&n_in[q], 1, MPI_INT, peers[q], tag_counts, comm_, &req.back());
      req.emplace_back();
      MPI_Isend(&n_out[q], 1, MPI_INT, peers[q], tag_counts, comm_, &req.back());
    }
    MPI_Waitall(int(req.size()), req.data(), MPI_STATUSES_IGNORE);
    req.clear();
    std::size_t total = 0;
    for (int n : n_in) total += std::size_t(n);
    std::vector<double> got(total);
    std::size_t at = 0;
    for (std::size_t q = 0; q < np; ++q) {
      counts_in[peers[q]] = n_in[q];
      if (n_in[q] > 0) {
        req.emplace_back();
        MPI_Irecv(got.data() + at, n_in[q], MPI_DOUBLE, peers[q], tag_exchange, comm_, &req.back());
      }
      at += std::size_t(n_in[q]);
      if (n_out[q] > 0) {
        req.emplace_back();
        MPI_Isend(out[peers[q]].data(), n_out[q], MPI_DOUBLE, peers[q], tag_exchange, comm_, &req.back());
      }
    }
    MPI_Waitall(int(req.size()), req.data(), MPI_STATUSES_IGNORE);
    return got;
  }

  bool tracks_nonaffine() const { return !s_.nonaffine.empty(); }

  // One particle of `from` as a record, what distribution and migration
  // carry: its key, id, type, grain, x, v, f, image, [non-affine], and its
  // bond row as (partner key, r0, e_p, activated); `partner_keys` holds the
  // whole system's index of each bond entry's partner.
  template <class PartnerKey>
  void put_record(const System& from, std::size_t i, std::int64_t key, const PartnerKey* partner_keys,
                  std::vector<double>& b) const {
    const Particles& p = from.particles;
    const Bonds& bo = from.bonds;
    Writer w{b};
    w.put(double(key));
    w.put(double(p.id[i]));
    w.put(p.type[i]);
    w.put(p.grain[i]);
    w.put(p.x[i]);
    w.put(p.v[i]);
    w.put(p.f[i]);
    for (int k = 0; k < 3; ++k) w.put(p.image[i][k]);
    if (tracks_nonaffine()) w.put(from.nonaffine[i]);
    const std::size_t b0 = bo.offset.empty() ? 0 : bo.offset[i], b1 = bo.offset.empty() ? 0 : bo.offset[i + 1];
    w.put(double(b1 - b0));
    for (std::size_t k = b0; k < b1; ++k) {
      w.put(double(partner_keys[k]));
      w.put(bo.r0[k]);
      w.put(bo.e_p[k]);
      w.put(bo.activated[k]);
    }
  }
  void put_owned(std::size_t i, std::vector<double>& b) const {
    put_record(d_.sys, i, d_.key[i], d_.partner_key.data(), b);
  }

  // The owned particles from records, in increasing key; no ghosts yet.
  void set_owned(std::vector<const double*> records) {
    std::sort(records.begin(), records.end(), [](const double* a, const double* b) { return a[0] < b[0]; });
    const std::size_t n = records.size();
    Particles& p = d_.sys.particles;
    Bonds& bo = d_.sys.bonds;
    p.id.resize(n);
    p.type.resize(n);
    p.grain.resize(n);
    p.x.resize(n);
    p.v.resize(n);
    p.f.resize(n);
    p.image.resize(n);
    d_.key.resize(n);
    if (tracks_nonaffine()) d_.sys.nonaffine.resize(n);
    else d_.sys.nonaffine.clear();
    bo = Bonds{};
    d_.partner_key.clear();
    bo.offset.assign(1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      Reader r{records[i]};
      d_.key[i] = r.integer();
      p.id[i] = r.integer();
      p.type[i] = std::int32_t(r.integer());
      p.grain[i] = std::int32_t(r.integer());
      p.x[i] = r.vec();
      p.v[i] = r.vec();
      p.f[i] = r.vec();
      for (int k = 0; k < 3; ++k) p.image[i][k] = int(r.integer());
      if (tracks_nonaffine()) d_.sys.nonaffine[i] = r.vec();
      const std::size_t nb = std::size_t(r.integer());
      for (std::size_t q = 0; q < nb; ++q) {
        d_.partner_key.push_back(r.integer());
        bo.r0.push_back(r.get());
        bo.e_p.push_back(r.get());
        bo.activated.push_back(std::uint8_t(r.get()));
      }
      bo.offset.push_back(std::uint32_t(d_.partner_key.size()));
    }
    bo.partner.resize(d_.partner_key.size());
    p.n_local = n;
    p.n_ghost = 0;
    d_.owned = n;
  }

  // The whole system's particles this rank owns, its ghosts, its bond and
  // contact rows.
  void distribute() {
    System& l = d_.sys;
    const System& s = s_;
    l.box = s.box;
    l.model = s.model;
    l.effects = s.effects;
    l.step = s.step;
    l.time = s.time;
    l.step_origin = s.step_origin;
    l.time_origin = s.time_origin;
    l.clock_dt = s.clock_dt;
    l.forces_current = s.forces_current;
    l.watch_bond_strain = s.watch_bond_strain;
    l.watched_bond_strain = s.watched_bond_strain;
    l.contacts.cutoff = s.contacts.cutoff;
    l.contacts.skin = s.contacts.skin;
    builds_before_ = s.contacts.builds;
    l.contacts.builds = 0;
    l.contacts.build_seconds = 0.0;
    // the particles of this sub-box, as records
    const Particles& p = s.particles;
    const SubBoxes sub = sub_boxes();
    std::vector<double> buf;
    std::vector<std::size_t> at;
    for (std::size_t g = 0; g < s.size(); ++g) {
      if (sub.owner(p.x[g]) != rank_) continue;
      at.push_back(buf.size());
      put_record(s, g, std::int64_t(g), s.bonds.partner.data(), buf);
    }
    std::vector<const double*> records;
    for (std::size_t a : at) records.push_back(buf.data() + a);
    set_owned(records);
    exchange_ghosts();
    // the contact rows of the whole system, each partner found among the
    // local particles (the communication distance covers the list's reach
    // and a skin of drift)
    ContactList& c = l.contacts;
    if (s.effects.contacts && s.contacts.valid() && s.contacts.s_ref.size() == s.size()) {
      c.offset.assign(1, 0);
      c.entries.clear();
      c.s_ref.resize(d_.owned);
      std::string error;
      for (std::size_t i = 0; i < d_.owned; ++i) {
        const std::size_t g = std::size_t(d_.key[i]);
        c.s_ref[i] = s.contacts.s_ref[g];
        for (std::uint32_t k = s.contacts.offset[g]; k < s.contacts.offset[g + 1]; ++k) {
          ContactEntry e = s.contacts.entries[k];
          const std::int64_t j = local_of(e.j);
          if (j < 0 && error.empty())
            error = "domain decomposition: the contact of particles " + std::to_string(p.id[g]) + " and " +
                    std::to_string(p.id[e.j]) + " reaches beyond the communication distance " +
                    std::to_string(r_comm_) + " d";
          e.j = std::uint32_t(std::max<std::int64_t>(j, 0));
          c.entries.push_back(e);
        }
        c.offset.push_back(std::uint32_t(c.entries.size()));
      }
      c.box_ref = s.contacts.box_ref;
      c.generation = ContactList::next_generation();
      agree(error);
    } else {
      c.invalidate();
    }
  }

  std::int64_t local_of(std::int64_t key) const {
    auto it = std::lower_bound(d_.by_key.begin(), d_.by_key.end(), std::make_pair(key, std::uint32_t(0)));
    return it != d_.by_key.end() && it->first == key ? std::int64_t(it->second) : -1;
  }

  // Drops the ghosts, sends each owned particle to the ranks within the
  // communication distance of it, appends what arrives as the ghosts and
  // finds every bond partner among the local particles.
  void exchange_ghosts() {
    System& l = d_.sys;
    Particles& p = l.particles;
    const std::size_t n = d_.owned;
    if (!grid_misfit(l.box, r_comm_, grid_).empty())
      throw DomainError("domain decomposition at step " + std::to_string(l.step) + ": " +
                        grid_misfit(l.box, r_comm_, grid_));
    std::vector<std::vector<double>> out(static_cast<std::size_t>(size_));
    d_.send_list.assign(std::size_t(size_), {});
    std::vector<int> dest;
    const SubBoxes sub = sub_boxes();
    for (std::size_t i = 0; i < n; ++i) {
      sub.ghost_ranks(p.x[i], dest);
      for (int r : dest) {
        Writer wr{out[r]};
        wr.put(double(d_.key[i]));
        wr.put(p.x[i]);
        wr.put(p.v[i]);
        d_.send_list[r].push_back(std::uint32_t(i));
      }
    }
    std::vector<int> counts;
    const std::vector<double> got = exchange(out, counts, grid_.adjacent_ranks(rank_));
    const std::size_t ng = got.size() / 7;
    p.id.resize(n + ng);
    p.type.resize(n + ng);
    p.grain.resize(n + ng);
    p.x.resize(n + ng);
    p.v.resize(n + ng);
    p.f.resize(n + ng);
    p.image.resize(n + ng);
    d_.key.resize(n + ng);
    for (std::size_t q = 0; q < ng; ++q) {
      Reader r{got.data() + 7 * q};
      const std::size_t i = n + q;
      d_.key[i] = r.integer();
      p.x[i] = r.vec();
      p.v[i] = r.vec();
      p.id[i] = s_.particles.id[std::size_t(d_.key[i])];
      p.type[i] = 1;
      p.grain[i] = 0;
      p.f[i] = {};
      p.image[i] = {0, 0, 0};
    }
    p.n_ghost = ng;
    // the forward plan
    d_.send_to.clear();
    d_.recv_from.clear();
    d_.recv_at.clear();
    d_.recv_n.clear();
    std::size_t at = n;
    for (int r = 0; r < size_; ++r) {
      if (!d_.send_list[r].empty()) d_.send_to.push_back(r);
      if (counts[r] > 0) {
        d_.recv_from.push_back(r);
        d_.recv_at.push_back(at);
        d_.recv_n.push_back(std::size_t(counts[r]) / 7);
        at += std::size_t(counts[r]) / 7;
      }
    }
    d_.by_key.resize(n + ng);
    for (std::size_t i = 0; i < n + ng; ++i) d_.by_key[i] = {d_.key[i], std::uint32_t(i)};
    std::sort(d_.by_key.begin(), d_.by_key.end());
    for (std::size_t i = 1; i < d_.by_key.size(); ++i)
      if (d_.by_key[i].first == d_.by_key[i - 1].first)
        throw std::logic_error("domain decomposition: particle " + std::to_string(d_.by_key[i].first) +
                               " twice on rank " + std::to_string(rank_));
    // every bond's partner among the local particles
    Bonds& bo = l.bonds;
    std::string error;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = bo.offset[i]; k < bo.offset[i + 1]; ++k) {
        const std::int64_t j = local_of(d_.partner_key[k]);
        if (j < 0 && error.empty()) {
          std::ostringstream o;
          o << "domain decomposition at step " << l.step << ": the bond between particles " << p.id[i] << " and "
            << s_.particles.id[std::size_t(d_.partner_key[k])] << " has outgrown the communication distance " << r_comm_
            << " d (the longest bond or the contact range at the start of this stretch of steps, plus "
            << "two skins: its partner is no longer within it of the sub-box of rank " << rank_ << " of grid "
            << grid_.text() << "); a larger --skin raises it";
          error = o.str();
        }
        bo.partner[k] = std::uint32_t(std::max<std::int64_t>(j, 0));
      }
    agree(error);
    d_.stats.owned = n;
    d_.stats.ghosts = ng;
  }

  // Positions and velocities of the ghosts from their owners.
  void forward() {
    Particles& p = d_.sys.particles;
    std::vector<MPI_Request> req;
    req.reserve(d_.send_to.size() + d_.recv_from.size());
    d_.in.resize(d_.recv_from.size());
    d_.out.resize(d_.send_to.size());
    for (std::size_t q = 0; q < d_.recv_from.size(); ++q) {
      d_.in[q].resize(6 * d_.recv_n[q]);
      req.emplace_back();
      MPI_Irecv(d_.in[q].data(), int(d_.in[q].size()), MPI_DOUBLE, d_.recv_from[q], tag_forward, comm_, &req.back());
    }
    for (std::size_t q = 0; q < d_.send_to.size(); ++q) {
      const auto& list = d_.send_list[d_.send_to[q]];
      std::vector<double>& b = d_.out[q];
      b.resize(6 * list.size());
      for (std::size_t m = 0; m < list.size(); ++m) {
        const Vec3& x = p.x[list[m]];
        const Vec3& v = p.v[list[m]];
        double* o = b.data() + 6 * m;
        o[0] = x.x;
        o[1] = x.y;
        o[2] = x.z;
        o[3] = v.x;
        o[4] = v.y;
        o[5] = v.z;
      }
      d_.stats.forward_bytes += b.size() * sizeof(double);
      req.emplace_back();
      MPI_Isend(b.data(), int(b.size()), MPI_DOUBLE, d_.send_to[q], tag_forward, comm_, &req.back());
    }
    MPI_Waitall(int(req.size()), req.data(), MPI_STATUSES_IGNORE);
    for (std::size_t q = 0; q < d_.recv_from.size(); ++q) {
      const double* b = d_.in[q].data();
      for (std::size_t m = 0; m < d_.recv_n[q]; ++m, b += 6) {
        const std::size_t i = d_.recv_at[q] + m;
        p.x[i] = {b[0], b[1], b[2]};
        p.v[i] = {b[3], b[4], b[5]};
      }
    }
  }

  // A contact-list build across the ranks: wrap, migrate, ghosts, rows.
  void rebuild() {
    System& l = d_.sys;
    Particles& p = l.particles;
    l.contacts.cutoff = l.model.d;  // as the one-process build sets it
    for (std::size_t i = 0; i < d_.owned; ++i) l.box.wrap(p.x[i], p.image[i]);
    std::vector<std::vector<double>> out(static_cast<std::size_t>(size_));
    std::vector<double> stay;
    std::vector<std::size_t> stay_at;
    const SubBoxes sub = sub_boxes();
    const std::vector<int> peers = grid_.adjacent_ranks(rank_);
    int far = 0;  // a particle for a rank that is not a neighbour (a box flip moves many)
    for (std::size_t i = 0; i < d_.owned; ++i) {
      const int r = sub.owner(p.x[i]);
      if (r == rank_) {
        stay_at.push_back(stay.size());
        put_owned(i, stay);
      } else {
        put_owned(i, out[r]);
        far |= !std::binary_search(peers.begin(), peers.end(), r);
      }
    }
    MPI_Allreduce(MPI_IN_PLACE, &far, 1, MPI_INT, MPI_MAX, comm_);
    std::vector<int> counts;
    const std::vector<double> got = far ? alltoallv(out, counts) : exchange(out, counts, peers);
    d_.stats.far_migrations += far;
    std::vector<const double*> records;
    for (std::size_t a : stay_at) records.push_back(stay.data() + a);
    const std::size_t kept = records.size();
    // walk the arrivals record by record (their length is in them)
    for (const double* q = got.data(); q < got.data() + got.size();) {
      records.push_back(q);
      std::size_t len = 16 + (tracks_nonaffine() ? 3 : 0);
      const std::size_t nb = std::size_t(q[len]);
      q += len + 1 + 4 * nb;
    }
    d_.stats.arrived += records.size() - kept;
    set_owned(records);
    exchange_ghosts();
    build_rows();
    ++d_.stats.builds;
  }

  // The contact rows of the owned particles, from the cell grid and stencil
  // of the one-process build (ContactList::build) over owned and ghosts.
  void build_rows() {
    System& l = d_.sys;
    const Particles& p = l.particles;
    ContactList& c = l.contacts;
    const auto t0 = MPI_Wtime();
    const Box& box = l.box;
    const std::size_t n = d_.owned, nall = p.x.size();
    const double reach = c.cutoff + c.skin, reach2 = reach * reach;
    const CellGrid g(box, reach);
    std::vector<std::uint32_t> cell(nall), start(g.cells() + 1, 0), order(nall);
    c.s_ref.resize(n);
    for (std::size_t i = 0; i < nall; ++i) {
      const Vec3 s = box.to_fractional(p.x[i]);
      if (i < n) c.s_ref[i] = s;
      cell[i] = std::uint32_t(g.index_of(s));
      ++start[cell[i] + 1];
    }
    for (std::size_t k = 0; k < g.cells(); ++k) start[k + 1] += start[k];
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::size_t i = 0; i < nall; ++i) order[fill[cell[i]]++] = std::uint32_t(i);
    }
    const Bonds& bo = l.bonds;
    c.offset.assign(1, 0);
    c.entries.clear();
    std::vector<ContactEntry> row;
    for (std::size_t i = 0; i < n; ++i) {
      row.clear();
      const auto pk0 = d_.partner_key.begin() + bo.offset[i], pk1 = d_.partner_key.begin() + bo.offset[i + 1];
      // the stencil of cells and the periodic images they stand for
      g.for_each_stencil_cell(cell[i], box, [&](std::size_t cc, int wx, int wy, int wz, const Vec3& shift) {
        for (std::uint32_t q = start[cc]; q < start[cc + 1]; ++q) {
          const std::uint32_t j = order[q];
          if (j == i && wx == 0 && wy == 0 && wz == 0) continue;
          const Vec3 d = (p.x[j] - p.x[i]) + shift;
          if (norm2(d) >= reach2) continue;
          if (std::binary_search(pk0, pk1, d_.key[j])) continue;  // bonded
          row.push_back({j, std::int8_t(wx), std::int8_t(wy), std::int8_t(wz)});
        }
      });
      // (partner key, image): ContactList's (partner index, image)
      std::sort(row.begin(), row.end(), [&](const ContactEntry& a, const ContactEntry& b) {
        if (a.j != b.j) return d_.key[a.j] < d_.key[b.j];
        if (a.iz != b.iz) return a.iz < b.iz;
        if (a.iy != b.iy) return a.iy < b.iy;
        return a.ix < b.ix;
      });
      c.entries.insert(c.entries.end(), row.begin(), row.end());
      c.offset.push_back(std::uint32_t(c.entries.size()));
    }
    c.box_ref = box;
    ++c.builds;
    c.generation = ContactList::next_generation();
    c.build_seconds += MPI_Wtime() - t0;
  }

  // The tally over the ranks: the owned particles' exact sums added limb
  // by limb (integers: exact, in any order) and rounded once, so every
  // total is the one process's whatever the split; the largest bond strain
  // by a maximum.
  ForceTally reduce(const TallySums& t) {
    std::vector<std::int64_t>& flat = d_.flat;
    flat.resize(TallySums::flat_words);
    t.to_flat(flat.data());
    MPI_Allreduce(MPI_IN_PLACE, flat.data(), int(flat.size()), MPI_INT64_T, MPI_SUM, comm_);
    ForceTally out = TallySums::from_flat(flat.data()).value();
    out.max_bond_strain = global_max(t.max_bond_strain);
    return out;
  }

  MPI_Comm comm_;
  System& s_;
  DomainPart& d_;
  int rank_ = 0, size_ = 1;
  ProcessorGrid grid_;
  double r_comm_ = 0.0;
  std::uint64_t builds_before_ = 0;
};

void Decomposed::gather() {
  System& l = d_.sys;
  System& s = s_;
  const Particles& p = l.particles;
  const bool contacts = l.contacts.valid();
  const bool na = tracks_nonaffine();
  // per owned particle: key, x, v, f, image, [nonaffine], the e_p and
  // activated of its row, [s_ref, its contact row as (partner key, image)]
  std::vector<double> b;
  Writer w{b};
  for (std::size_t i = 0; i < d_.owned; ++i) {
    w.put(double(d_.key[i]));
    w.put(p.x[i]);
    w.put(p.v[i]);
    w.put(p.f[i]);
    for (int k = 0; k < 3; ++k) w.put(p.image[i][k]);
    if (na) w.put(l.nonaffine[i]);
    for (std::size_t k = l.bonds.offset[i]; k < l.bonds.offset[i + 1]; ++k) {
      w.put(l.bonds.e_p[k]);
      w.put(l.bonds.activated[k]);
    }
    if (contacts) {
      w.put(l.contacts.s_ref[i]);
      w.put(double(l.contacts.offset[i + 1] - l.contacts.offset[i]));
      for (std::uint32_t k = l.contacts.offset[i]; k < l.contacts.offset[i + 1]; ++k) {
        const ContactEntry& e = l.contacts.entries[k];
        w.put(double(d_.key[e.j]));
        w.put(e.ix);
        w.put(e.iy);
        w.put(e.iz);
      }
    }
  }
  int mine = int(b.size());
  std::vector<int> counts(static_cast<std::size_t>(size_)), displ(static_cast<std::size_t>(size_), 0);
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  std::size_t total = 0;
  for (int r = 0; r < size_; ++r) {
    displ[r] = int(total);
    total += std::size_t(counts[r]);
  }
  std::vector<double> all(total);
  MPI_Allgatherv(b.data(), mine, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE, comm_);
  // into the whole system
  Particles& q = s.particles;
  const std::size_t n = s.size();
  std::vector<const double*> rows(n, nullptr);
  std::vector<std::uint32_t> ncontacts(n, 0);
  for (Reader r{all.data()}; r.p < all.data() + all.size();) {
    const std::size_t g = std::size_t(r.integer());
    q.x[g] = r.vec();
    q.v[g] = r.vec();
    q.f[g] = r.vec();
    for (int k = 0; k < 3; ++k) q.image[g][k] = int(r.integer());
    if (na) s.nonaffine[g] = r.vec();
    if (!s.bonds.empty())
      for (std::size_t k = s.bonds.row_begin(g); k < s.bonds.row_end(g); ++k) {
        s.bonds.e_p[k] = r.get();
        s.bonds.activated[k] = std::uint8_t(r.get());
      }
    if (contacts) {
      rows[g] = r.p;
      r.p += 3;
      ncontacts[g] = std::uint32_t(r.integer());
      r.p += 4 * std::size_t(ncontacts[g]);
    }
  }
  if (s.bonds.half_valid()) {
    BondHalfList& h = s.bonds.half;
    for (std::size_t k = 0; k < h.e_p.size(); ++k) h.e_p[k] = s.bonds.e_p[h.upper[k]];
  }
  ContactList& c = s.contacts;
  if (contacts) {
    c.offset.assign(n + 1, 0);
    for (std::size_t g = 0; g < n; ++g) c.offset[g + 1] = c.offset[g] + ncontacts[g];
    c.entries.resize(c.offset[n]);
    c.s_ref.resize(n);
    for (std::size_t g = 0; g < n; ++g) {
      Reader r{rows[g]};
      c.s_ref[g] = r.vec();
      r.get();
      for (std::uint32_t k = c.offset[g]; k < c.offset[g + 1]; ++k) {
        ContactEntry& e = c.entries[k];
        e.j = std::uint32_t(r.integer());
        e.ix = std::int8_t(r.integer());
        e.iy = std::int8_t(r.integer());
        e.iz = std::int8_t(r.integer());
        e.pad = 0;
      }
    }
    c.box_ref = l.contacts.box_ref;
    c.cutoff = l.contacts.cutoff;
    c.generation = ContactList::next_generation();
  } else if (s.effects.contacts) {
    c.invalidate();
  }
  c.builds = builds_before_ + l.contacts.builds;
  double secs = l.contacts.build_seconds;
  MPI_Allreduce(MPI_IN_PLACE, &secs, 1, MPI_DOUBLE, MPI_MAX, comm_);
  c.build_seconds += secs;
  s.box = l.box;
  s.step = l.step;
  s.time = l.time;
  s.step_origin = l.step_origin;
  s.time_origin = l.time_origin;
  s.clock_dt = l.clock_dt;
  s.forces_current = l.forces_current;
  s.watched_bond_strain = global_max(l.watched_bond_strain);
  d_.stats.owned = d_.owned;
}

}  // namespace

DomainBackend::DomainBackend(MPI_Comm comm, std::optional<ProcessorGrid> grid) : comm_(comm), grid_(grid) {}

ProcessorGrid DomainBackend::grid_for(const System& s) const {
  int size = 1;
  MPI_Comm_size(comm_, &size);
  const double r_comm = communication_distance(s);
  if (!grid_) {
    try {
      return choose_grid(s.box, r_comm, size);
    } catch (const std::runtime_error& e) {
      throw DomainError(e.what());
    }
  }
  if (grid_->ranks() != size)
    throw DomainError("grid " + grid_->text() + " has " + std::to_string(grid_->ranks()) + " sub-boxes for " +
                      std::to_string(size) + " ranks");
  const std::string misfit = grid_misfit(s.box, r_comm, *grid_);
  if (!misfit.empty()) throw DomainError(misfit);
  return *grid_;
}

namespace {
// The clock's origin moves when the timestep changes (verlet::setup).
void set_clock(System& s, const Integrator& integ) {
  if (s.clock_dt != integ.dt) {
    s.step_origin = s.step;
    s.time_origin = s.time;
    s.clock_dt = integ.dt;
  }
}
}  // namespace

ForceTally DomainBackend::forces(System& s, bool tally) const {
  Decomposed d(*this, s);
  if (s.effects.contacts && !d.local().contacts.valid())
    throw std::logic_error("compute_forces: contact list not built");
  const ForceTally t = d.forces(tally);
  d.gather();
  return t;
}

void DomainBackend::setup(System& s, Integrator& integ) const {
  set_clock(s, integ);
  if (s.forces_current && (!s.effects.contacts || s.contacts.valid())) return;
  Decomposed d(*this, s);
  d.setup();
  d.gather();
}

ForceTally DomainBackend::step(System& s, Integrator& integ, bool tally) const {
  set_clock(s, integ);
  Decomposed d(*this, s);
  const ForceTally t = d.step(integ, tally);
  d.gather();
  return t;
}

ForceTally DomainBackend::run(System& s, Integrator& integ, std::int64_t steps, const ExplosionGuard* guard) const {
  set_clock(s, integ);
  std::optional<Decomposed> d(std::in_place, *this, s);
  ForceTally t;
  DomainStats so_far;  // the counts of the call's earlier grids
  for (std::int64_t k = 0; k < steps; ++k) {
    if (!grid_ && k > 0 && d->another_grid_fits()) {
      // a call boundary between two steps (the bits do not see it): gather
      // the whole system and distribute it again over the new grid
      d->gather();
      const DomainStats& st = *domain_stats(s);
      so_far.builds += st.builds;
      so_far.arrived += st.arrived;
      so_far.forward_bytes += st.forward_bytes;
      so_far.far_migrations += st.far_migrations;
      d.reset();
      d.emplace(*this, s);
    }
    t = d->step(integ, k + 1 == steps && integ.tally_last);
    if (guard && !d->sound(*guard, integ)) {
      // the diagnosis from the whole state, the same on every rank
      d->gather();
      guard->require_stable(s, integ);
      return t;
    }
  }
  d->gather();
  DomainPart& part = s.scratch.get<DomainPart>();
  part.stats.builds += so_far.builds;
  part.stats.arrived += so_far.arrived;
  part.stats.forward_bytes += so_far.forward_bytes;
  part.stats.far_migrations += so_far.far_migrations;
  return t;
}

const DomainStats* domain_stats(const System& s) {
  const DomainPart* d = s.scratch.find<DomainPart>();
  return d ? &d->stats : nullptr;
}

}  // namespace gp
