#include "worlds/mission_render/mission_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>

#include "engine/format.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/video.h"
#include "engine/log.h"
#include "vehicles/rotor.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {

namespace fs = std::filesystem;

render::Scene SceneFromSpec(const WorldSpec& spec) {
  render::Scene s;
  s.title = spec.name;
  s.room_m = spec.room.size_m;
  s.walls = spec.room.walls;
  for (const ObstacleSpec& o : spec.obstacles) {
    render::ObstacleGeom g;
    g.type = o.type == "box" ? render::ObstacleGeom::Type::kBox : render::ObstacleGeom::Type::kPillar;
    g.position_m = o.position_m;
    g.radius_m = o.radius_m;
    g.height_m = o.height_m;
    g.size_m = o.size_m;
    s.obstacles.push_back(g);
  }
  for (size_t i = 0; i < spec.vehicles.size(); ++i) {
    const VehicleSpec& v = spec.vehicles[i];
    render::VehicleGeom g;
    g.name = v.name;
    g.arm_m = v.params.arm_m;
    g.rotor_radius_m = v.params.rotor_radius_m;
    g.body_height_m = v.params.body_height_m;
    g.colour = render::VehiclePalette(static_cast<int>(i));
    const auto m = vehicles::RotorSetModel::FromParams(v.params, spec.physics.gravity_mps2);
    for (int k = 0; k < 4; ++k) g.hubs_B[k] = m.p_B[k];
    s.vehicles.push_back(g);
  }
  return s;
}

using engine::Fixed;

std::string ValidateRenderOptions(const WorldSpec& spec, const RenderOptions& o) {
  std::string bad = render::ValidateVideoSize(o.width, o.height);
  if (!bad.empty()) return "--size: " + bad;
  // At least one frame a second of simulated time (a slower video is a few
  // stills, and ffmpeg refuses a rate near 0), at most 240.
  if (!(o.fps >= 1.0) || o.fps > 240.0)
    return "--fps: must be in [1, 240] frames per second, got " + engine::Significant(o.fps, 6);
  bad = render::ValidateCameraName(SceneFromSpec(spec), o.camera);
  if (!bad.empty()) return "--camera: " + bad;
  bad = ValidateRenderFrom(spec, o.from_s, o.fps);
  if (!bad.empty()) return "--from: " + bad;
  bad = render::CheckFont();
  if (!bad.empty()) return bad;
  if (!o.video_path.empty() && render::FindExecutable("ffmpeg").empty())
    return "ffmpeg not found on PATH; it is needed for " + o.video_path + " (apt-get install ffmpeg)";
  // The outputs last, as checking them creates their folders; when the
  // frames' folder is refused, the video's folders made for it go again.
  std::vector<fs::path> made;  // the video's folders that are not there yet, deepest first
  std::error_code ec;
  if (!o.video_path.empty())
    for (fs::path p = fs::absolute(o.video_path, ec).parent_path(); !p.empty() && !fs::exists(p, ec);
         p = p.parent_path())
      made.push_back(p);
  if (!o.video_path.empty()) {
    bad = engine::CheckWritableFile(o.video_path, "--out");
    if (!bad.empty()) return bad;
  }
  if (!o.frames_dir.empty()) {
    bad = engine::CheckWritableDir(o.frames_dir, "--frames-dir");
    if (!bad.empty()) {
      for (const fs::path& p : made) fs::remove(p, ec);  // only an empty folder goes
      return bad;
    }
  }
  return "";
}

std::string ValidateRenderFrom(const WorldSpec& spec, double from_s, double fps) {
  const double d = spec.duration_s;
  if (!std::isfinite(from_s) || from_s < 0.0 || from_s >= d)
    return "must be at least 0 and below the duration (" + engine::Significant(d, 6) + " s), got " +
           engine::Significant(from_s, 6);
  // The first frame at or after from_s must come before the end.
  const double first = std::ceil(from_s * fps - 1e-6) / fps;
  if (first > d + 1e-9)
    return engine::Significant(from_s, 6) + " s leaves no frame: at " + engine::Significant(fps, 4) +
           " fps the last one is at " + Fixed(std::floor(d * fps + 1e-9) / fps, 3) + " s";
  return "";
}

struct MissionRenderer::Impl {
  std::unique_ptr<render::Renderer> renderer;
  std::unique_ptr<render::VideoEncoder> video;
  std::vector<std::deque<std::pair<double, Eigen::Vector3d>>> trails;
  long long next_frame = 0;  // index of the next frame due
  // Collisions and crashes: where and when, and how many of the run's events were seen.
  std::vector<std::pair<double, Eigen::Vector3d>> contacts;
  size_t events_seen = 0, contacts_seen = 0;
  std::vector<std::string> obstacle_names;  // parallel to the scene's obstacles
};

namespace {

bool IsContact(const Event& e) { return e.kind == "collision" || e.kind == "crash"; }

// The other body an event names: "... (NAME)" for a collision, "hit NAME at ..." for a crash.
std::string OtherBody(const Event& e) {
  if (e.kind == "collision") {
    const size_t open = e.detail.rfind('('), close = e.detail.rfind(')');
    if (open != std::string::npos && close != std::string::npos && close > open)
      return e.detail.substr(open + 1, close - open - 1);
  } else if (e.detail.rfind("hit ", 0) == 0) {
    const size_t at = e.detail.rfind(" at ");
    if (at != std::string::npos && at > 4) return e.detail.substr(4, at - 4);
  }
  return "";
}

// The point of the obstacle's surface nearest p [m] (p itself inside it).
Eigen::Vector3d NearestOn(const render::ObstacleGeom& o, const Eigen::Vector3d& p) {
  if (o.type == render::ObstacleGeom::Type::kBox) {
    const Eigen::Vector3d lo = o.position_m - 0.5 * o.size_m, hi = o.position_m + 0.5 * o.size_m;
    return p.cwiseMax(lo).cwiseMin(hi);
  }
  Eigen::Vector3d q = p;
  q.z() = std::clamp(p.z(), o.position_m.z(), o.position_m.z() + o.height_m);
  const Eigen::Vector2d r = p.head<2>() - o.position_m.head<2>();
  if (r.norm() > o.radius_m) q.head<2>() = o.position_m.head<2>() + o.radius_m * r.normalized();
  return q;
}

}  // namespace

MissionRenderer::MissionRenderer(const WorldSpec& spec, const RenderOptions& opts)
    : impl_(std::make_unique<Impl>()), scene_(SceneFromSpec(spec)), opts_(opts) {
  const std::string bad = ValidateRenderOptions(spec, opts);
  if (!bad.empty()) throw std::runtime_error(bad);
  render::RendererOptions ro;
  ro.width = opts.width;
  ro.height = opts.height;
  ro.aa = opts.aa;
  ro.samples = opts.samples;
  impl_->renderer = std::make_unique<render::Renderer>(ro);
  impl_->trails.resize(scene_.vehicles.size());
  for (const ObstacleSpec& o : spec.obstacles) impl_->obstacle_names.push_back(o.name);
  if (!opts.video_path.empty()) {
    render::VideoOptions vo;
    vo.width = opts.width;
    vo.height = opts.height;
    vo.fps = opts.fps;
    impl_->video = std::make_unique<render::VideoEncoder>(opts.video_path, vo);
  }
}

MissionRenderer::~MissionRenderer() = default;

void MissionRenderer::sample_trails(const Simulation& sim) {
  const double t = sim.time_s();
  const int n = std::min<int>(sim.num_vehicles(), static_cast<int>(scene_.vehicles.size()));
  for (int i = 0; i < n; ++i) {
    auto& trail = impl_->trails[i];
    if (trail.empty() || trail.back().first < t) trail.emplace_back(t, sim.vehicle_state(i).p_WB);
    while (!trail.empty() && trail.front().first < t - opts_.trail_s) trail.pop_front();
  }
}

// The contact point of each new collision or crash: between the two
// vehicles, on the obstacle's surface nearest the vehicle, on the wall or
// the floor; where the vehicle is for a crash by tilt. Collision and crash
// events are only ever appended ("down" events are inserted back in time),
// so the ones not yet seen are the last ones of their kinds.
void MissionRenderer::note_contacts(const Simulation& sim) {
  const auto& ev = sim.events();
  if (ev.size() == impl_->events_seen) return;
  impl_->events_seen = ev.size();
  size_t count = 0;
  for (const Event& e : ev) {
    if (!IsContact(e) || count++ < impl_->contacts_seen) continue;
    int i = -1;
    for (size_t k = 0; k < scene_.vehicles.size(); ++k)
      if (scene_.vehicles[k].name == e.vehicle) i = static_cast<int>(k);
    if (i < 0 || i >= sim.num_vehicles()) continue;
    const Eigen::Vector3d p = sim.vehicle_state(i).p_WB;
    const std::string other = OtherBody(e);
    const double hx = 0.5 * scene_.room_m.x(), hy = 0.5 * scene_.room_m.y();
    Eigen::Vector3d c = p;
    if (other == "floor")
      c.z() = 0.0;
    else if (other == "wall+x")
      c.x() = hx;
    else if (other == "wall-x")
      c.x() = -hx;
    else if (other == "wall+y")
      c.y() = hy;
    else if (other == "wall-y")
      c.y() = -hy;
    for (size_t k = 0; k < scene_.vehicles.size() && static_cast<int>(k) < sim.num_vehicles(); ++k)
      if (scene_.vehicles[k].name == other) c = 0.5 * (p + sim.vehicle_state(static_cast<int>(k)).p_WB);
    for (size_t k = 0; k < impl_->obstacle_names.size() && k < scene_.obstacles.size(); ++k)
      if (impl_->obstacle_names[k] == other) c = NearestOn(scene_.obstacles[k], p);
    impl_->contacts.emplace_back(e.t_s, c);
  }
  impl_->contacts_seen = count;
}

render::FrameState MissionRenderer::frame_state(const Simulation& sim) {
  render::FrameState f;
  const double t = sim.time_s();
  f.t_s = t;
  sample_trails(sim);
  note_contacts(sim);
  const int n = std::min<int>(sim.num_vehicles(), static_cast<int>(scene_.vehicles.size()));
  for (int i = 0; i < n; ++i) {
    render::VehicleFrame v;
    const engine::BodyState b = sim.vehicle_state(i);
    v.p_W = b.p_WB;
    v.q_WB = b.q_WB;
    v.lambda = sim.rotor_state(i).lambda;
    v.command_W = sim.command(i);
    v.crashed = sim.crashed(i);
    v.down = sim.down(i);
    for (const auto& [ts, p] : impl_->trails[i]) v.trail_W.push_back(p);
    f.vehicles.push_back(std::move(v));
  }
  for (const auto& [tc, p] : impl_->contacts) {
    const double age = t - tc;
    if (age < -1e-9 || age > kContactHoldS + kContactFadeS) continue;
    render::ContactMark k;
    k.p_W = p;
    k.strength = static_cast<float>(age <= kContactHoldS ? 1.0 : 1.0 - (age - kContactHoldS) / kContactFadeS);
    f.contacts.push_back(k);
  }
  for (const auto& l : opts_.overlay) f.overlay.push_back(l);
  // Under the thesis's models the frame says so (bullet is the default).
  if (sim.spec().physics.dynamics != vehicles::Dynamics::Bullet)
    f.overlay.push_back(std::string("dynamics: ") + vehicles::DynamicsName(sim.spec().physics.dynamics));
  // The health monitor's decisions and the mission manager's policy, while
  // they are on: which vehicles are degraded or retired now.
  if (sim.spec().health.enabled) {
    std::string line = "health:";
    bool any = false;
    for (int i = 0; i < n; ++i)
      if (sim.degraded(i) || sim.retired(i)) {
        line +=
            std::string(any ? ", " : " ") + sim.spec().vehicles[i].name + (sim.retired(i) ? " retired" : " degraded");
        any = true;
      }
    if (!any) line += " all healthy";
    const formation::MissionPolicy p = sim.spec().mission.manager.policy;
    if (p != formation::MissionPolicy::kNone)
      line += std::string("   mission policy: ") + formation::MissionPolicyName(p);
    f.overlay.push_back(line);
  }
  // The latest events, newest last.
  const auto& ev = sim.events();
  const size_t first = ev.size() > 4 ? ev.size() - 4 : 0;
  for (size_t k = first; k < ev.size(); ++k)
    f.overlay.push_back(Fixed(ev[k].t_s, 2) + " s  " + ev[k].vehicle + "  " + ev[k].kind + ": " + ev[k].detail);
  return f;
}

const render::Image* MissionRenderer::observe(const Simulation& sim) {
  const double t = sim.time_s();
  // Frame k is due at k / fps of simulated time, whatever the physics rate.
  note_contacts(sim);
  const double due = impl_->next_frame / opts_.fps;
  if (t + 1e-9 < due) return nullptr;
  impl_->next_frame = static_cast<long long>(std::floor(t * opts_.fps + 1e-6)) + 1;
  // Before --from: the trails still grow, so the first frame shows them whole.
  if (t + 1e-9 < opts_.from_s) {
    sample_trails(sim);
    return nullptr;
  }
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const render::FrameState f = frame_state(sim);
  const render::Camera cam =
      render::CameraByName(scene_, f, opts_.camera, static_cast<double>(opts_.width) / opts_.height);
  const render::Image& img = impl_->renderer->render(scene_, f, cam, opts_.camera);
  const auto t1 = Clock::now();
  if (impl_->video) impl_->video->write(img);
  if (!opts_.frames_dir.empty()) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", frames_);
    render::WritePng((fs::path(opts_.frames_dir) / name).string(), img, 1);
  }
  const auto t2 = Clock::now();
  render_s_ += std::chrono::duration<double>(t1 - t0).count();
  output_s_ += std::chrono::duration<double>(t2 - t1).count();
  ++frames_;
  if (std::isnan(first_frame_s_)) first_frame_s_ = t;
  last_frame_s_ = t;
  return &img;
}

void MissionRenderer::finish() {
  if (!impl_->video) return;
  const auto t0 = std::chrono::steady_clock::now();
  impl_->video->finish();
  output_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  impl_->video.reset();
}

}  // namespace raven::worlds
