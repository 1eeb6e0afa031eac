// The flight a theta_fail sweep's missions share before their failure
// (internal/sweep_prefix.h). The copy of a mission is fork()'s: every byte
// of the flight's state (Bullet's bodies and caches, rotors, delay lines,
// laws and estimators, metrics, events) is the forked process's, so the
// mission goes on from exactly the state it would have reached alone.
#include "worlds/experiments/internal/sweep_prefix.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>  // memfd_create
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
#include <map>
#include <memory>

#include "engine/log.h"
#include "worlds/experiments/internal/sweep_journal.h"
#include "worlds/experiments/sweep_point.h"

namespace raven::worlds::internal {

std::string SignalName(int sig) {
  switch (sig) {
    case SIGABRT:
      return "SIGABRT";
    case SIGSEGV:
      return "SIGSEGV";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    case SIGKILL:
      return "SIGKILL";
    case SIGTERM:
      return "SIGTERM";
    case SIGPIPE:
      return "SIGPIPE";
    case SIGTRAP:
      return "SIGTRAP";
    default:
      return "signal " + std::to_string(sig);
  }
}

std::string OneLine(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (out.size() >= 300) {
      out += "...";
      break;
    }
    out += static_cast<unsigned char>(c) < 0x20 || c == 0x7f ? '?' : c;
  }
  return out;
}

std::string AbortedReason(bool known, int status, const std::string* last_line) {
  std::string why = kAbortedReason;
  if (!known)
    why += "it ended, status unknown";
  else if (WIFSIGNALED(status))
    why += SignalName(WTERMSIG(status));
  else
    why += "exit code " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  if (last_line) why += "; its last line on stderr: " + OneLine(*last_line);
  return why;
}

std::string LastStderrLine(const std::string& text) {
  std::string last;
  size_t pos = 0;
  for (size_t nl; (nl = text.find('\n', pos)) != std::string::npos; pos = nl + 1) {
    std::string line = text.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) last = std::move(line);
  }
  if (pos < text.size()) last = text.substr(pos);
  return last;
}

// ---------------------------------------------------------------- groups

namespace {

// Whether the missions of point `index`'s group fly one flight until the
// first failure: a phase failure, and nothing in the flight drawn from the
// seed (which the phase and the loss change).
bool Shareable(const SweepDefinition& d, long long index) {
  WorldSpec s;
  try {
    s = PointSpec(d, DecodePoint(d, index));
  } catch (const std::exception&) {
    return false;
  }
  if (!s.formation.enabled || s.failures.empty() || std::isnan(s.failures[0].phase_rad)) return false;
  for (const engine::NoiseConfig* n : {&s.noise.position, &s.noise.attitude, &s.noise.velocity, &s.noise.rate})
    if (n->sigma != 0.0) return false;
  return s.formation.comm.drop_rate == 0.0;
}

}  // namespace

std::vector<std::vector<long long>> MissionGroups(const SweepDefinition& d, const std::vector<long long>& indices,
                                                  bool share) {
  std::vector<std::vector<long long>> groups;
  if (!share || d.theta_rad.empty()) {
    for (long long i : indices) groups.push_back({i});
    return groups;
  }
  // Every coordinate but theta and the loss, in order of first appearance.
  std::map<std::vector<int>, size_t> slot;
  std::vector<std::vector<long long>> by_key;
  for (long long i : indices) {
    const SweepPoint p = DecodePoint(d, i);
    std::vector<int> key{p.combo, p.seed_rep};
    key.insert(key.end(), p.sets.begin(), p.sets.end());
    const auto it = slot.emplace(key, by_key.size()).first;
    if (it->second == by_key.size()) by_key.emplace_back();
    by_key[it->second].push_back(i);
  }
  for (auto& g : by_key) {
    if (g.size() > 1 && Shareable(d, g.front())) {
      groups.push_back(std::move(g));
    } else {
      for (long long i : g) groups.push_back({i});
    }
  }
  return groups;
}

// ---------------------------------------------------------------- the shared flight

namespace {

// The forked missions of the flight this process flies, and where its own
// stderr goes: what the signal handler below reads, so plain data.
struct InFlight {
  pid_t pid;
  int err;  // the mission's stderr (a memory file, the shared flight's lines first)
  int row;  // its journal line, written before it exits
  int target;
};
constexpr int kMaxInFlight = 64;
InFlight g_flight[kMaxInFlight];
int g_nflight = 0;
int g_log = -1;         // this process's stdout and stderr while it flies a shared flight
int g_err = -1;         // the sweep's pipe for them (the runner reads the last lines there)
off_t g_forwarded = 0;  // what of g_log is in g_err already
int g_result = -1;      // the rows' pipe
struct sigaction g_old[5];
constexpr int kFatal[5] = {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL};

// Copies file `from` from offset `off` up to `end` (or its end) to
// descriptor `to`; async-signal-safe. Returns the offset reached.
off_t CopyOut(int from, off_t off, int to, off_t end = -1) {
  char buf[4096];
  for (;;) {
    const size_t want = end < 0 ? sizeof buf : static_cast<size_t>(std::min<off_t>(sizeof buf, end - off));
    if (want == 0) return off;
    const ssize_t n = ::pread(from, buf, want, off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return off;
    for (ssize_t w = 0; w < n;) {
      const ssize_t k = ::write(to, buf + w, static_cast<size_t>(n - w));
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0) return off + w;
      w += k;
    }
    off += n;
  }
}

void ForwardLog() {
  if (g_log >= 0 && g_err >= 0) g_forwarded = CopyOut(g_log, g_forwarded, g_err);
}

// A fatal signal in the shared flight (a library's failed assertion): its
// last lines go to the sweep, the missions forked from it finish and their
// rows are sent, then the process dies of the signal as it would have. (A
// forked mission that dies too has no row: the sweep gives it this
// process's reason, the one the mission's own flight shared up to here.)
void OnFatal(int sig) {
  ForwardLog();
  for (int k = 0; k < g_nflight; ++k) {
    int st = 0;
    pid_t w;
    while ((w = ::waitpid(g_flight[k].pid, &st, 0)) < 0 && errno == EINTR) {
    }
    if (w > 0 && WIFEXITED(st) && WEXITSTATUS(st) == 0) CopyOut(g_flight[k].row, 0, g_result);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void InstallFatal() {
  struct sigaction a = {};
  a.sa_handler = OnFatal;
  a.sa_flags = SA_RESETHAND | SA_NODEFER;
  sigemptyset(&a.sa_mask);
  for (int k = 0; k < 5; ++k) sigaction(kFatal[k], &a, &g_old[k]);
}

void RestoreFatal() {
  for (int k = 0; k < 5; ++k) sigaction(kFatal[k], &g_old[k], nullptr);
}

std::string ReadFile(int fd) {
  std::string s;
  char buf[65536];
  for (off_t off = 0;;) {
    const ssize_t n = ::pread(fd, buf, sizeof buf, off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    s.append(buf, static_cast<size_t>(n));
    off += n;
  }
  return s;
}

bool Send(int fd, const std::string& line) {
  try {
    engine::WriteAll(fd, line.data(), line.size(), "the worker pipe");
    return true;
  } catch (const engine::WriteError&) {
    return false;
  }
}

// One shared flight and the missions forked from it.
class SharedFlight {
 public:
  struct Target {
    long long index;
    vehicles::FailureSpec failure;
    uint64_t seed;
  };

  SharedFlight(const SweepDefinition& d, std::vector<Target> targets, int task, int result, int slots)
      : d_(d), targets_(std::move(targets)), task_(task), result_(result), slots_(slots) {}

  // Flies it; false when the rows' pipe is gone.
  bool Fly(const WorldSpec& spec);

 private:
  void OnCross(int k);
  // Collects the forked missions that ended: those that have (wait 0), at
  // least one (1), all of them (2).
  void Reap(int wait);
  void Finish(int k, pid_t w, int status);

  const SweepDefinition& d_;
  std::vector<Target> targets_;
  int task_, result_;
  int slots_;  // forked missions at once
  std::unique_ptr<Simulation> sim_;
  std::vector<char> forked_;     // per target: a copy took its failure
  std::vector<char> from_zero_;  // per target: no copy could be made (fork failed): flown alone after
  size_t taken_ = 0;
  int mission_ = -1;  // in a copy: the target it flies
  bool ok_ = true;
  std::chrono::steady_clock::time_point t0_;
};

void SharedFlight::Finish(int k, pid_t w, int status) {
  InFlight& f = g_flight[k];
  std::string line = ReadFile(f.row);
  if (!(w > 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0 && !line.empty())) {
    const std::string last = LastStderrLine(ReadFile(f.err));
    SweepRow r = ErrorRow(d_, targets_[f.target].index, AbortedReason(w > 0, status, last.empty() ? nullptr : &last));
    line = JournalLine(r);
  }
  if (!Send(result_, line)) ok_ = false;
  ::close(f.err);
  ::close(f.row);
  g_flight[k] = g_flight[--g_nflight];
}

void SharedFlight::Reap(int wait) {
  // This process's only children are the missions forked from its flight.
  for (int got = 0; g_nflight > 0;) {
    int status = 0;
    const pid_t w = ::waitpid(-1, &status, wait == 2 || (wait == 1 && got == 0) ? 0 : WNOHANG);
    if (w == 0) return;
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) {  // none left to wait for (not expected): their rows are lost, as a mission's process is
      while (g_nflight > 0) Finish(g_nflight - 1, -1, 0);
      return;
    }
    for (int k = 0; k < g_nflight; ++k)
      if (g_flight[k].pid == w) {
        Finish(k, w, status);
        ++got;
        break;
      }
  }
}

void SharedFlight::OnCross(int k) {
  while (g_nflight >= std::min(slots_, kMaxInFlight)) Reap(1);
  std::fflush(stdout);
  std::fflush(stderr);
  ForwardLog();
  const off_t upto = g_forwarded;  // the flight's lines up to here (it writes on in the parent)
  const int err = ::memfd_create("raven-mission-stderr", MFD_CLOEXEC);
  const int row = ::memfd_create("raven-mission-row", MFD_CLOEXEC);
  const pid_t parent = ::getpid();
  const pid_t pid = err >= 0 && row >= 0 ? ::fork() : -1;
  if (pid < 0) {
    if (err >= 0) ::close(err);
    if (row >= 0) ::close(row);
    from_zero_[k] = 1;
    return;
  }
  if (pid == 0) {
    RestoreFatal();
#ifdef __linux__
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed sweep takes its missions with it
    if (::getppid() != parent) ::_exit(0);
#endif
    CopyOut(g_log, 0, err, upto);  // the shared flight's lines are this mission's too
    ::dup2(err, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    ::close(err);
    for (int fd : {g_log, g_err, task_, result_}) ::close(fd);
    for (int j = 0; j < g_nflight; ++j) {
      ::close(g_flight[j].err);
      ::close(g_flight[j].row);
    }
    g_nflight = 0;
    g_log = g_err = -1;
    result_ = row;
    mission_ = k;
    t0_ = std::chrono::steady_clock::now();
    sim_->take_first_failure(targets_[k].failure, targets_[k].seed);
    return;
  }
  g_flight[g_nflight++] = InFlight{pid, err, row, k};
  forked_[k] = 1;
  ++taken_;
}

bool SharedFlight::Fly(const WorldSpec& spec) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    sim_ = std::make_unique<Simulation>(spec);
    AttachControllers(d_, targets_[0].index, *sim_);
  } catch (const std::exception&) {
    // What each mission alone says of it.
    for (const Target& t : targets_)
      if (!Send(result_, JournalLine(RunPoint(d_, t.index)))) return false;
    return true;
  }
  forked_.assign(targets_.size(), 0);
  from_zero_.assign(targets_.size(), 0);
  std::vector<double> phases;
  for (const Target& t : targets_) phases.push_back(t.failure.phase_rad);
  sim_->hold_first_failure(phases, [this](int k) { OnCross(k); });

  // This process's stdout and stderr into a memory file, forwarded to the
  // sweep's pipe as it flies: each mission forked from it starts its own
  // stderr with them.
  std::fflush(stdout);
  std::fflush(stderr);
  g_result = result_;
  g_err = ::dup(STDERR_FILENO);
  g_log = ::memfd_create("raven-shared-flight", MFD_CLOEXEC);
  g_forwarded = 0;
  ::dup2(g_log, STDOUT_FILENO);
  ::dup2(g_log, STDERR_FILENO);
  InstallFatal();

  RunOptions ro;
  ro.stop_after_failure_s = d_.after_failure_s;
  ro.progress = false;
  ro.scenario_path = d_.world_path;
  long long steps = 0;
  ro.observer = [&](const Simulation&) {
    if (mission_ >= 0) return;
    if (g_nflight > 0) Reap(0);
    if (++steps % 256 == 0) ForwardLog();
  };
  // Once every mission has its copy, the shared flight's own end is no one's.
  ro.stop = [&] { return mission_ < 0 && taken_ == targets_.size(); };
  RunSummary s;
  std::string error;
  bool flown = true;
  try {
    s = sim_->run(ro);
  } catch (const std::exception& e) {
    error = e.what();
    flown = false;
  }
  if (mission_ >= 0) {  // a forked mission: its row, and away
    const Target& t = targets_[mission_];
    SweepRow r = flown ? OutcomeRow(d_, t.index, s, t.seed) : ErrorRow(d_, t.index, error);
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    std::fflush(stdout);
    std::fflush(stderr);
    const int code = Send(result_, JournalLine(r)) ? 0 : 1;
    ::_exit(code);
  }
  ForwardLog();
  Reap(2);
  std::fflush(stdout);
  std::fflush(stderr);
  ForwardLog();
  RestoreFatal();
  ::dup2(g_err, STDOUT_FILENO);
  ::dup2(g_err, STDERR_FILENO);
  ::close(g_err);
  ::close(g_log);
  g_err = g_log = -1;
  // The missions whose phase was never crossed flew the shared flight to its end.
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (size_t k = 0; k < targets_.size() && ok_; ++k) {
    if (forked_[k]) continue;
    SweepRow r;
    if (from_zero_[k])
      r = RunPoint(d_, targets_[k].index);
    else
      r = flown ? OutcomeRow(d_, targets_[k].index, s, targets_[k].seed) : ErrorRow(d_, targets_[k].index, error);
    if (!from_zero_[k]) r.wall_s = wall;
    if (!Send(result_, JournalLine(r))) ok_ = false;
  }
  sim_.reset();
  return ok_;
}

}  // namespace

bool FlyGroup(const SweepDefinition& d, const std::vector<long long>& group, int task, int result, int slots) {
  if (group.size() == 1 || slots < 1) {
    for (long long i : group)
      if (!Send(result, JournalLine(RunPoint(d, i)))) return false;
    return true;
  }
  // The shared flight is the first point's; a point whose first failure is
  // not a phase failure of the same vehicle flies alone.
  std::vector<SharedFlight::Target> targets;
  WorldSpec first;
  for (long long i : group) {
    WorldSpec s;
    bool ok = true;
    try {
      s = PointSpec(d, DecodePoint(d, i));
    } catch (const std::exception&) {
      ok = false;
    }
    ok = ok && !s.failures.empty() && !std::isnan(s.failures[0].phase_rad) &&
         (targets.empty() || s.failures[0].vehicle == first.failures[0].vehicle);
    if (!ok) {
      if (!Send(result, JournalLine(RunPoint(d, i)))) return false;
      continue;
    }
    if (targets.empty()) first = s;
    targets.push_back({i, s.failures[0], s.seed});
  }
  if (targets.empty()) return true;
  SharedFlight f(d, std::move(targets), task, result, slots);
  return f.Fly(first);
}

}  // namespace raven::worlds::internal
