// Separations: FCL distances from each vehicle to the other vehicles and to
// the room and obstacles, at the collision rate. They give each vehicle's
// nearest object and minimum separations, the swarm's d_min(t), and the
// collision events, classed relative to the failed vehicle (ch. 6).
//
// Broad phase: the distance between two objects is at least the distance of
// their bounding volumes. A pair whose bound is positive, that was not
// touching, and whose bound is no smaller than every minimum its distance
// could lower cannot change any figure or event, so its FCL distance is not
// computed: the results are exactly those of the all-pairs loop, with O(N)
// FCL queries once the minima are known instead of N(N-1)/2. The bounds
// themselves are taken only for the pairs a horizontal grid of the centres
// (engine::PlaneGrid) leaves, so the broad phase is O(N) too
// (collect_pair_candidates, seed_vehicle_minimum).
#include <algorithm>
#include <cmath>
#include <limits>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {
namespace {

constexpr double kSlack = 1e-3;  // [m] keeps FCL's own tolerance out of the broad phase's comparisons

// Distance from p to the segment [a, b].
double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + u * ab)).norm();
}

// Distances taken ahead of the pair loop in one query (one query at a time
// per thread): the seed pair's, and for each vehicle whose vehicle minimum
// is not known yet (the first query) the exact distance to its nearest
// neighbour by bound. A vehicle's minima after the query are at most the
// distances it is recorded with, so `upper` bounds them from above, and a
// pair whose bound is at least the smaller of a minimum so far and `upper`
// cannot change it either: the first query then prunes as later ones do,
// instead of computing every pair (O(N^2) FCL distances). Each such pair is
// recorded in the loop (never pruned), which `upper` relies on.
struct AheadScratch {
  std::vector<std::pair<std::pair<size_t, size_t>, double>> known;  // (i < j) and its distance, sorted
  std::vector<double> upper;                                        // per vehicle [m] (infinite: none)
  const double* find(size_t i, size_t j) const {
    const auto it = std::lower_bound(known.begin(), known.end(),
                                     std::make_pair(std::make_pair(i, j), -std::numeric_limits<double>::infinity()));
    return it != known.end() && it->first == std::make_pair(i, j) ? &it->second : nullptr;
  }
};

AheadScratch& Ahead() {
  thread_local AheadScratch s;
  return s;
}

}  // namespace

void Simulation::query_separations() {
  update_collision_poses();
  seed_vehicle_minimum();
  // The distances ahead of the loop (AheadScratch).
  const size_t n = vehicles_.size();
  AheadScratch& ah = Ahead();
  ah.known.clear();
  ah.upper.assign(n, INFINITY);
  auto take = [&](size_t i, size_t j, double d) {
    ah.known.push_back({{i, j}, d});
    ah.upper[i] = std::min(ah.upper[i], d);
    ah.upper[j] = std::min(ah.upper[j], d);
  };
  if (!std::isnan(seps_.seed_m)) take(seps_.seed_pair.first, seps_.seed_pair.second, seps_.seed_m);
  double r_max = 0.0;
  for (size_t i = 0; i < n; ++i) r_max = std::max(r_max, vehicles_[i]->model.bound_radius_m);
  for (size_t i = 0; i < n && n >= 2; ++i) {
    if (metrics_[i].min_vehicle_separation_m < 1e300 || std::isfinite(ah.upper[i])) continue;
    // Its nearest by bound among those the grid finds within a few bounding
    // radii (every vehicle when the grid is one cell); none: no upper bound.
    double best = INFINITY;
    size_t bj = i;
    seps_.pair_grid.for_each_near(seps_.centres[i], 4.0 * r_max + kSlack, [&](int jj) {
      const size_t j = static_cast<size_t>(jj);
      if (j == i) return;
      const double lb = vehicle_pair_bound(i, j);
      if (lb < best || (lb == best && j < bj)) best = lb, bj = j;
    });
    if (bj == i) continue;
    // A pair is taken once: its two vehicles' bounds are finite after it.
    const size_t a = std::min(i, bj), b = std::max(i, bj);
    if (std::isnan(seps_.seed_m) || seps_.seed_pair != std::make_pair(a, b))
      take(a, b, collision_.distance(vehicles_[a]->model.collision_id, vehicles_[b]->model.collision_id));
  }
  std::sort(ah.known.begin(), ah.known.end());
  collect_pair_candidates();
  // The all-pairs loop's order (i, then j > i, then i's statics), over the
  // pairs the broad phase leaves: every other pair would be pruned below.
  size_t k = 0;
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    for (; k < seps_.pair_candidates.size() && seps_.pair_candidates[k].first == i; ++k)
      separate_vehicles(i, seps_.pair_candidates[k].second);
    separate_from_statics(i);
  }
  if (seps_.d_min_now < swarm_.d_min_m) {
    swarm_.d_min_m = seps_.d_min_now;
    swarm_.d_min_time_s = time_s();
  }
}

// The vehicles' collision shapes where their bodies are now.
void Simulation::update_collision_poses() {
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Eigen::Isometry3d X = internal::Pose(vehicles_[i]->body_state());
    collision_.set_pose(vehicles_[i]->model.collision_id, X);
    seps_.centres[i] = X.translation();
  }
}

namespace {
// Margin of the grid's reach over the exact bounds [m]: far above the
// rounding of centre differences and norms in a room of metres.
constexpr double kGridMargin = 1e-6;
// Below this many vehicles the grid is one cell (every pair, as cheap).
constexpr size_t kGridMinVehicles = 12;
}  // namespace

// d_min(t) starts from the pair with the smallest bound (an exact distance,
// so an upper bound of the minimum that prunes from the start): the first
// such pair in (i, j) order, as the all-pairs loop found it, found through a
// horizontal grid of the centres. A pair outside the square of half-side
// `reach` the grid promises (for_each_in_square) is more than `reach`
// apart, so its bound exceeds reach - 2 r_max - slack; once the best
// visited bound is below that, no unvisited pair can be smaller or equal,
// else the reach doubles (and finally covers every pair).
void Simulation::seed_vehicle_minimum() {
  seps_.d_min_now = INFINITY;
  seps_.seed_m = NAN;
  const size_t n = vehicles_.size();
  if (n < 2) return;
  double r_max = 0.0, lo_x = INFINITY, hi_x = -INFINITY, lo_y = INFINITY, hi_y = -INFINITY;
  for (size_t i = 0; i < n; ++i) {
    r_max = std::max(r_max, vehicles_[i]->model.bound_radius_m);
    lo_x = std::min(lo_x, seps_.centres[i].x()), hi_x = std::max(hi_x, seps_.centres[i].x());
    lo_y = std::min(lo_y, seps_.centres[i].y()), hi_y = std::max(hi_y, seps_.centres[i].y());
  }
  // About one vehicle per cell: the spacing of n points spread over their box.
  const double spacing = std::sqrt((hi_x - lo_x) * (hi_y - lo_y) / n) + (hi_x - lo_x + hi_y - lo_y) / n;
  double reach = std::max(2.0 * r_max + kSlack, spacing);
  // A few vehicles: one cell, every pair.
  seps_.pair_grid.build(seps_.centres, n < kGridMinVehicles ? INFINITY : reach);
  if (seps_.pair_grid.cells() == 1) reach = INFINITY;  // one cell answers every pair at once
  for (int pass = 0;; ++pass) {
    if (pass == 4 || !std::isfinite(reach)) reach = INFINITY;  // every pair
    double best = INFINITY;
    size_t bi = 0, bj = 0;
    for (size_t i = 0; i < n; ++i)
      seps_.pair_grid.for_each_in_square(seps_.centres, seps_.centres[i], reach, [&](int jj) {
        const size_t j = static_cast<size_t>(jj);
        if (j <= i) return;
        const double lb = vehicle_pair_bound(i, j);
        if (lb < best || (lb == best && (i < bi || (i == bi && j < bj)))) best = lb, bi = i, bj = j;
      });
    if (reach == INFINITY || best < reach - 2.0 * r_max - kSlack - kGridMargin) {
      if (std::isfinite(best)) {
        seps_.d_min_now = collision_.distance(vehicles_[bi]->model.collision_id, vehicles_[bj]->model.collision_id);
        seps_.seed_pair = {bi, bj};  // separate_vehicles takes its distance from here
        seps_.seed_m = seps_.d_min_now;
      }
      return;
    }
    reach *= 2.0;
  }
}

// The vehicle pairs separate_vehicles() may not prune, in (i, j) order: a
// pair is pruned when its bound is positive and no smaller than d_min now
// and each vehicle's minima, and it was not touching. Those values only fall
// during a query, so a pair whose bound is positive and at least d_min (as
// seeded) and both vehicles' minima at the start is pruned whenever it
// comes; such a pair has centres at least max(d_min, M_i, M_j, 0) + r_i +
// r_j + slack apart (M: the larger of a vehicle's two minima). The grid
// visits, from each vehicle i, every vehicle within max(d_min, M_i, 0) +
// r_i + r_max + slack (and a margin) in x and in y, and only those
// (for_each_in_square), so each pair that may not be pruned is visited from
// one of its two ends; the pairs touching now are added.
void Simulation::collect_pair_candidates() {
  seps_.pair_candidates.clear();
  const size_t n = vehicles_.size();
  if (n < 2) return;
  double r_max = 0.0;
  for (size_t i = 0; i < n; ++i) r_max = std::max(r_max, vehicles_[i]->model.bound_radius_m);
  for (size_t i = 0; i < n; ++i) {
    const VehicleMetrics& m = metrics_[i];
    const double up = Ahead().upper[i];
    const double M =
        std::max({seps_.d_min_now, std::min(m.min_vehicle_separation_m, up), std::min(m.min_separation_m, up), 0.0});
    const double reach = M + vehicles_[i]->model.bound_radius_m + r_max + kSlack + kGridMargin;
    seps_.pair_grid.for_each_in_square(seps_.centres, seps_.centres[i], reach, [&](int jj) {
      const size_t j = static_cast<size_t>(jj);
      if (j != i) seps_.pair_candidates.emplace_back(std::min(i, j), std::max(i, j));
    });
  }
  for (const auto& p : seps_.touching_vehicles) seps_.pair_candidates.push_back(p);
  for (const auto& k : Ahead().known) seps_.pair_candidates.push_back(k.first);  // recorded, never pruned
  std::sort(seps_.pair_candidates.begin(), seps_.pair_candidates.end());
  auto& candidates = seps_.pair_candidates;
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
}

// Lower bound of the distance between vehicles i and j: their centres'
// distance less their bounding spheres' radii (a few flops).
double Simulation::vehicle_pair_bound(size_t i, size_t j) const {
  return (seps_.centres[i] - seps_.centres[j]).norm() - vehicles_[i]->model.bound_radius_m -
         vehicles_[j]->model.bound_radius_m - kSlack;
}

// Vehicles i and j: pruned if no figure could change (d_min now, both
// vehicles' minima so far), else their distance into every figure. The
// bound is the bounding spheres', then, where that does not prune, the
// hulls' separating-axis gap (CollisionWorld::separation_bound, less the
// slack): both at most the distance FCL would find, so a pair either prunes
// is one whose distance would change nothing.
void Simulation::separate_vehicles(size_t i, size_t j) {
  const VehicleMetrics &mi = metrics_[i], &mj = metrics_[j];
  const int a = vehicles_[i]->model.collision_id, b = vehicles_[j]->model.collision_id;
  const AheadScratch& ah = Ahead();
  const double up_i = ah.upper[i], up_j = ah.upper[j];
  auto prunes = [&](double lb) {
    return lb > 0.0 && lb >= seps_.d_min_now && lb >= std::min(mi.min_vehicle_separation_m, up_i) &&
           lb >= std::min(mj.min_vehicle_separation_m, up_j) && lb >= std::min(mi.min_separation_m, up_i) &&
           lb >= std::min(mj.min_separation_m, up_j);
  };
  // A distance taken ahead (the same poses) is recorded as computed here.
  const double* known = ah.find(i, j);
  if (!known && !was_touching(a, b) &&
      (prunes(vehicle_pair_bound(i, j)) || prunes(collision_.separation_bound(a, b) - kSlack)))
    return;
  const double d = known ? *known : collision_.distance(a, b);
  seps_.d_min_now = std::min(seps_.d_min_now, d);
  metrics_[i].min_vehicle_separation_m = std::min(metrics_[i].min_vehicle_separation_m, d);
  metrics_[j].min_vehicle_separation_m = std::min(metrics_[j].min_vehicle_separation_m, d);
  record_nearest(i, b, d);
  record_nearest(j, a, d);
  record_contact(i, b, true, d);
  if (d <= 0.0)
    seps_.touching_vehicles.insert({i, j});  // as seps_.touching[{a, b}], for collect_pair_candidates
  else
    seps_.touching_vehicles.erase({i, j});
}

// Vehicle i against the obstacles and walls (the floor is a landing, not a
// collision). An obstacle's distance is pruned as a pair's is; walls and
// floor are planes, answered analytically, and always computed.
void Simulation::separate_from_statics(size_t i) {
  const int a = vehicles_[i]->model.collision_id;
  for (int o = 0; o < seps_.num_static; ++o) {
    const StaticBound& sb = seps_.static_bounds[o];
    if (sb.radius_m > 0.0 && !was_touching(a, o)) {
      // The bounding spheres' bound, then the separating-axis gap (as for two vehicles).
      auto prunes = [&](double lb) { return lb > 0.0 && lb >= metrics_[i].min_separation_m; };
      const double lb =
          SegmentDistance(seps_.centres[i], sb.lo, sb.hi) - vehicles_[i]->model.bound_radius_m - sb.radius_m - kSlack;
      if (prunes(lb) || prunes(collision_.separation_bound(a, o) - kSlack)) continue;
    }
    const double d = collision_.distance(a, o);
    record_nearest(i, o, d);
    if (o != seps_.floor_id) record_contact(i, o, false, d);
  }
}

bool Simulation::was_touching(int a, int b) const {
  const auto it = seps_.touching.find({a, b});
  return it != seps_.touching.end() && it->second;
}

// Vehicle i's nearest object, from the distances above (every vehicle pair
// once, and every static object), so nothing is computed twice.
void Simulation::record_nearest(size_t i, int other, double d) {
  VehicleMetrics& m = metrics_[i];
  if (d < m.min_separation_m) {
    m.min_separation_m = d;
    m.nearest_object = collision_.name(other);
  }
}

// A collision event (and its class's count) when vehicle i starts touching
// `other`.
void Simulation::record_contact(size_t i, int other, bool is_vehicle, double d) {
  bool& was = seps_.touching[{vehicles_[i]->model.collision_id, other}];
  const bool touching = d <= 0.0;
  if (touching && !was) {
    const std::string cls = collision_class(static_cast<int>(i), other);
    ++swarm_.collisions[cls];
    (is_vehicle ? swarm_.vehicle_collisions : swarm_.obstacle_collisions) += 1;
    const std::string detail = cls + " (" + collision_.name(other) + ")";
    events_.push_back(Event{time_s(), vehicles_[i]->model.spec->name, "collision", detail});
  }
  was = touching;
}

// Classes relative to the failed vehicle (ch. 6): its leading and trailing
// neighbours in the direction of motion, the opposite ones, or an obstacle.
std::string Simulation::collision_class(int a, int other_id) const {
  const int failed = swarm_.failed_vehicle;
  int other_vehicle = -1;
  for (size_t j = 0; j < vehicles_.size(); ++j)
    if (vehicles_[j]->model.collision_id == other_id) other_vehicle = static_cast<int>(j);
  if (other_vehicle < 0) {
    std::string other;
    if (other_id == seps_.floor_id)
      other = "floor";
    else if (const auto& ids = seps_.obstacle_ids; std::find(ids.begin(), ids.end(), other_id) != ids.end())
      other = "pillar";
    else
      other = "wall";
    return (failed < 0 || a == failed) ? other : "other-" + other;
  }
  if (failed < 0 || (a != failed && other_vehicle != failed)) return "other";
  const int n = static_cast<int>(vehicles_.size());
  const int b = (a == failed) ? other_vehicle : a;
  const int ahead = ((b - failed) % n + n) % n;  // slots ahead in the direction of motion
  const bool ccw = !spec_.formation.enabled || spec_.formation.circle.omega_radps > 0;
  if (2 * ahead == n) return "opposite";
  const bool leading = ccw ? (2 * ahead < n) : (2 * ahead > n);
  return leading ? "leading" : "trailing";
}

}  // namespace raven::worlds
