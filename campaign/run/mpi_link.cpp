#include "campaign/run/mpi_link.hpp"

#include <mpi.h>
#include <time.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace gp::run {

namespace {

enum Op : std::uint8_t {
  op_ts = 1,
  op_rewind,
  op_ckpt,
  op_bad,
  op_meas,
  op_hist,
  op_log,
  op_release,
  op_share,
  op_artifact,
  op_unartifact
};

struct Writer {
  std::vector<char> b;
  template <class T>
  Writer& pod(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    b.insert(b.end(), p, p + sizeof(T));
    return *this;
  }
  Writer& str(const std::string& s) {
    pod(std::uint64_t(s.size()));
    b.insert(b.end(), s.begin(), s.end());
    return *this;
  }
  Writer& opt(const std::optional<std::int64_t>& v) {
    pod(std::uint8_t(v.has_value()));
    return pod(v.value_or(0));
  }
};

struct Reader {
  const std::vector<char>& b;
  std::size_t at = 0;
  template <class T>
  T pod() {
    if (at + sizeof(T) > b.size()) throw std::runtime_error("MPI message truncated");
    T v;
    std::memcpy(&v, b.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    if (at + n > b.size()) throw std::runtime_error("MPI message truncated");
    std::string s(b.data() + at, n);
    at += n;
    return s;
  }
  std::optional<std::int64_t> opt() {
    const bool has = pod<std::uint8_t>() != 0;
    const auto v = pod<std::int64_t>();
    return has ? std::optional<std::int64_t>(v) : std::nullopt;
  }
};

}  // namespace

namespace {
MPI_Comm to_zero = MPI_COMM_WORLD, from_zero = MPI_COMM_WORLD;  // set_link
// The communicator of a message: to rank 0 (ready, sink, done) or from it.
MPI_Comm comm_of(int tag) { return tag == tag_ready || tag == tag_sink || tag == tag_done ? to_zero : from_zero; }
}  // namespace

void set_link(MPI_Comm to_rank0, MPI_Comm from_rank0) {
  to_zero = to_rank0;
  from_zero = from_rank0;
}

void mpi_send(int dest, int tag, const std::vector<char>& bytes) {
  MPI_Send(bytes.data(), int(bytes.size()), MPI_BYTE, dest, tag, comm_of(tag));
}
void mpi_send(int dest, int tag, const std::string& s) { mpi_send(dest, tag, std::vector<char>(s.begin(), s.end())); }

namespace {

// MPI_Probe without spinning a core. Open MPI's blocking calls poll the
// network in a loop (yielding at most, under --oversubscribe), so rank 0,
// which waits for messages for the whole run, and an idle worker each kept
// a core busy doing nothing. Here: MPI_Iprobe, then a sleep that doubles
// from 10 us up to 2 ms while nothing comes, so a reply that arrives at once
// is seen within microseconds and a long wait costs a few hundred wake-ups
// a second. A signal cuts a sleep short (EINTR): nothing else to do, since
// the run's stop is carried by the messages (signals.hpp, runner.cpp).
MPI_Status wait_for_message(int source, int tag, MPI_Comm comm) {
  constexpr long first_ns = 10'000, longest_ns = 2'000'000;
  MPI_Status st;
  long pause_ns = first_ns;
  for (;;) {
    int flag = 0;
    MPI_Iprobe(source, tag, comm, &flag, &st);
    if (flag) return st;
    const timespec ts{0, pause_ns};
    ::nanosleep(&ts, nullptr);
    pause_ns = std::min(2 * pause_ns, longest_ns);
  }
}

}  // namespace

std::vector<char> mpi_recv(int source, int tag, int* from, int* got_tag) {
  // any tag: rank 0's scheduler receives from any rank, a worker from rank 0
  const MPI_Comm comm = tag >= 0 ? comm_of(tag) : source < 0 ? to_zero : from_zero;
  const MPI_Status st = wait_for_message(source < 0 ? MPI_ANY_SOURCE : source, tag < 0 ? MPI_ANY_TAG : tag, comm);
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  std::vector<char> b(static_cast<std::size_t>(n));
  MPI_Recv(b.data(), n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, comm, MPI_STATUS_IGNORE);
  if (from) *from = st.MPI_SOURCE;
  if (got_tag) *got_tag = st.MPI_TAG;
  return b;
}

void MpiSink::call(const std::vector<char>& msg) {
  mpi_send(0, tag_sink, msg);
  const std::vector<char> ack = mpi_recv(0, tag_ack);
  if (!ack.empty()) throw std::runtime_error("rank 0 could not store results: " + std::string(ack.begin(), ack.end()));
}

void MpiSink::append_timeseries(const std::string& job, std::span<const store::TimeseriesRow> rows) {
  if (rows.empty()) return;
  Writer w;
  w.pod(op_ts).str(job).pod(std::uint64_t(rows.size()));
  for (const store::TimeseriesRow& r : rows) {
    w.pod(r.step).pod(r.time).pod(r.strain).pod(r.phi).pod(r.pressure);
    for (double p : r.p) w.pod(p);
    w.pod(r.e_kinetic).pod(r.e_bond).pod(r.e_contact).pod(r.contacts).pod(r.frac_plastic).pod(r.max_strain);
    w.pod(r.phi_err).pod(r.phi_points).pod(r.rate);
  }
  call(w.b);
}
void MpiSink::rewind_job(const std::string& job, std::int64_t step) {
  Writer w;
  call(w.pod(op_rewind).str(job).pod(step).b);
}
void MpiSink::insert_checkpoint(const store::CheckpointRow& c) {
  Writer w;
  call(w.pod(op_ckpt)
           .str(c.job_id)
           .pod(c.step)
           .pod(c.time)
           .pod(c.strain)
           .pod(c.max_strain)
           .str(c.path)
           .pod(std::uint8_t(c.checksum_ok))
           .b);
}
void MpiSink::mark_checkpoint_bad(const std::string& job, std::int64_t step) {
  Writer w;
  call(w.pod(op_bad).str(job).pod(step).b);
}
void MpiSink::insert_measurement(const store::MeasurementRow& m) {
  Writer w;
  w.pod(op_meas).str(m.job_id).pod(m.target_phi).opt(m.step).pod(m.strain).pod(m.phi).pod(m.phi_err).opt(m.phi_points);
  w.pod(m.pressure).pod(m.K_P).pod(m.K_P_err).pod(m.G_P).pod(m.G_P_err).pod(m.nu_P).pod(m.nu_P_err);
  w.pod(m.frac_plastic).pod(m.mean_strain).pod(m.rms_strain).pod(m.max_strain);
  call(w.b);
}
void MpiSink::insert_histogram(const store::HistogramRow& h) {
  Writer w;
  w.pod(op_hist).str(h.job_id).pod(h.target_phi).pod(int(h.kind)).pod(std::uint64_t(h.edges.size()));
  for (double e : h.edges) w.pod(e);
  w.pod(std::uint64_t(h.counts.size()));
  for (std::int64_t c : h.counts) w.pod(c);
  call(w.b);
}
void MpiSink::log_event(store::Level level, const std::string& message, const std::string& job) {
  Writer w;
  call(w.pod(op_log).pod(int(level)).str(message).str(job).b);
}

void MpiSink::release_branch(const std::string& branch, const std::string& trunk, std::int64_t step) {
  Writer w;
  call(w.pod(op_release).str(branch).str(trunk).pod(step).b);
}
void MpiSink::share_trunk_rows(const std::string& trunk, const std::string& branch, std::int64_t step) {
  Writer w;
  call(w.pod(op_share).str(trunk).str(branch).pod(step).b);
}

std::vector<char> encode_insert_artifact(const store::ArtifactRow& a) {
  Writer w;
  return w.pod(op_artifact)
      .pod(int(a.kind))
      .str(a.job_id)
      .pod(a.target_phi)
      .opt(a.step)
      .str(a.path)
      .pod(a.size)
      .str(a.checksum)
      .b;
}
std::vector<char> encode_remove_artifact(const std::string& path) {
  Writer w;
  return w.pod(op_unartifact).str(path).b;
}
void MpiSink::insert_artifact(const store::ArtifactRow& a) { call(encode_insert_artifact(a)); }
void MpiSink::remove_artifact(const std::string& path) { call(encode_remove_artifact(path)); }

void apply_sink_call(const std::vector<char>& msg, ResultSink& local) {
  Reader r{msg};
  switch (r.pod<std::uint8_t>()) {
    case op_ts: {
      const std::string job = r.str();
      std::vector<store::TimeseriesRow> rows(r.pod<std::uint64_t>());
      for (store::TimeseriesRow& t : rows) {
        t.step = r.pod<std::int64_t>();
        t.time = r.pod<double>();
        t.strain = r.pod<double>();
        t.phi = r.pod<double>();
        t.pressure = r.pod<double>();
        for (double& p : t.p) p = r.pod<double>();
        t.e_kinetic = r.pod<double>();
        t.e_bond = r.pod<double>();
        t.e_contact = r.pod<double>();
        t.contacts = r.pod<std::int64_t>();
        t.frac_plastic = r.pod<double>();
        t.max_strain = r.pod<double>();
        t.phi_err = r.pod<double>();
        t.phi_points = r.pod<std::int64_t>();
        t.rate = r.pod<double>();
      }
      local.append_timeseries(job, rows);
      return;
    }
    case op_rewind: {
      const std::string job = r.str();
      local.rewind_job(job, r.pod<std::int64_t>());
      return;
    }
    case op_ckpt: {
      store::CheckpointRow c;
      c.job_id = r.str();
      c.step = r.pod<std::int64_t>();
      c.time = r.pod<double>();
      c.strain = r.pod<double>();
      c.max_strain = r.pod<double>();
      c.path = r.str();
      c.checksum_ok = r.pod<std::uint8_t>() != 0;
      local.insert_checkpoint(c);
      return;
    }
    case op_bad: {
      const std::string job = r.str();
      local.mark_checkpoint_bad(job, r.pod<std::int64_t>());
      return;
    }
    case op_meas: {
      store::MeasurementRow m;
      m.job_id = r.str();
      m.target_phi = r.pod<double>();
      m.step = r.opt();
      m.strain = r.pod<double>();
      m.phi = r.pod<double>();
      m.phi_err = r.pod<double>();
      m.phi_points = r.opt();
      for (double* p : {&m.pressure, &m.K_P, &m.K_P_err, &m.G_P, &m.G_P_err, &m.nu_P, &m.nu_P_err, &m.frac_plastic,
                        &m.mean_strain, &m.rms_strain, &m.max_strain})
        *p = r.pod<double>();
      local.insert_measurement(m);
      return;
    }
    case op_hist: {
      store::HistogramRow h;
      h.job_id = r.str();
      h.target_phi = r.pod<double>();
      h.kind = store::HistogramKind(r.pod<int>());
      h.edges.resize(r.pod<std::uint64_t>());
      for (double& e : h.edges) e = r.pod<double>();
      h.counts.resize(r.pod<std::uint64_t>());
      for (std::int64_t& c : h.counts) c = r.pod<std::int64_t>();
      local.insert_histogram(h);
      return;
    }
    case op_log: {
      const auto level = store::Level(r.pod<int>());
      const std::string message = r.str();
      local.log_event(level, message, r.str());
      return;
    }
    case op_release: {
      const std::string branch = r.str();
      const std::string trunk = r.str();
      local.release_branch(branch, trunk, r.pod<std::int64_t>());
      return;
    }
    case op_share: {
      const std::string trunk = r.str();
      const std::string branch = r.str();
      local.share_trunk_rows(trunk, branch, r.pod<std::int64_t>());
      return;
    }
    case op_artifact: {
      store::ArtifactRow a;
      const int kind = r.pod<int>();
      if (kind < 0 || kind > int(store::ArtifactKind::ladder))
        throw std::runtime_error("MPI message: unknown artifact kind");
      a.kind = store::ArtifactKind(kind);
      a.job_id = r.str();
      a.target_phi = r.pod<double>();
      a.step = r.opt();
      a.path = r.str();
      a.size = r.pod<std::int64_t>();
      a.checksum = r.str();
      local.insert_artifact(a);
      return;
    }
    case op_unartifact: {
      local.remove_artifact(r.str());
      return;
    }
  }
  throw std::runtime_error("unknown MPI sink call");
}

std::vector<char> encode(const DoneMsg& d) {
  Writer w;
  return w.str(d.id).str(d.status).pod(d.wall_seconds).pod(d.particle_steps).str(d.error).b;
}
DoneMsg decode_done(const std::vector<char>& b) {
  Reader r{b};
  DoneMsg d;
  d.id = r.str();
  d.status = r.str();
  d.wall_seconds = r.pod<double>();
  d.particle_steps = r.pod<std::int64_t>();
  d.error = r.str();
  return d;
}

}  // namespace gp::run
