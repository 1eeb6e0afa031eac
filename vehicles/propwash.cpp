#include "vehicles/propwash.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/plane_grid.h"

namespace raven::vehicles {

namespace {

[[noreturn]] void Bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Wake speed of src at offset s (downstream) and r (off axis), v_h given.
double JetSpeed(const PropwashConfig& cfg, double R, double v_h, double s, double r) {
  if (s <= 0.0 || v_h <= 0.0) return 0.0;  // nothing above the rotor plane
  const double b = R + cfg.spreading_rate * s;
  const double k = cfg.cutoff_widths;
  const double x2 = (r * r) / (b * b);
  if (x2 >= k * k) return 0.0;                                       // nothing beside the wake
  const double growth = 0.5 * (1.0 + s / std::sqrt(s * s + R * R));  // v_h at the disk -> 2 v_h
  const double u_c = (2.0 * R * v_h / b) * growth;                   // momentum flux = T
  const double floor = std::exp(-k * k);
  return u_c * (std::exp(-x2) - floor) / (1.0 - floor);
}

// Sample points on a disk: hub, then a ring at fraction * R.
void DiskPoints(const PropwashConfig& cfg, const RotorDisk& d, std::vector<Eigen::Vector3d>& pts) {
  pts.clear();
  pts.push_back(d.p_W);
  const int ring = cfg.disk_samples - 1;
  if (ring <= 0) return;
  const Eigen::Vector3d a = d.axis_W.normalized();
  const Eigen::Vector3d ref = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = a.cross(ref).normalized(), e2 = a.cross(e1);
  const double rr = cfg.sample_radius_fraction * d.radius_m;
  // The ring's angles are the same on every disk: their cosines and sines
  // once per ring size, not once per disk and step (the same values).
  thread_local int cached_ring = -1;
  thread_local std::vector<std::pair<double, double>> trig;
  if (cached_ring != ring) {
    trig.clear();
    for (int k = 0; k < ring; ++k) {
      const double phi = 2.0 * M_PI * k / ring;
      trig.emplace_back(std::cos(phi), std::sin(phi));
    }
    cached_ring = ring;
  }
  for (const auto& [c, sn] : trig) pts.push_back(d.p_W + rr * (c * e1 + sn * e2));
}

}  // namespace

void PropwashConfig::validate() const {
  if (!(rho_kgpm3 > 0.0) || !std::isfinite(rho_kgpm3)) Bad("rho_kgpm3", "must be > 0, got " + Num(rho_kgpm3));
  if (!(spreading_rate > 0.0) || !std::isfinite(spreading_rate))
    Bad("spreading_rate", "must be > 0, got " + Num(spreading_rate));
  if (!(cutoff_widths > 0.0) || !std::isfinite(cutoff_widths))
    Bad("cutoff_widths", "must be > 0, got " + Num(cutoff_widths));
  if (disk_samples < 1) Bad("disk_samples", "must be >= 1, got " + std::to_string(disk_samples));
  if (!(sample_radius_fraction >= 0.0) || !(sample_radius_fraction <= 1.0))
    Bad("sample_radius_fraction", "must be in [0, 1], got " + Num(sample_radius_fraction));
}

double InducedVelocity(double thrust_N, double radius_m, double rho) {
  if (thrust_N <= 0.0 || radius_m <= 0.0) return 0.0;
  return std::sqrt(thrust_N / (2.0 * rho * M_PI * radius_m * radius_m));
}

double WakeWidth(const PropwashConfig& cfg, double radius_m, double s_m) {
  return radius_m + cfg.spreading_rate * std::max(0.0, s_m);
}

double WakeSpeed(const PropwashConfig& cfg, const RotorDisk& src, const Eigen::Vector3d& q_W) {
  const Eigen::Vector3d a = src.axis_W.normalized();
  const Eigen::Vector3d d = q_W - src.p_W;
  const double s = -d.dot(a);
  const double r = (d + s * a).norm();
  return JetSpeed(cfg, src.radius_m, InducedVelocity(src.thrust_N, src.radius_m, cfg.rho_kgpm3), s, r);
}

Eigen::Vector3d WakeVelocityAt(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors,
                               const Eigen::Vector3d& q_W, int exclude_vehicle) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  for (const RotorDisk& src : rotors) {
    if (src.vehicle == exclude_vehicle) continue;
    v -= WakeSpeed(cfg, src, q_W) * src.axis_W.normalized();
  }
  return v;
}

namespace {

// Scratch reused across calls (this runs every physics step); one set per
// thread, so concurrent simulations do not share it.
struct WakeScratch {
  std::vector<Eigen::Vector3d> axis, centre, gaxis;
  std::vector<double> v_h, rho, gradius, reach;
  std::vector<int> group, ids, count;
  std::vector<char> gsame;
  std::vector<std::vector<int>> members, sources;
  engine::PlaneGrid grid;
  Eigen::VectorXd w, sum;            // WakeSpeedInto's result and per-point sums
  std::vector<Eigen::Vector3d> pts;  // a disk's sample points
};

WakeScratch& Scratch() {
  thread_local WakeScratch s;
  return s;
}

// Slack of the vehicle-level pre-test, on the side of running the per-rotor
// test (rounding) [m].
constexpr double kSlack = 1e-9;

// Per source: unit axis and v_h, computed once; per rotor its vehicle group
// (sc.ids: the groups' vehicles in order of appearance); per group the centre
// of its hubs and the radius rho of a sphere around its disks.
void GroupRotors(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors, WakeScratch& sc) {
  const int n = static_cast<int>(rotors.size());
  auto &axis = sc.axis, &centre = sc.centre;
  auto &v_h = sc.v_h, &rho = sc.rho;
  auto &group = sc.group, &ids = sc.ids, &count = sc.count;
  axis.resize(n);
  v_h.resize(n);
  group.resize(n);
  ids.clear();
  for (int j = 0; j < n; ++j) {
    axis[j] = rotors[j].axis_W.normalized();
    v_h[j] = InducedVelocity(rotors[j].thrust_N, rotors[j].radius_m, cfg.rho_kgpm3);
  }
  // Broad phase: a sphere around each vehicle's disks. If the sphere lies
  // wholly above source j's rotor plane, or beside its wake's cut-off even at
  // the sphere's lowest point, no sample point of that vehicle can see the
  // wake (s <= s_c + rho, r >= r_c - rho, and the width grows with s), so
  // the pairs are skipped: the sums are exactly the same, found cheaper.
  for (int i = 0; i < n; ++i) {
    // A vehicle's rotors usually come one after another: try the last group first.
    if (!ids.empty() && ids.back() == rotors[i].vehicle) {
      group[i] = static_cast<int>(ids.size()) - 1;
      continue;
    }
    const auto it = std::find(ids.begin(), ids.end(), rotors[i].vehicle);
    group[i] = static_cast<int>(it - ids.begin());
    if (it == ids.end()) ids.push_back(rotors[i].vehicle);
  }
  const int ng = static_cast<int>(ids.size());
  centre.assign(ng, Eigen::Vector3d::Zero());
  rho.assign(ng, 0.0);
  count.assign(ng, 0);
  for (int i = 0; i < n; ++i) {
    centre[group[i]] += rotors[i].p_W;
    ++count[group[i]];
  }
  for (int g = 0; g < ng; ++g) centre[g] /= count[g];
  for (int i = 0; i < n; ++i)
    rho[group[i]] = std::max(rho[group[i]], (rotors[i].p_W - centre[group[i]]).norm() + rotors[i].radius_m);
}

// Per group its rotors (members), their common axis if they share one
// (gaxis, gsame) and the largest rotor radius (gradius): what the
// vehicle-level pre-test reads.
//
// Vehicle-level pre-test: when all of a source group's rotors share one
// axis a (a rigid vehicle's do), every hub lies within rho_h of its centre,
// so for every rotor j of h: s_max_j <= S = -D.a + rho_h + rho_g and
// r_min_j >= Rm = |D - (D.a) a| - rho_h - rho_g (D = c_g - c_h). If S <= 0,
// or Rm clears the widest cut-off at S, the per-rotor test below would skip
// every rotor of h for g, so it is not run: the same sources, found in
// O(vehicles^2) instead of O(rotors x vehicles). kSlack keeps rounding on
// the side of running the per-rotor test.
void GroupAxes(const std::vector<RotorDisk>& rotors, WakeScratch& sc) {
  const int n = static_cast<int>(rotors.size());
  const int ng = static_cast<int>(sc.ids.size());
  auto& members = sc.members;
  const auto& axis = sc.axis;
  auto& gaxis = sc.gaxis;
  members.resize(ng);
  for (auto& m : members) m.clear();
  gaxis.assign(ng, Eigen::Vector3d::Zero());
  sc.gradius.assign(ng, 0.0);
  sc.gsame.assign(ng, 1);
  for (int j = 0; j < n; ++j) {
    const int h = sc.group[j];
    if (members[h].empty())
      gaxis[h] = axis[j];
    else if (axis[j] != gaxis[h])
      sc.gsame[h] = 0;
    members[h].push_back(j);
    sc.gradius[h] = std::max(sc.gradius[h], rotors[j].radius_m);
  }
}

// Spatial filter over the vehicle-level pre-test, so that a source group
// is tested only against the groups horizontally near it: O(vehicles)
// pairs instead of O(vehicles^2). For a rigid source group h (axis a,
// a_z > B = k S_r) the pre-test passes only if S > 0 and |D_perp| < T,
// where with u = -D.a, c0 = rho_h + rho_max + slack, B = k S_r and
// A = k gradius_h + (B + 1) c0: S = u + c0 > 0 and T <= A + B u. Then
// u > -c0, and for u >= 0, u a_z = -D_z + D_perp.z < (c_h.z - z_min) + A
// + B u, so u < U = (c_h.z - z_min + A) / (a_z - B); tighter, as D_perp
// is normal to a, |D_perp.z| <= |D_perp| sin(tilt) = |D_perp| s_t, so u <
// U = (c_h.z - z_min + A s_t) / (a_z - B s_t) (a level vehicle's wake
// reaches only the vehicles below it, and beside it within c0); hence |D| <
// max(U, c0) (1 + B) + A = reach_h, which bounds the horizontal distance.
// Groups beyond reach_h fail the pre-test, so skipping them skips no
// source: the lists are those of the all-pairs loop (tests/vehicles/
// test_propwash.cpp checks this on random configurations). Sets sc.reach
// (infinite: every group) and builds sc.grid when some reach is finite.
void BoundReach(const PropwashConfig& cfg, bool all_pairs, WakeScratch& sc) {
  const int ng = static_cast<int>(sc.ids.size());
  const auto& centre = sc.centre;
  const auto& rho = sc.rho;
  auto& reach = sc.reach;
  double z_min = INFINITY, rho_max = 0.0;
  for (int g = 0; g < ng; ++g) {
    z_min = std::min(z_min, centre[g].z());
    rho_max = std::max(rho_max, rho[g]);
  }
  reach.assign(ng, INFINITY);
  const double B = cfg.cutoff_widths * cfg.spreading_rate;
  double cell = INFINITY;
  // A few vehicles test every pair faster than a grid is built.
  constexpr int kGridMinVehicles = 12;
  for (int h = 0; h < ng && !all_pairs && ng >= kGridMinVehicles; ++h) {
    const double a_z = sc.gaxis[h].z();
    if (!sc.gsame[h] || !(a_z - B > 1e-3)) continue;  // tilted past the cone's half-angle (or mixed axes): all groups
    const double c0 = rho[h] + rho_max + kSlack;
    const double A = cfg.cutoff_widths * sc.gradius[h] + (B + 1.0) * c0;
    // |D_perp.z| <= |D_perp| sin(tilt), as D_perp is normal to a (s_t: sin(tilt), rounded up).
    const double s_t = std::sqrt(std::max(0.0, 1.0 - a_z * a_z)) + 1e-7;
    if (!(a_z - B * s_t > 1e-3)) continue;
    const double U = std::max((centre[h].z() - z_min + A * s_t) / (a_z - B * s_t), c0);
    reach[h] = (U * (1.0 + B) + A) * (1.0 + 1e-9) + 1e-6;  // margin over the rounding of the pre-test
    cell = std::min(cell, reach[h]);
  }
  if (std::isfinite(cell)) sc.grid.build(centre, cell);
}

// Appends to sc.sources[g] the rotors of group h whose wake may reach group
// g: the vehicle-level pre-test, then the per-rotor one. True if it appended.
bool TestPair(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors, int h, int g, WakeScratch& sc) {
  if (g == h) return false;
  const auto& centre = sc.centre;
  const auto& rho = sc.rho;
  const auto& axis = sc.axis;
  if (sc.gsame[h]) {
    const Eigen::Vector3d D = centre[g] - centre[h];
    const Eigen::Vector3d& a = sc.gaxis[h];
    const double S = -D.dot(a) + rho[h] + rho[g] + kSlack;
    if (S <= 0.0) return false;
    // Rm >= cut-off, as |D_perp|^2 >= (cut-off + rho_h + rho_g + slack)^2 (no square root).
    const double T = cfg.cutoff_widths * (sc.gradius[h] + cfg.spreading_rate * S) + rho[h] + rho[g] + kSlack;
    if (T > 0.0 && (D - D.dot(a) * a).squaredNorm() >= T * T) return false;
  }
  bool any = false;
  for (const int j : sc.members[h]) {
    if (sc.v_h[j] <= 0.0) continue;
    const Eigen::Vector3d d = centre[g] - rotors[j].p_W;
    const double s_max = -d.dot(axis[j]) + rho[g];
    if (s_max <= 0.0) continue;
    const double r_min = (d - d.dot(axis[j]) * axis[j]).norm() - rho[g];
    if (r_min >= cfg.cutoff_widths * (rotors[j].radius_m + cfg.spreading_rate * s_max)) continue;
    sc.sources[g].push_back(j);
    any = true;
  }
  return any;
}

// The broad phase of WakeSpeedAt: per rotor its unit axis, v_h and vehicle
// group; per group the source rotors (ascending) whose wake may reach its
// disks. all_pairs: every pair of groups through the vehicle-level test (the
// reference), else only those the spatial filter leaves. True if any group
// has a source.
bool FindSources(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors, bool all_pairs, WakeScratch& sc) {
  GroupRotors(cfg, rotors, sc);
  const int ng = static_cast<int>(sc.ids.size());
  // sources[g]: the source rotors j (ascending) whose wake may reach group g.
  auto& sources = sc.sources;
  sources.resize(ng);
  for (auto& l : sources) l.clear();
  GroupAxes(rotors, sc);
  BoundReach(cfg, all_pairs, sc);
  bool any_near = false;
  for (int h = 0; h < ng; ++h) {
    // A group none of whose rotors blows (v_h = 0: motors off) is no source.
    bool blows = false;
    for (const int j : sc.members[h]) blows = blows || sc.v_h[j] > 0.0;
    if (!blows) continue;
    // For each g, sources[g] receives h's rotors in ascending h, then j,
    // whatever order the groups g are visited in.
    auto visit = [&](int g) { any_near = TestPair(cfg, rotors, h, g, sc) || any_near; };
    if (std::isfinite(sc.reach[h]))
      sc.grid.for_each_near(sc.centre[h], sc.reach[h], visit);
    else
      for (int g = 0; g < ng; ++g) visit(g);
  }
  // Ascending source order, as the sums below were always taken.
  for (auto& l : sources)
    if (!std::is_sorted(l.begin(), l.end())) std::sort(l.begin(), l.end());
  return any_near;
}

}  // namespace

std::vector<std::vector<int>> WakeSources(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors,
                                          bool all_pairs) {
  WakeScratch& sc = Scratch();
  FindSources(cfg, rotors, all_pairs, sc);
  return sc.sources;
}

namespace {

// WakeSpeedAt into sc.w (no allocation once sized); false when no rotor is
// in another vehicle's wake (all of sc.w zero).
bool WakeSpeedInto(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors, WakeScratch& sc) {
  const int n = static_cast<int>(rotors.size());
  Eigen::VectorXd& w = sc.w;
  w.setZero(n);
  if (!cfg.enabled) return false;
  const bool any_near = FindSources(cfg, rotors, false, sc);
  const auto& axis = sc.axis;
  const auto& group = sc.group;
  const auto& v_h = sc.v_h;
  const auto& sources = sc.sources;
  if (!any_near) return false;  // no vehicle in another's wake
  std::vector<Eigen::Vector3d>& pts = sc.pts;
  Eigen::VectorXd& sum = sc.sum;  // per sample point of the disk: sum of squared axial inflows
  for (int i = 0; i < n; ++i) {
    const RotorDisk& dst = rotors[i];
    const Eigen::Vector3d a_i = dst.axis_W.normalized();
    bool sampled = false;
    for (const int j : sources[group[i]]) {
      const RotorDisk& src = rotors[j];
      if (src.vehicle == dst.vehicle || v_h[j] <= 0.0) continue;
      // Quick bound: every disk point has s <= s_hub + R_i and r >= r_hub - R_i.
      const Eigen::Vector3d d = dst.p_W - src.p_W;
      const double s_hub = -d.dot(axis[j]);
      if (s_hub + dst.radius_m <= 0.0) continue;
      const double r_hub = (d + s_hub * axis[j]).norm();
      const double b_max = src.radius_m + cfg.spreading_rate * (s_hub + dst.radius_m);
      if (r_hub - dst.radius_m >= cfg.cutoff_widths * b_max) continue;
      const double cos_ij = axis[j].dot(a_i);  // wake along -a_j, inflow along -a_i
      if (cos_ij <= 0.0) continue;
      if (!sampled) {
        DiskPoints(cfg, dst, pts);
        sum.setZero(static_cast<Eigen::Index>(pts.size()));  // no allocation once sized
        sampled = true;
      }
      for (size_t k = 0; k < pts.size(); ++k) {
        const Eigen::Vector3d q = pts[k] - src.p_W;
        const double s = -q.dot(axis[j]);
        const double r = (q + s * axis[j]).norm();
        const double u = cos_ij * JetSpeed(cfg, src.radius_m, v_h[j], s, r);
        sum[static_cast<Eigen::Index>(k)] += u * u;
      }
    }
    // Root-sum-square superposition of the wakes at each point (momentum
    // fluxes add where wakes merge), then the mean over the disk.
    if (sampled) w[i] = sum.cwiseSqrt().mean();
  }
  return true;
}

}  // namespace

Eigen::VectorXd WakeSpeedAt(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors) {
  WakeScratch& sc = Scratch();
  WakeSpeedInto(cfg, rotors, sc);
  return sc.w;
}

namespace {

// Margin of the vehicle-level test over rounding (positions, unit axes and
// ring points to a few ulps of metres) [m].
constexpr double kVehicleSlack = 1e-6;

// False only if no wake of src's rotors is nonzero at a sample point of
// dst's disks. For rotor j of src (hub p_j within hub_offset of c_s, axis a)
// and a point q within rho_d = hub_offset + rotor_radius of c_d, with
// D = c_d - c_s: s = -(q - p_j).a <= -D.a + rho and r >= |D - (D.a) a| - rho
// (rho = hub_offset_s + rho_d). JetSpeed is 0 unless s > 0 and r < k (R + S
// s), so the wake is nowhere on dst if -D.a + rho <= 0 or |D_perp| - rho >=
// k (R + S (-D.a + rho)). A comparison with a NaN says "may reach".
bool MayReach(const PropwashConfig& cfg, const WakeVehicle& src, const WakeVehicle& dst) {
  const double rho = src.hub_offset_m + dst.hub_offset_m + dst.rotor_radius_m + kVehicleSlack;
  const Eigen::Vector3d D = dst.centre_W - src.centre_W;
  const double along = D.dot(src.axis_W);
  const double s_max = rho - along;
  if (s_max <= 0.0) return false;
  const double T = cfg.cutoff_widths * (src.rotor_radius_m + cfg.spreading_rate * s_max) + rho;
  return !((D - along * src.axis_W).squaredNorm() >= T * T);
}

struct NeighbourScratch {
  std::vector<Eigen::Vector3d> centres;
  engine::PlaneGrid grid;
};

}  // namespace

// From 12 vehicles on, a source is tested only against the vehicles within
// its reach, found through a horizontal grid. With u = -D.a, B = k S, rho =
// hub_offset_s + max(hub_offset + rotor_radius) + slack and A = k R + (B + 1)
// rho, MayReach passes only if u > -rho and |D_perp| < A + B u; every centre
// is at least z_min high, so D_z >= z_min - c_s.z, and as D_perp is normal to
// a, |D_perp.z| <= |D_perp| sin(tilt) = |D_perp| s_t: u (a_z - B s_t) <
// c_s.z - z_min + A s_t. For a source tilted less than the wake cone's
// half-angle (a_z > B s_t) that bounds u < U, hence |D| < max(U, rho) (1 +
// B) + A, its reach; a vehicle farther away horizontally fails MayReach.
// Others (tilted further) are tested against every vehicle.
bool WakeNeighbours(const PropwashConfig& cfg, const std::vector<WakeVehicle>& vehicles, std::vector<char>& involved) {
  const int n = static_cast<int>(vehicles.size());
  involved.assign(n, 0);
  if (!cfg.enabled || n < 2) return false;
  bool any = false;
  auto test = [&](int h, int g) {
    if (g == h || (involved[h] && involved[g]) || !MayReach(cfg, vehicles[h], vehicles[g])) return;
    involved[h] = involved[g] = 1;
    any = true;
  };
  constexpr int kGridMinVehicles = 12;
  if (n < kGridMinVehicles) {
    for (int h = 0; h < n; ++h)
      if (vehicles[h].blows)
        for (int g = 0; g < n; ++g) test(h, g);
    return any;
  }
  thread_local NeighbourScratch sc;
  sc.centres.resize(n);
  double z_min = INFINITY, rho_d = 0.0;
  bool finite = true;  // else one cell: every pair (a NaN height would escape z_min)
  for (int g = 0; g < n; ++g) {
    sc.centres[g] = vehicles[g].centre_W;
    finite = finite && vehicles[g].centre_W.allFinite();
    z_min = std::min(z_min, vehicles[g].centre_W.z());
    rho_d = std::max(rho_d, vehicles[g].hub_offset_m + vehicles[g].rotor_radius_m);
  }
  const double B = cfg.cutoff_widths * cfg.spreading_rate;
  thread_local std::vector<double> reach;
  reach.assign(n, INFINITY);
  double cell = INFINITY;
  for (int h = 0; h < n; ++h) {
    const WakeVehicle& v = vehicles[h];
    if (!v.blows) continue;
    const double a_z = v.axis_W.z();
    const double s_t = std::sqrt(std::max(0.0, 1.0 - a_z * a_z)) + 1e-7;  // sin(tilt), rounded up
    if (!(a_z - B * s_t > 1e-3)) continue;
    const double rho = v.hub_offset_m + rho_d + kVehicleSlack;
    const double A = cfg.cutoff_widths * v.rotor_radius_m + (B + 1.0) * rho;
    const double U = std::max((v.centre_W.z() - z_min + A * s_t) / (a_z - B * s_t), rho);
    reach[h] = (U * (1.0 + B) + A) * (1.0 + 1e-9) + 1e-6;  // margin over the rounding of MayReach
    cell = std::min(cell, reach[h]);
  }
  sc.grid.build(sc.centres, finite ? cell : INFINITY);  // not finite: one cell, every pair
  for (int h = 0; h < n; ++h) {
    if (!vehicles[h].blows) continue;
    // Only the square the grid promises: a vehicle of its cells outside it
    // fails MayReach (a NaN is kept, as MayReach would pass it).
    sc.grid.for_each_in_square(sc.centres, vehicles[h].centre_W, reach[h], [&](int g) { test(h, g); });
  }
  return any;
}

double ThrustFactor(double w, double v_h) {
  if (!(w > 0.0) || !(v_h > 0.0)) return 1.0;
  // x (x + y)^2 = 1 with x = v_i / v_h, y = w / v_h; f is increasing and
  // convex for x > 0, so Newton from x = 1 (>= root) converges monotonically.
  const double y = w / v_h;
  double x = 1.0;
  for (int it = 0; it < 60; ++it) {
    const double f = x * (x + y) * (x + y) - 1.0;
    const double df = (x + y) * (3.0 * x + y);
    const double dx = f / df;
    x -= dx;
    if (std::abs(dx) <= 1e-14 * x) break;
  }
  return std::clamp(1.0 / (x + y), 0.0, 1.0);  // T'/T = v_h / (v_i + w)
}

void ThrustFactors(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors, std::vector<double>& f) {
  f.assign(rotors.size(), 1.0);
  if (!cfg.enabled) return;
  WakeScratch& sc = Scratch();
  if (!WakeSpeedInto(cfg, rotors, sc)) return;  // no inflow anywhere: every factor is 1
  for (size_t i = 0; i < rotors.size(); ++i) {
    const double w = sc.w[static_cast<Eigen::Index>(i)];
    // ThrustFactor is 1 without inflow, whatever v_h.
    if (w > 0.0) f[i] = ThrustFactor(w, InducedVelocity(rotors[i].thrust_N, rotors[i].radius_m, cfg.rho_kgpm3));
  }
}

std::vector<double> ThrustFactors(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors) {
  std::vector<double> f;
  ThrustFactors(cfg, rotors, f);
  return f;
}

}  // namespace raven::vehicles
