// The sweep's runner: rank 0 checks the folder and the grid and says
// which indices are left; every rank flies its share in forked worker
// processes (a mission that kills its process loses only its own row); rank
// 0 journals each row as it arrives and writes the sweep's files at the end.
#include "worlds/experiments/sweep_runner.h"
#include "engine/cores.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <thread>

#include "engine/log.h"
#ifdef RAVEN_HAVE_MPI
#include <mpi.h>
#endif
#include "worlds/experiments/internal/sweep_figure.h"
#include "worlds/experiments/internal/sweep_format.h"
#include "worlds/experiments/internal/sweep_journal.h"
#include "worlds/experiments/internal/sweep_prefix.h"
#include "worlds/experiments/sweep_point.h"
#include "worlds/experiments/sweep_regions.h"

namespace raven::worlds {
namespace fs = std::filesystem;
using engine::WriteTextAtomic;
using internal::kAbortedReason;
using internal::kJournalHeader;
using internal::NumOr;
using internal::OneLine;
namespace {

// The most missions one sweep flies (its journal, indices and rows in memory
// stay in the hundreds of megabytes): 10 million, about ten days at 2 cores.
constexpr long long kMaxSweepMissions = 10'000'000;

int EnvInt(const char* name, int dflt) {
  const char* v = std::getenv(name);
  if (!v || !*v) return dflt;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  return *end ? dflt : static_cast<int>(x);
}

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long long t = std::llround(s);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  else if (t >= 60)
    std::snprintf(b, sizeof b, "%lldm%02llds", t / 60, t % 60);
  else
    std::snprintf(b, sizeof b, "%llds", t);
  return b;
}

class Progress {
 public:
  Progress(long long todo, bool on) : todo_(todo), on_(on), tty_(on && isatty(fileno(stderr))) {}
  void update(long long done, bool force = false) {
    if (!on_) return;
    const double t = Elapsed();
    if (!force && t - last_ < (tty_ ? 0.25 : 10.0)) return;
    last_ = t;
    last_done_ = done;
    const double rate = t > 0 ? done / t : 0;
    const double left = rate > 0 ? (todo_ - done) / rate : NAN;
    const double pct = todo_ ? 100.0 * done / todo_ : 100.0;
    if (tty_) {
      const int w = 28, fill = static_cast<int>(w * done / std::max(1LL, todo_));
      std::fprintf(stderr, "\r  sweep [%s%s] %lld/%lld %3.0f%%  %.1f missions/s  %s left   ",
                   std::string(fill, '#').c_str(), std::string(w - fill, '.').c_str(), done, todo_, pct, rate,
                   FormatDuration(left).c_str());
    } else {
      std::fprintf(stderr, "sweep: %lld/%lld missions (%.0f%%), %.1f missions/s, about %s left\n", done, todo_, pct,
                   rate, FormatDuration(left).c_str());
    }
    std::fflush(stderr);
  }
  void finish(long long done) {
    if (!on_) return;
    if (done != last_done_ || tty_) update(done, true);
    if (tty_) std::fprintf(stderr, "\n");
  }
  double Elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  long long todo_;
  bool on_, tty_;
  double last_ = -1e9;
  long long last_done_ = -1;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

#ifdef RAVEN_HAVE_MPI
constexpr int kTagRow = 11, kTagDone = 12;
#endif

// The ranks a sweep runs on: all of mpirun's when the build has MPI, else
// one (rank 0 runs the whole sweep and the other ranks do nothing).
class Ranks {
 public:
  Ranks() : env_ranks_(EnvInt("OMPI_COMM_WORLD_SIZE", EnvInt("PMI_SIZE", 1))) {
#ifdef RAVEN_HAVE_MPI
    if (env_ranks_ > 1) {
      int inited = 0;
      MPI_Initialized(&inited);
      if (!inited) {
        int provided = 0;
        MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
      }
      MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
      MPI_Comm_size(MPI_COMM_WORLD, &size_);
      mpi_ = size_ > 1;
    }
#else
    if (env_ranks_ > 1) {
      if (EnvInt("OMPI_COMM_WORLD_RANK", EnvInt("PMI_RANK", 0)) != 0) {
        idle_ = true;
        return;
      }
      std::fprintf(stderr,
                   "raven sweep: this build has no MPI; started under mpirun with %d ranks, rank 0 runs the whole "
                   "sweep on this machine's cores and the other ranks exit\n",
                   env_ranks_);
    }
#endif
  }
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;
  ~Ranks() {
#ifdef RAVEN_HAVE_MPI
    int fin = 0;
    MPI_Finalized(&fin);
    if (env_ranks_ > 1 && !fin) MPI_Finalize();
#endif
  }

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool mpi() const { return mpi_; }    // more than one rank talking
  bool idle() const { return idle_; }  // a rank with nothing to do (no MPI in this build)

 private:
  int env_ranks_;
  int rank_ = 0, size_ = 1;
  bool mpi_ = false, idle_ = false;
};

// What rank 0 starts from: the rows already done (--resume), the indices
// left, and the journal open for appending.
struct SweepStart {
  std::vector<long long> pending;
  std::map<long long, SweepRow> done;
  FILE* journal = nullptr;
  std::string abort_msg;        // why the sweep cannot start ("" if it can)
  bool scenario_error = false;  // abort_msg is already "file:line:col: error: ..."
  engine::OutputLock lock;      // the folder's, held to the sweep's end (rank 0)
};

// --resume: the folder's sweep.json must hold the same grid and build.
void CheckSameSweep(const std::string& dir, const std::string& def_path, const nlohmann::json& def) {
  std::ifstream in(def_path);
  nlohmann::json old;
  try {
    in >> old;
  } catch (const std::exception&) {
    throw std::runtime_error("--resume: " + def_path + " is missing or unreadable");
  }
  for (const char* k :
       {"world_hash", "theta_fail_rad", "severity", "combos", "sets", "seeds", "seed", "after_failure_s"})
    if (old.value(k, nlohmann::json()) != def[k])
      throw std::runtime_error(std::string("--resume: ") + k + " differs from the sweep in " + dir +
                               " (see its sweep.json); give the same grid, or choose another --out");
  if (old.value("build", "") != def["build"])
    throw std::runtime_error("--resume: " + dir + " was started by build " + old.value("build", "?") +
                             ", this is build " + BuildHash() + "; rows of two builds would be mixed");
}

// Whether a --set axis of the sweep sets `key` or a key under it.
bool SetsKey(const SweepDefinition& d, const std::string& key) {
  for (const auto& a : d.sets)
    if (a.key == key || a.key.rfind(key + ".", 0) == 0) return true;
  return false;
}

// The scenario as written: a sweep flies a formation mission, and an axis
// that moves the first failure needs one. Said before any override of the
// grid fails on what is missing (a failure's phase set in a scenario without
// failures would read "failures: expected a list").
void CheckSweepableWorld(const SweepDefinition& d) {
  WorldSpec base;
  try {
    base = ParseScenario(d.world_text, d.world_path);
  } catch (const ScenarioError&) {
    return;  // the check of every point reports why
  }
  if (!base.formation.enabled && !SetsKey(d, "formation"))
    throw ScenarioError(d.world_path +
                        ": error: formation: this scenario has no formation; raven sweep flies the "
                        "formation missions of ch. 6 (fly it with raven run or raven compare)");
  if (base.failures.empty() && !SetsKey(d, "failures")) {
    if (!d.theta_rad.empty())
      throw ScenarioError(d.world_path +
                          ": error: failures: this scenario has no failure; --theta-fail moves "
                          "the first failure's phase");
    if (!d.severity.empty())
      throw ScenarioError(d.world_path +
                          ": error: failures: this scenario has no failure; --loss sets the "
                          "first failure's loss");
  }
}

// --theta-fail moves the first failure's phase: it must not be at a time.
void CheckFirstFailureNotTimed(const SweepDefinition& d) {
  if (d.theta_rad.empty()) return;
  WorldSpec base;
  try {
    base = ParseScenario(d.world_text, d.world_path);
  } catch (const ScenarioError&) {
    return;  // the check of every point below reports why
  }
  if (!base.failure_time_where.empty() && !base.failure_time_where[0].empty())
    throw ScenarioError(base.failure_time_where[0] +
                        ": error: failures.0.time: --theta-fail needs the first failure at a phase; write "
                        "phase: instead of time:");
}

// Every distinct point apart from theta is parsed and compiled now: a bad
// --set value fails before any mission is flown.
void CheckEveryPoint(const SweepDefinition& d) {
  for (const SweepCombo& c : d.combos)
    if (c.user && !d.controllers.count(c.inner))
      throw ScenarioError(d.world_path + ": error: combos: '" + c.label + "' flies '" + c.inner +
                          "', a controller of yours: give it again (raven.sweep(..., inner=...)) to fly or resume "
                          "this sweep");
  std::set<std::vector<int>> checked;
  const long long stride = std::max<long long>(1, static_cast<long long>(d.theta_rad.size()));
  for (long long i = 0; i < d.size(); i += stride) {
    const SweepPoint p = DecodePoint(d, i);
    std::vector<int> k{p.severity, p.combo};
    k.insert(k.end(), p.sets.begin(), p.sets.end());
    if (!checked.insert(k).second) continue;
    const WorldSpec spec = PointSpec(d, p);
    if (!d.theta_rad.empty() && (spec.failures.empty() || std::isnan(spec.failures[0].phase_rad)))
      throw ScenarioError(d.world_path + ": error: failures: --theta-fail needs the first failure at a phase");
    if (!d.severity.empty() && spec.failures.empty())
      throw ScenarioError(d.world_path + ": error: failures: --loss needs a failure in the scenario");
    if (!d.combos.empty() && !spec.formation.enabled)
      throw ScenarioError(d.world_path + ": error: formation: --combos needs a scenario with a formation");
    Simulation check(spec);
  }
}

// Rank 0: checks the folder and the grid, starts or reopens the journal and
// says which indices are left. Throws for a sweep that cannot start.
// A journaled row is reused only if it is the grid's point at its index:
// its coordinates and seeds (theta_fail, loss, combo, set axes, seeds) are
// what the definition gives there, else runs.csv would tabulate figures
// under a point they were not flown at.
void CheckJournalRowsAreTheGrids(const std::string& path, const SweepDefinition& d, const internal::Journal& j) {
  const std::vector<std::string> names = RunColumns(d);
  for (const SweepRow& r : j.rows) {
    const std::vector<std::string> want = PointCoordinates(d, r.index);
    for (size_t c = 0; c < want.size() && c < r.fields.size(); ++c)
      if (r.fields[c] != want[c])
        throw std::runtime_error("--resume: " + path + ": the row of index " + std::to_string(r.index) + " has " +
                                 names[c] + " '" + r.fields[c].substr(0, 40) + "' where the grid has '" + want[c] +
                                 "' (an edited or foreign journal); fly the sweep into a new --out");
  }
}

void StartOnRank0(const SweepDefinition& d, const SweepOptions& o, SweepStart* st) {
  const std::string& dir = o.out_dir;
  const std::string journal_path = dir + "/runs.journal";
  // Before the folder, the journal or the list of indices exists: a
  // 1e9-mission grid would allocate 8 GB of indices, then leave a folder
  // that "already holds a sweep".
  if (d.size() > kMaxSweepMissions)
    throw std::runtime_error(
        "grid: " +
        (d.size() == std::numeric_limits<long long>::max() ? std::string("too many") : std::to_string(d.size())) +
        " missions, more than the " + std::to_string(kMaxSweepMissions) +
        " one sweep flies; split it into several sweeps (each with its own --out)");
  CheckSweepableWorld(d);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw std::runtime_error("--out: cannot create the folder " + dir);
  // One writer per folder: a second sweep, or a --resume beside a running one, is refused here.
  if (const std::string busy = engine::TakeOutputLock(dir, "sweep", &st->lock); !busy.empty())
    throw std::runtime_error(busy);
  const bool has_journal = fs::exists(journal_path);
  const std::string def_path = dir + "/sweep.json";
  nlohmann::json def = d.to_json();
  def["build"] = BuildHash();
  if (has_journal && !o.resume)
    throw std::runtime_error("--out: " + dir +
                             " already holds a sweep; add --resume to finish it, or choose another --out");
  if (o.resume && has_journal) CheckSameSweep(dir, def_path, def);
  CheckFirstFailureNotTimed(d);
  CheckEveryPoint(d);
  if (o.resume && has_journal) {
    internal::Journal j = internal::ReadJournal(journal_path, d);
    CheckJournalRowsAreTheGrids(journal_path, d, j);
    for (auto& r : j.rows) st->done.emplace(r.index, std::move(r));
    WriteTextAtomic(journal_path, j.text.empty() ? std::string(kJournalHeader) + "\n" : j.text);  // drops a torn line
  } else {
    engine::WriteJsonAtomic(def_path, def);
    WriteTextAtomic(journal_path, std::string(kJournalHeader) + " " + d.world_hash() + "\n");
  }
  for (long long i = 0; i < d.size(); ++i)
    if (!st->done.count(i)) st->pending.push_back(i);
  st->journal = std::fopen(journal_path.c_str(), "ab");
  if (!st->journal) throw std::runtime_error("--out: cannot append to " + journal_path);
}

// StartOnRank0 with its failure kept as a message, for the other ranks to hear of.
SweepStart Start(const SweepDefinition& d, const SweepOptions& o) {
  SweepStart st;
  try {
    StartOnRank0(d, o, &st);
  } catch (const ScenarioError& e) {
    st.abort_msg = e.what();
    st.scenario_error = true;
  } catch (const std::exception& e) {
    st.abort_msg = e.what();
    if (st.abort_msg.empty()) st.abort_msg = "sweep setup failed";
  }
  return st;
}

#ifdef RAVEN_HAVE_MPI
// Rank 0 tells the others whether the sweep starts and which indices are
// left. False on another rank when it does not start (rank 0 has the message).
bool ShareStart(int rank, SweepStart* st) {
  int bad = st->abort_msg.empty() ? 0 : 1;
  MPI_Bcast(&bad, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (bad) return rank == 0;
  long long n = static_cast<long long>(st->pending.size());
  MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  st->pending.resize(n);
  if (n) MPI_Bcast(st->pending.data(), static_cast<int>(n), MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  return true;
}
#endif

// Worker processes per rank: --jobs, or the machine's cores shared among its
// ranks; never more than the rank's share.
int ThreadCount(const SweepOptions& o, int ranks, size_t share) {
  int local_ranks = std::max(1, EnvInt("OMPI_COMM_WORLD_LOCAL_SIZE", 1));
  if (ranks == 1) local_ranks = 1;
  int jobs = o.jobs > 0 ? o.jobs : std::max(1, engine::CoresAvailable() / local_ranks);
  return std::max(1, std::min<int>(jobs, std::max<size_t>(1, share)));
}

// engine::WriteAll over a pipe: false when the other end is gone.
bool WriteAll(int fd, const void* p, size_t n) {
  try {
    engine::WriteAll(fd, static_cast<const char*>(p), n, "the worker pipe");
    return true;
  } catch (const engine::WriteError&) {
    return false;
  }
}

bool ReadAll(int fd, void* p, size_t n) {
  char* b = static_cast<char*>(p);
  while (n > 0) {
    const ssize_t r = ::read(fd, b, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    b += r;
    n -= static_cast<size_t>(r);
  }
  return true;
}

// Closes every descriptor from 3 up but `a` and `b` (a forked worker keeps
// its two pipes and its stdio, not the parent's journal, lock or other pipes).
void CloseAllFdsBut(int a, int b) {
  const unsigned lo = static_cast<unsigned>(std::min(a, b)), hi = static_cast<unsigned>(std::max(a, b));
  auto close_range_or_loop = [](unsigned first, unsigned last) {
    if (first > last) return;
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 34))
    if (::close_range(first, last, 0) == 0) return;
#endif
    const long max = std::min<long>(sysconf(_SC_OPEN_MAX) > 0 ? sysconf(_SC_OPEN_MAX) : 65536, 65536);
    for (long fd = first; fd < max && fd <= static_cast<long>(last); ++fd) ::close(static_cast<int>(fd));
  };
  close_range_or_loop(3, lo - 1);
  close_range_or_loop(lo + 1, hi - 1);
  close_range_or_loop(hi + 1, ~0U);
}

// A forked worker: reads a group of indices (a count, then the indices, 8
// bytes each) from `task`, flies it (internal::FlyGroup), writes each
// mission's journal line to `result`; leaves (with _exit: no destructor or
// handler of the parent's runs in it) when the parent closes `task`.
[[noreturn]] void WorkerMain(const SweepDefinition& d, int task, int result, int slots) {
  for (long long n; ReadAll(task, &n, sizeof n);) {
    std::vector<long long> group(static_cast<size_t>(std::max(0LL, n)));
    if (!group.empty() && !ReadAll(task, group.data(), group.size() * sizeof(long long))) break;
    if (!internal::FlyGroup(d, group, task, result, slots)) break;
  }
  ::_exit(0);
}

// The processes flying one rank's share of the grid, one group of missions
// (internal::MissionGroups) at a time each: a mission alone, or the missions
// of one shared flight, forked from it (the rank's `jobs` shared among its
// workers: at most that many forked missions at once). A mission runs in a
// forked child, so one that kills its process (a
// library's failed assertion: std::abort, a segfault) loses only its own
// row: the child's death is that row, status "error", the signal and the
// last line the child wrote to stderr as its reason; a new child takes the
// next mission. The parent stays single-threaded (forking again is safe)
// and reads the rows back from the children's pipes. What the children write
// to stderr (FCL's messages) is not shown: the last lines of an aborted
// mission go into its reason, the rest is counted in one line at the end.
class Workers {
 public:
  Workers(const SweepDefinition& d, const std::vector<std::vector<long long>>& groups, int jobs, bool share)
      : d_(d), groups_(groups), ncols_(RunColumns(d).size()), jobs_(jobs), share_(share) {
    struct sigaction ign = {};
    ign.sa_handler = SIG_IGN;
    sigemptyset(&ign.sa_mask);
    sigaction(SIGPIPE, &ign, &old_pipe_);  // a dead child's pipe is an error return, not a signal
    children_.resize(std::min<size_t>(jobs, groups.size()));
    for (size_t k = 0; k < children_.size(); ++k) {
      // The forked missions a worker's shared flight may have at once: the rank's jobs, shared out.
      const int n = static_cast<int>(children_.size());
      children_[k].slots = share_ ? jobs_ / n + (static_cast<int>(k) < jobs_ % n ? 1 : 0) : 0;
      Spawn(&children_[k]);
      Dispatch(&children_[k]);
    }
  }
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;
  ~Workers() {
    for (auto& c : children_)
      if (c.pid > 0) ::kill(c.pid, SIGKILL);
    Join();
  }

  // Waits up to `wait` for rows and moves them to `got`. True once every
  // index of the share has its row.
  bool Take(std::chrono::milliseconds wait, std::deque<SweepRow>* got) {
    if (Finished()) return true;
    std::vector<pollfd> fds;
    for (const auto& c : children_) {
      if (c.pid <= 0) continue;
      if (c.err >= 0) fds.push_back(pollfd{c.err, POLLIN, 0});
      fds.push_back(pollfd{c.result, POLLIN, 0});
    }
    if (::poll(fds.data(), fds.size(), static_cast<int>(wait.count())) <= 0) return Finished();
    auto ready = [&](int fd) {
      for (const auto& p : fds)
        if (p.fd == fd) return (p.revents & (POLLIN | POLLHUP | POLLERR)) != 0;
      return false;
    };
    // Each child's stderr before its rows: what it wrote during a mission is there before the row is.
    for (auto& c : children_)
      if (c.pid > 0 && c.err >= 0 && ready(c.err)) ReadErr(&c);
    for (auto& c : children_)
      if (c.pid > 0 && ready(c.result)) ReadResult(&c, got);
    return Finished();
  }

  // Lets the children go (they leave at the end of their task pipe) and reaps them.
  void Join() {
    for (auto& c : children_) {
      if (c.pid <= 0) continue;
      CloseFds(&c);
      int status = 0;
      while (::waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
      }
      c.pid = -1;
    }
    if (!restored_) sigaction(SIGPIPE, &old_pipe_, nullptr);
    restored_ = true;
  }

  long long aborted() const { return aborted_; }
  long long noisy_missions() const { return noisy_missions_; }
  long long noisy_lines() const { return noisy_lines_; }
  const std::string& noisy_example() const { return noisy_example_; }

 private:
  struct Child {
    pid_t pid = -1;
    int task = -1, result = -1, err = -1;
    std::vector<long long> pending;  // the missions of its group without a row yet
    int slots = 0;                   // missions its shared flights may fork at once
    std::chrono::steady_clock::time_point t0;
    std::string rbuf, ebuf;        // partial lines read
    std::deque<std::string> last;  // its last lines on stderr in this mission
    long long lines = 0;           // lines on stderr in this mission
  };

  bool Finished() const {
    if (next_ < groups_.size()) return false;
    for (const auto& c : children_)
      if (c.pid > 0 && !c.pending.empty()) return false;
    return true;
  }

  void Spawn(Child* c) {
    int task[2], res[2], err[2];
    if (::pipe2(task, O_CLOEXEC) != 0 || ::pipe2(res, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0)
      throw std::runtime_error(std::string("raven sweep: cannot make a worker's pipes: ") + std::strerror(errno));
    std::fflush(stdout);  // nothing buffered is written twice
    std::fflush(stderr);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error(std::string("raven sweep: cannot start a worker: ") + std::strerror(errno));
    if (pid == 0) {
      sigaction(SIGPIPE, &old_pipe_, nullptr);
#ifdef __linux__
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed sweep takes its workers with it
      if (::getppid() != parent) ::_exit(0);
#endif
      // No core file per aborted mission in the working directory (nothing outside --out):
      // re-fly the row with raven run --sweep-point to debug it.
      const struct rlimit no_core = {0, 0};
      ::setrlimit(RLIMIT_CORE, &no_core);
      ::dup2(err[1], STDOUT_FILENO);
      ::dup2(err[1], STDERR_FILENO);
      std::setvbuf(stdout, nullptr, _IOLBF, 0);
      CloseAllFdsBut(task[0], res[1]);
      WorkerMain(d_, task[0], res[1], c->slots);
    }
    (void)parent;
    ::close(task[0]);
    ::close(res[1]);
    ::close(err[1]);
    c->pid = pid;
    c->task = task[1];
    c->result = res[0];
    c->err = err[0];
    c->pending.clear();
    c->rbuf.clear();
    c->ebuf.clear();
    c->last.clear();
    c->lines = 0;
  }

  // The next group to child c (none left: it stays idle).
  void Dispatch(Child* c) {
    if (next_ >= groups_.size()) return;
    c->pending = groups_[next_++];
    c->t0 = std::chrono::steady_clock::now();
    c->last.clear();
    c->lines = 0;
    std::vector<long long> msg{static_cast<long long>(c->pending.size())};
    msg.insert(msg.end(), c->pending.begin(), c->pending.end());
    (void)WriteAll(c->task, msg.data(), msg.size() * sizeof(long long));  // a dead child: its pipe's end says so
  }

  void ReadErr(Child* c) {
    char buf[4096];
    const ssize_t n = ::read(c->err, buf, sizeof buf);
    if (n < 0 && errno == EINTR) return;
    if (n <= 0) {
      ::close(c->err);
      c->err = -1;
      return;
    }
    c->ebuf.append(buf, static_cast<size_t>(n));
    for (size_t nl; (nl = c->ebuf.find('\n')) != std::string::npos;) {
      std::string line = c->ebuf.substr(0, nl);
      c->ebuf.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      ++c->lines;
      c->last.push_back(std::move(line));
      if (c->last.size() > 3) c->last.pop_front();
    }
    if (c->ebuf.size() > 65536) c->ebuf.erase(0, c->ebuf.size() - 4096);  // a line without end
  }

  void ReadResult(Child* c, std::deque<SweepRow>* got) {
    char buf[65536];
    const ssize_t n = ::read(c->result, buf, sizeof buf);
    if (n < 0 && errno == EINTR) return;
    if (n <= 0) return Died(c, got);
    c->rbuf.append(buf, static_cast<size_t>(n));
    for (size_t nl; (nl = c->rbuf.find('\n')) != std::string::npos;) {
      const std::string line = c->rbuf.substr(0, nl);
      c->rbuf.erase(0, nl + 1);
      SweepRow r = internal::ParseJournalLine(line, ncols_, d_.size(), "a row from a sweep worker");
      const auto it = std::find(c->pending.begin(), c->pending.end(), r.index);
      if (it == c->pending.end())
        throw std::logic_error("raven sweep: a worker sent row " + std::to_string(r.index) +
                               ", not one of the missions it flies");
      c->pending.erase(it);
      // The lines of a group's shared flight are counted once, with its first row.
      if (c->lines > 0) {
        if (noisy_missions_++ == 0)
          noisy_example_ = "mission " + std::to_string(r.index) + ": " + OneLine(c->last.back());
        noisy_lines_ += c->lines;
        c->lines = 0;
      }
      got->push_back(std::move(r));
      if (c->pending.empty()) Dispatch(c);
    }
  }

  // Child c's result pipe ended: it died (or left). The missions of its
  // group without a row are error rows (its death was theirs: each flew the
  // flight that killed it); a new child takes over if missions are left.
  void Died(Child* c, std::deque<SweepRow>* got) {
    while (c->err >= 0) ReadErr(c);  // its last words: the writer is gone, so this ends
    if (!c->ebuf.empty()) {
      c->last.push_back(c->ebuf);
      if (c->last.size() > 3) c->last.pop_front();
    }
    CloseFds(c);
    int status = 0;
    pid_t w;
    while ((w = ::waitpid(c->pid, &status, 0)) < 0 && errno == EINTR) {
    }
    c->pid = -1;
    const std::string why = internal::AbortedReason(w >= 0, status, c->last.empty() ? nullptr : &c->last.back());
    for (long long index : c->pending) {
      SweepRow r = ErrorRow(d_, index, why);
      r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - c->t0).count();
      got->push_back(std::move(r));
      ++aborted_;
    }
    c->pending.clear();
    if (next_ < groups_.size()) {
      Spawn(c);
      Dispatch(c);
    }
  }

  static void CloseFds(Child* c) {
    for (int* fd : {&c->task, &c->result, &c->err})
      if (*fd >= 0) {
        ::close(*fd);
        *fd = -1;
      }
  }

  const SweepDefinition& d_;
  const std::vector<std::vector<long long>>& groups_;
  size_t ncols_;
  int jobs_;
  bool share_;  // false: every mission flown from t = 0
  size_t next_ = 0;
  std::vector<Child> children_;
  struct sigaction old_pipe_ = {};
  bool restored_ = false;
  long long aborted_ = 0, noisy_missions_ = 0, noisy_lines_ = 0;
  std::string noisy_example_;
};

// Rank 0's side of a finished row: it goes to the journal at once (a killed
// sweep keeps it), then to the rows done.
struct Recorder {
  FILE* journal;
  std::map<long long, SweepRow>* done;
  Progress* progress;
  size_t ncols;
  int status_col;
  long long arrived = 0;
  long long aborted = 0;  // rows of missions that killed their process (Workers)
  double simulated_s = 0.0;
  std::string journal_error = {};  // the first failed append (a full disk): the rows stay in memory

  void Record(SweepRow r) {
    const std::string line = internal::JournalLine(r);
    if ((std::fwrite(line.data(), 1, line.size(), journal) != line.size() || std::fflush(journal) != 0) &&
        journal_error.empty())
      journal_error = std::string("cannot write the journal runs.journal: ") + std::strerror(errno);
    simulated_s += NumOr(r.fields[ncols - 2], 0);
    ++arrived;
    if (r.fields[status_col] == "error" && r.fields[status_col + 1].rfind(kAbortedReason, 0) == 0) ++aborted;
    (*done)[r.index] = std::move(r);
    progress->update(arrived);
  }
};

#ifdef RAVEN_HAVE_MPI
// Rank 0: records the rows other ranks sent; returns how many ranks said
// they are done.
int ReceiveRows(const SweepDefinition& d, Recorder* rec) {
  int remote_done = 0;
  for (;;) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag) break;
    int len = 0;
    MPI_Get_count(&st, MPI_CHAR, &len);
    std::string buf(len, '\0');
    MPI_Recv(buf.data(), len, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (st.MPI_TAG == kTagDone) {
      ++remote_done;
    } else {
      std::string line = buf;
      while (!line.empty() && line.back() == '\n') line.pop_back();
      rec->Record(
          internal::ParseJournalLine(line, rec->ncols, d.size(), "row from rank " + std::to_string(st.MPI_SOURCE)));
    }
  }
  return remote_done;
}
#endif

// Takes the rows as they finish until this rank's share (and, on rank 0,
// every other rank's) is done: rank 0 records them, the others send them to it.
void Collect(const SweepDefinition& d, const Ranks& ranks, Workers* workers, Recorder* rec) {
  int remote_done = 0;
  for (;;) {
    std::deque<SweepRow> got;
    const bool local_finished = workers->Take(std::chrono::milliseconds(ranks.size() > 1 ? 2 : 200), &got);
    for (auto& r : got) {
      if (ranks.rank() == 0) {
        rec->Record(std::move(r));
      } else {
#ifdef RAVEN_HAVE_MPI
        const std::string line = internal::JournalLine(r);
        MPI_Send(line.data(), static_cast<int>(line.size()), MPI_CHAR, 0, kTagRow, MPI_COMM_WORLD);
#endif
      }
    }
#ifdef RAVEN_HAVE_MPI
    if (ranks.mpi() && ranks.rank() == 0) remote_done += ReceiveRows(d, rec);
    if (ranks.mpi() && ranks.rank() != 0 && local_finished) {
      MPI_Send(nullptr, 0, MPI_CHAR, 0, kTagDone, MPI_COMM_WORLD);
      break;
    }
#endif
    if (local_finished && remote_done == ranks.size() - 1) break;
  }
}

// summary.json: totals, speed and the regions.
void WriteSummary(const SweepDefinition& d, const SweepResult& res, int ranks, int jobs, const RegionTable& reg,
                  const std::string& path) {
  nlohmann::json sj;
  sj["build"] = BuildHash();
  sj["world"] = d.world_path;
  sj["world_hash"] = d.world_hash();
  sj["missions"] = res.total;
  sj["ran_now"] = res.ran;
  sj["reused"] = res.reused;
  sj["failed"] = res.failed;
  sj["failures"] = res.failures;
  sj["aborted"] = res.aborted;                // missions that killed their process, flown now (rows with status error)
  sj["shared_flights"] = res.shared_flights;  // flights flown once for the missions forked from them
  sj["ranks"] = ranks;
  sj["threads_per_rank"] = jobs;  // worker processes per rank (the key's name is older)
  sj["wall_s"] = res.wall_s;
  sj["missions_per_s"] = res.wall_s > 0 ? res.ran / res.wall_s : 0.0;
  sj["simulated_s"] = res.simulated_s;
  sj["realtime_factor"] = res.wall_s > 0 ? res.simulated_s / res.wall_s : 0.0;
  sj["regions"] = reg.json;
  engine::WriteJsonAtomic(path, sj);
}

// Rank 0, at the end: every row sorted by index into runs.csv, timing.csv,
// the regions, summary.json and the figure.
void WriteOutputs(const SweepDefinition& d, const SweepOptions& o, const std::map<long long, SweepRow>& done, int ranks,
                  int jobs, SweepResult* res) {
  const std::string& dir = o.out_dir;
  std::vector<SweepRow> rows;
  rows.reserve(done.size());
  for (auto& kv : done) rows.push_back(kv.second);
  const internal::Cols c = internal::FindCols(RunColumns(d));
  for (const auto& r : rows)
    if (r.fields[c.status] != "ok") {
      ++res->failed;
      res->failures.push_back(std::to_string(r.index) + ": " + r.fields[c.status] + ": " + r.fields[c.status + 1]);
    }
  const internal::RunFiles files = internal::RunFilesText(d, rows);
  WriteTextAtomic(dir + "/runs.csv", files.runs);
  WriteTextAtomic(dir + "/timing.csv", files.timing);
  const RegionTable reg = ComputeRegions(d, rows);
  WriteTextAtomic(dir + "/regions.csv", reg.csv);
  WriteTextAtomic(dir + "/regions.md", reg.markdown);
  res->regions_md = reg.markdown;
  WriteSummary(d, *res, ranks, jobs, reg, dir + "/summary.json");
  if (o.plots && !d.theta_rad.empty()) {
    try {
      res->plot = internal::PlotRegionsFigure(d, rows, dir + "/regions.png");
    } catch (const std::exception& e) {
      res->plot_error = e.what();
    }
  }
  res->status = res->failed ? 1 : 0;
}

}  // namespace

SweepResult RunSweep(const SweepDefinition& d, const SweepOptions& o) {
  SweepResult res;
  const Ranks ranks;
  if (ranks.idle()) {
    res.is_rank0 = false;
    return res;  // rank 0 runs the whole sweep
  }
  const int rank = ranks.rank();
  res.is_rank0 = rank == 0;
  res.total = d.size();
  SweepStart st;
  if (rank == 0) st = Start(d, o);
#ifdef RAVEN_HAVE_MPI
  if (ranks.mpi() && !ShareStart(rank, &st)) {
    res.status = 2;
    return res;
  }
#endif
  if (!st.abort_msg.empty()) {
    if (st.journal) std::fclose(st.journal);
    if (st.scenario_error) throw ScenarioError(st.abort_msg);
    throw std::runtime_error(st.abort_msg);
  }
  res.reused = static_cast<long long>(st.done.size());
  if (rank == 0 && o.on_start) o.on_start();

  // This rank's share: every ranks-th group of the pending indices (the
  // same groups on every rank).
  const std::vector<std::vector<long long>> groups = internal::MissionGroups(d, st.pending, o.share_prefix);
  for (const auto& g : groups) res.shared_flights += g.size() > 1 ? 1 : 0;
  std::vector<std::vector<long long>> share;
  size_t missions = 0;
  for (size_t k = rank; k < groups.size(); k += ranks.size()) {
    share.push_back(groups[k]);
    missions += groups[k].size();
  }
  const int jobs = ThreadCount(o, ranks.size(), missions);
  Workers workers(d, share, jobs, o.share_prefix);
  Progress progress(static_cast<long long>(st.pending.size()), o.progress && rank == 0);
  Recorder rec{st.journal, &st.done, &progress, RunColumns(d).size(), internal::FindCols(RunColumns(d)).status};
  Collect(d, ranks, &workers, &rec);
  workers.Join();
  res.ran = rec.arrived;
  res.simulated_s = rec.simulated_s;
  res.aborted = rec.aborted;
  progress.finish(rec.arrived);
  if (workers.noisy_missions() > 0)
    std::fprintf(stderr, "raven sweep: %lld mission%s wrote %lld line%s on stderr, not shown (%s)\n",
                 workers.noisy_missions(), workers.noisy_missions() == 1 ? "" : "s", workers.noisy_lines(),
                 workers.noisy_lines() == 1 ? "" : "s", workers.noisy_example().c_str());
  if (rank == 0 && rec.aborted > 0)
    std::fprintf(stderr,
                 "raven sweep: %lld mission%s aborted %s process; %s error rows with the reason, the "
                 "sweep flew the others\n",
                 rec.aborted, rec.aborted == 1 ? "" : "s", rec.aborted == 1 ? "its" : "their",
                 rec.aborted == 1 ? "it is an" : "they are");

  if (rank == 0) {
    if (std::fclose(st.journal) != 0 && rec.journal_error.empty())
      rec.journal_error = std::string("cannot write the journal runs.journal: ") + std::strerror(errno);
    res.wall_s = progress.Elapsed();
    // The rows flown are written out even when the journal failed; then the failure is reported.
    WriteOutputs(d, o, st.done, ranks.size(), jobs, &res);
    if (!rec.journal_error.empty()) throw engine::WriteError(o.out_dir + ": " + rec.journal_error);
  }
#ifdef RAVEN_HAVE_MPI
  if (ranks.mpi()) MPI_Bcast(&res.status, 1, MPI_INT, 0, MPI_COMM_WORLD);
#endif
  return res;
}

}  // namespace raven::worlds
