// The circle mission's outer loop under limited communication
// (thesis section 7.2: "the extension of the approach to the case of limited
// intra-UAV communication").
//
// formation/circle.h flies (6.8)-(6.15) as one law for the whole formation:
// one bias f, one g, one eta, from every vehicle's measured phase. Here each
// vehicle i runs that law itself, from what it has heard:
//
//   K_i = {i} u {active senders j whose latest message i holds}
//   th_j,des = omega eta_i + th_j,0,  j in K_i                         (6.9)
//   f_i = the bias of (6.13)-(6.14) over K_i, chart f_i,prev
//   th_i,cmd = wrap(f_i + th_i,des)                                   (6.12)
//   cost_i = sum_{j in K_i} Q_j wrap(th_j - wrap(f_i + th_j,des))^2   (6.15)
//   g_i = sigmoid(cost_i),  eta_i += rate (1 - g_i) dt                (6.12)
//
// The centralised law has one eta, which slows for everyone when anyone
// lags. Run per vehicle, each eta_i slows only where its vehicle hears the
// lag, and the etas drift apart for good (the bias absorbs the difference
// until it passes pi, then the formation comes apart: in the first sweeps,
// a ring without consensus collided in 64-78% of the pillar missions with
// an MRAC inner loop against 0% all-to-all). So by default (eta_consensus)
// a message also carries its sender's eta, and before its law each vehicle
// takes
//   eta_i = min(eta_i, min_{j in K_i} (eta_j + rate age_j))
// (the formation waits for its slowest member, as the single eta does; a
// message's eta is aged at full rate). With all-to-all links the etas are
// all equal and the min is eta_i itself, bit for bit.
//
// Every step each active vehicle sends its measured phase; a message is
// dropped with probability drop_rate and delivered delay_s after it was sent.
// All-to-all with no delay and no drop is the centralised law bit for bit.
// See formation/README.md, "Limited communication".
#pragma once

#include <cmath>
#include <cstdint>
#include <deque>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "formation/circle.h"

namespace raven::formation {

// Who can hear whom at a send.
enum class CommGraph {
  kAll,    // every pair
  kRing,   // each vehicle's ring neighbours among the active vehicles
  kRange,  // every pair whose measured positions are within range_m (inclusive)
};

struct CommConfig {
  CommGraph graph = CommGraph::kAll;
  double range_m = INFINITY;  // kRange: the radio's range [m], > 0
  double delay_s = 0.0;       // from send to delivery [s], in [0, 10]
  double drop_rate = 0.0;     // probability that one (sender, receiver) message is lost, in [0, 1)
  bool eta_consensus = true;  // each vehicle takes the least eta it hears (above); false: its own only
  // A sender whose latest message is older than delay_s + forget_s is no
  // longer known (out of range, or its messages lost): its phase would be
  // stale while its slot moves on. 0.2 s is 20 steps at 100 Hz: at a drop
  // rate of 0.5, 20 losses in a row happen once in a million. > 0.
  double forget_s = 0.2;

  // Throws std::invalid_argument naming the first bad field ("comm.delay_s: ...").
  void validate() const;
};

// kAll with no delay and no drop: the centralised law's assumption.
bool IsAllToAll(const CommConfig& comm);

// "all", "ring", "range".
const char* CommGraphName(CommGraph g);

// One message: the sender's measured phase and when it was measured.
struct CommMessage {
  double theta_rad = 0.0;  // atan2(y, x) of the sender's measured position [rad]
  double t_sent_s = 0.0;   // [s]
  double eta_s = 0.0;      // the sender's eta when it sent [s]
};

// The state of the whole formation's outer loops and of the links between
// them; the caller owns it. Pair tables are indexed [receiver * N + sender].
struct CommState {
  int N = 0;
  std::vector<CircleState> vehicle;                // each vehicle's own eta, bias chart, lag; size N
  std::vector<std::deque<CommMessage>> in_flight;  // per pair, oldest first; size N * N
  std::vector<CommMessage> latest;                 // per pair, the latest delivered; size N * N
  std::vector<char> has_latest;                    // per pair, whether `latest` holds one; size N * N
  std::uint64_t sent = 0;                          // (sender, receiver) messages sent, dropped ones included
  std::uint64_t dropped = 0;                       // of those, lost
};

// Every vehicle at eta = eta0_s with no bias, nothing heard, nothing in flight.
// Validates both configurations.
CommState MakeCommState(const CircleConfig& cfg, const CommConfig& comm, double eta0_s = 0.0);

// Whether receiver i can hear sender j at a send, [i * N + j] (0 on the
// diagonal: a vehicle knows its own measurement without a message). active:
// size N or empty (= all); an inactive vehicle sends to nobody. kRing: the
// nearest active vehicle before and after i in index order, cyclically (for
// an inactive i, the active vehicles on either side of its slot).
std::vector<char> CommLinks(const CommConfig& comm, const std::vector<Eigen::Vector3d>& positions_W,
                            const std::vector<char>& active);

// One step of every vehicle's outer loop.
struct CommOutput {
  // theta_cmd, waypoints, e_track: each vehicle's own (e_track from its true
  // measured phase). theta, e_form: from the true measured phases, as the
  // centralised law computes them (e_form at the reporting vehicle's eta).
  // theta_bias, theta_bias_raw, cost, g, eta: the reporting vehicle's, the
  // lowest-indexed active one (with all-to-all links every vehicle agrees).
  CircleOutput law;
  Eigen::VectorXd eta;        // each vehicle's eta for these waypoints [s]
  Eigen::VectorXd bias;       // each vehicle's saturated bias f_i [rad]
  Eigen::VectorXd bias_raw;   // before saturation [rad]
  Eigen::VectorXd cost;       // cost_i [rad^2]
  Eigen::VectorXd g;          // g_i
  Eigen::VectorXi heard;      // how many other vehicles each knew this step
  Eigen::VectorXd max_age_s;  // the oldest message each used (0: none) [s]
  Eigen::MatrixXi known;      // known(i, j) = 1: j in K_i this step
};

// Sends this step's messages (dropping each with probability drop_rate, one
// draw of rng per sent message, none when drop_rate is 0), delivers those
// due (t_s >= t_sent + delay_s - 1e-9), then evaluates each vehicle's law
// and advances its eta by dt_s. Baseline (cfg.adaptive false): every eta_i =
// t_s - lag_i as in Step, whatever was heard. An inactive vehicle (slots)
// sends nothing and is in no K_j; it still computes f_i and g_i from what it
// hears (keeping its last bias and cost 0 if nothing), and its waypoint is its
// slot's. positions_W: measured, size N, world frame [m].
CommOutput StepLimited(const CircleConfig& cfg, const CommConfig& comm, CommState& st,
                       const std::vector<Eigen::Vector3d>& positions_W, double t_s, double dt_s, std::mt19937_64& rng,
                       const CircleSlots* slots = nullptr);

}  // namespace raven::formation
