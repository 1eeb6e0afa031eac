// Env and VecEnv (env.h): a Simulation flown one controller period at a time
// with a user's actions, and n of them on a pool of threads.
#include "worlds/sim/env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/cores.h"
#include "engine/delay_line.h"
#include "engine/format.h"

namespace raven::worlds {

std::string ActionLevelName(ActionLevel level) {
  switch (level) {
    case ActionLevel::kBuiltin:
      return "builtin";
    case ActionLevel::kRotorThrusts:
      return "rotor_thrusts";
    case ActionLevel::kCollectiveAndTorques:
      return "collective_and_torques";
    case ActionLevel::kPosition:
      return "position";
    case ActionLevel::kAttitude:
      return "attitude";
  }
  return "?";
}

ActionLevel ParseActionLevel(const std::string& name) {
  for (ActionLevel l : {ActionLevel::kBuiltin, ActionLevel::kRotorThrusts, ActionLevel::kCollectiveAndTorques,
                        ActionLevel::kPosition, ActionLevel::kAttitude})
    if (ActionLevelName(l) == name) return l;
  throw std::invalid_argument("level: unknown action level '" + name +
                              "' (known: rotor_thrusts, collective_and_torques, attitude, position, builtin)");
}

Env::Env(WorldSpec spec, EnvOptions options) : spec_(std::move(spec)), options_(std::move(options)) {
  const int n = static_cast<int>(spec_.vehicles.size());
  if (options_.vehicles.empty())
    for (int i = 0; i < n; ++i) flown_.push_back(i);
  for (int i : options_.vehicles) {
    if (i < 0 || i >= n)
      throw std::out_of_range("vehicles: vehicle " + std::to_string(i) + " does not exist (the world has " +
                              std::to_string(n) + ")");
    if (std::find(flown_.begin(), flown_.end(), i) != flown_.end())
      throw std::invalid_argument("vehicles: vehicle " + std::to_string(i) + " is given twice");
    flown_.push_back(i);
  }
  const long long whole = engine::WholeSteps(spec_.duration_s, spec_.dt_s);
  total_steps_ = whole >= 0 ? whole : static_cast<long long>(std::ceil(spec_.duration_s / spec_.dt_s));
  reset();
}

void Env::reset(std::optional<uint64_t> seed) {
  if (seed) spec_.seed = *seed;
  seed_ = spec_.seed;
  sim_ = std::make_unique<Simulation>(spec_);
  actions_.assign(flown_.size(), vehicles::Vec4::Zero());
  events_seen_ = 0;
  why_.clear();
  if (options_.level == ActionLevel::kBuiltin) return;
  for (size_t k = 0; k < flown_.size(); ++k)
    sim_->set_controller(flown_[k], options_.level, [this, k](const ControllerInput&) { return actions_[k]; });
}

void Env::step(const double* action, size_t size) {
  if (terminated() || truncated())
    throw std::logic_error("step: the episode has ended (" +
                           (terminated() ? why_ : std::string("truncated at the duration")) + "); call reset()");
  if (size != action_size())
    throw std::invalid_argument("action: expected " + std::to_string(action_size()) + " numbers (" +
                                std::to_string(flown_.size()) + " vehicles x " +
                                std::to_string(action_size() ? kActionSize : 0) + ", " +
                                ActionLevelName(options_.level) + "), got " + std::to_string(size));
  for (size_t j = 0; j < size; ++j)
    if (!std::isfinite(action[j]))
      throw std::invalid_argument("action: entry " + std::to_string(j % kActionSize) + " of vehicle " +
                                  spec_.vehicles[flown_[j / kActionSize]].name + " is " +
                                  (std::isnan(action[j]) ? "NaN"
                                   : action[j] > 0       ? "+Inf"
                                                         : "-Inf") +
                                  "; actions must be finite");
  for (size_t k = 0; k < actions_.size() && size; ++k)
    actions_[k] = Eigen::Map<const Eigen::Vector4d>(action + kActionSize * k);
  do {
    sim_->step();
    check_end();
  } while (!sim_->control_due() && !terminated() && sim_->steps() < total_steps_);
}

void Env::check_end() {
  if (sim_->fault()) {
    why_ = "fault: " + sim_->fault()->describe();
    return;
  }
  for (int i : flown_) {
    if (options_.end_on_crash && sim_->crashed(i))
      why_ = "crash: " + spec_.vehicles[i].name;
    else if (options_.end_on_down && sim_->down(i))
      why_ = "down: " + spec_.vehicles[i].name;
    if (!why_.empty()) return;
  }
  const auto& ev = sim_->events();
  for (; events_seen_ < ev.size(); ++events_seen_) {
    const Event& e = ev[events_seen_];
    if (!options_.end_on_collision || e.kind != "collision") continue;
    for (int i : flown_)
      if (e.vehicle == spec_.vehicles[i].name) {
        why_ = "collision: " + e.vehicle + " (" + e.detail + ")";
        ++events_seen_;
        return;
      }
  }
}

void Env::observation(double* out) const {
  for (size_t k = 0; k < flown_.size(); ++k) {
    const int i = flown_[k];
    const vehicles::Measurement m = sim_->next_measurement(i);
    Eigen::Vector2d v;
    const Eigen::Vector4d c = sim_->next_command(i, &v);
    double* o = out + kObservationSize * k;
    Eigen::Vector3d::Map(o) = m.p_W;
    Eigen::Vector3d::Map(o + 3) = m.v_W;
    Eigen::Vector3d::Map(o + 6) = m.rpy;
    Eigen::Vector3d::Map(o + 9) = m.w_B;
    Eigen::Vector4d::Map(o + 12) = c;
    Eigen::Vector2d::Map(o + 16) = v;
  }
}

VecEnv::VecEnv(const WorldSpec& spec, int n, const EnvOptions& options, uint64_t seed, int threads) : seed_(seed) {
  if (n < 1) throw std::invalid_argument("n: a VecEnv needs at least 1 copy, got " + std::to_string(n));
  if (threads < 0)
    throw std::invalid_argument("threads: must be at least 1 (or 0: all cores), got " + std::to_string(threads));
  for (int k = 0; k < n; ++k) {
    WorldSpec s = spec;
    s.seed = seed + k;
    envs_.push_back(std::make_unique<Env>(std::move(s), options));
  }
  episodes_.assign(n, 0);
  final_obs_.assign(n, std::vector<double>());
  final_why_.assign(n, std::string());
  errors_.assign(n, std::string());
  const int t = std::min(n, threads > 0 ? threads : std::max(1, engine::CoresAvailable()));
  for (int w = 1; w < t; ++w)
    workers_.emplace_back([this, w] {
      long long seen = 0;
      for (;;) {
        {
          std::unique_lock<std::mutex> lock(mutex_);
          start_.wait(lock, [&] { return stop_ || round_ != seen; });
          if (stop_) return;
          seen = round_;
        }
        run_range(w);
        std::lock_guard<std::mutex> lock(mutex_);
        if (--pending_ == 0) done_.notify_one();
      }
    });
}

VecEnv::~VecEnv() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (std::thread& t : workers_) t.join();
}

// Copies [w n / T, (w + 1) n / T) of the current job, T = threads().
void VecEnv::run_range(int w) {
  const int n = size(), T = threads();
  const size_t na = action_size(), no = observation_size();
  for (int k = w * n / T; k < (w + 1) * n / T; ++k) {
    Env& e = *envs_[k];
    try {
      if (job_ == 1) {
        e.reset(seed_ + k);
        episodes_[k] = 0;
      } else {
        e.step(actions_ + na * k, na);
        terminated_[k] = e.terminated();
        truncated_[k] = e.truncated();
        if (terminated_[k] || truncated_[k]) {
          final_obs_[k].resize(no);
          e.observation(final_obs_[k].data());
          final_why_[k] = e.terminated() ? e.termination() : "truncated";
          e.reset(seed_ + k + static_cast<uint64_t>(size()) * static_cast<uint64_t>(++episodes_[k]));
        }
      }
      e.observation(obs_ + no * k);
    } catch (const std::exception& ex) {
      errors_[k] = ex.what();
    }
  }
}

void VecEnv::parallel(int job) {
  job_ = job;
  std::fill(errors_.begin(), errors_.end(), std::string());
  if (!workers_.empty()) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = static_cast<int>(workers_.size());
    ++round_;
  }
  start_.notify_all();
  run_range(0);
  if (!workers_.empty()) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return pending_ == 0; });
  }
  for (int k = 0; k < size(); ++k)
    if (!errors_[k].empty()) throw std::runtime_error("copy " + std::to_string(k) + ": " + errors_[k]);
}

void VecEnv::reset(uint64_t seed, double* obs) {
  seed_ = seed;
  obs_ = obs;
  parallel(1);
}

void VecEnv::step(const double* actions, size_t size, double* obs, uint8_t* terminated, uint8_t* truncated) {
  const size_t na = action_size();
  if (size != na * envs_.size())
    throw std::invalid_argument("actions: expected " + std::to_string(envs_.size()) + " x " + std::to_string(na) +
                                " numbers, got " + std::to_string(size));
  for (size_t j = 0; j < size; ++j)
    if (!std::isfinite(actions[j]))
      throw std::invalid_argument("actions: copy " + std::to_string(j / na) + ", entry " + std::to_string(j % na) +
                                  " is " + (std::isnan(actions[j]) ? "NaN" : "infinite") + "; actions must be finite");
  actions_ = actions;
  obs_ = obs;
  terminated_ = terminated;
  truncated_ = truncated;
  parallel(2);
}

}  // namespace raven::worlds
