// Prop-wash (downwash) model: the wake of each rotor as a momentum-conserving
// turbulent round jet, and the thrust it costs a rotor of another vehicle
// that sits in it. Pure math on Eigen; see "## Prop-wash" in vehicles/README.md.
//
// Wake of a rotor (hub p, unit thrust axis a, thrust T, radius R), at a point
// s metres downstream (s = -(q - p) . a) and r metres off its axis:
//
//   v_h   = sqrt(T / (2 rho pi R^2))                   momentum theory, hover
//   b(s)  = R + S s                                     Gaussian width, > 0 for s >= 0
//   u_c(s)= (2 R v_h / b(s)) * 0.5 (1 + s / sqrt(s^2 + R^2))
//   u     = u_c(s) * (exp(-r^2/b^2) - exp(-k^2)) / (1 - exp(-k^2))   for r < k b
//   u     = 0 for s <= 0 (above the rotor plane) or r >= k b (beside the wake)
//
// 2 R v_h / b is the far-jet centre-line speed that carries the rotor's
// thrust as momentum flux (rho u_c^2 pi b^2 / 2 = T); at s = 0 it is 2 v_h,
// the fully contracted wake speed. The factor 0.5 (1 + s / sqrt(s^2 + R^2))
// is the actuator disk's axial velocity growth (v_h at the disk, 2 v_h far
// below), so u_c(0) = v_h. Everything is bounded by 2 v_h: no singularity.
//
// A lower rotor with axial inflow w (disk-averaged wake speed along its axis)
// keeps, at constant shaft power, the momentum-theory climb fraction
//   T'/T = v_h / (w + v_i),  v_i (w + v_i)^2 = v_h^3,   in (0, 1].
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace raven::vehicles {

// Constants of the prop-wash model.
struct PropwashConfig {
  bool enabled = true;                  // false: every thrust factor is 1
  double rho_kgpm3 = 1.225;             // air density [kg/m^3] (ISA sea level)
  double spreading_rate = 0.113;        // db/ds of the Gaussian e-width [-] (round jet, see README)
  double cutoff_widths = 3.0;           // wake is zero beyond this many widths b off its axis [-]
  int disk_samples = 7;                 // points averaged on a lower disk: 1 = hub, else hub + ring [-]
  double sample_radius_fraction = 0.7;  // ring radius as a fraction of the lower rotor's radius [-]

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

// One rotor disk, world frame.
struct RotorDisk {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();      // hub position [m]
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitZ();  // unit thrust direction (body z) [-]
  double thrust_N = 0.0;                              // thrust it makes [N]
  double radius_m = 0.14;                             // rotor radius [m]
  int vehicle = 0;                                    // owner: wakes act only on other vehicles
};

// Hover induced velocity at the disk, v_h = sqrt(T / (2 rho pi R^2)) [m/s].
double InducedVelocity(double thrust_N, double radius_m, double rho_kgpm3);

// Gaussian e-width of the wake s metres below the rotor plane, b = R + S s [m].
double WakeWidth(const PropwashConfig& cfg, double radius_m, double s_m);

// Speed of one rotor's wake at q_W [m/s], >= 0, directed along -axis_W.
double WakeSpeed(const PropwashConfig& cfg, const RotorDisk& src, const Eigen::Vector3d& q_W);

// Linearly summed wake velocity at q_W (a diagnostic for plots and tests;
// the thrust model combines wakes root-sum-square, see WakeSpeedAt) of every rotor not owned by exclude_vehicle [m/s],
// world frame.
Eigen::Vector3d WakeVelocityAt(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors,
                               const Eigen::Vector3d& q_W, int exclude_vehicle = -1);

// Per rotor, the axial inflow w [m/s] from the wakes of all rotors of other
// vehicles: at each of the disk's sample points the wakes' components along
// the disk's -axis are combined root-sum-square (so merged wakes carry their
// summed momentum flux, not double it), then averaged over the points.
// Wakes blowing against the disk's axis (cos < 0) are ignored.
Eigen::VectorXd WakeSpeedAt(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors);

// WakeSpeedAt's broad phase: for each vehicle (in the order its rotors
// first appear in `rotors`), the source rotors of other vehicles, ascending,
// whose wake may reach its disks; the sums run over these only. all_pairs:
// every pair of vehicles goes through the vehicle-level test (the reference
// the spatial filter must match exactly), else only the pairs a horizontal
// grid leaves (O(vehicles) for a formation). For tests and diagnostics.
std::vector<std::vector<int>> WakeSources(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors,
                                          bool all_pairs = false);

// A vehicle as the vehicle-level broad phase sees it: every rotor hub lies
// within hub_offset_m of centre_W, every rotor has radius rotor_radius_m and
// thrust axis axis_W (unit, up to rounding), and the disks' sample points lie
// within hub_offset_m + rotor_radius_m of centre_W.
struct WakeVehicle {
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitZ();
  double hub_offset_m = 0.0;
  double rotor_radius_m = 0.0;
  bool blows = true;  // false only if no rotor makes thrust (every thrust <= 0): no source
};

// The vehicles ThrustFactors needs: involved[v] (resized) is 1 for each
// vehicle that a wake of another vehicle's rotors may reach, and for each
// source vehicle whose wake may reach one; true if any is. A vehicle left at
// 0 has thrust factors of exactly 1, and ThrustFactors of the involved
// vehicles' rotors alone (in the same order) gives them exactly the factors
// of all rotors: every wake it leaves out is zero at every sample point of
// every disk it would reach (a bound over spheres, with a margin over
// rounding). O(vehicles) pairs for a formation (a horizontal grid from 12
// vehicles on), every pair below.
bool WakeNeighbours(const PropwashConfig& cfg, const std::vector<WakeVehicle>& vehicles, std::vector<char>& involved);

// T'/T of a rotor with hover induced velocity v_h in an axial inflow w >= 0,
// constant shaft power (momentum theory in climb): in (0, 1], 1 at w = 0.
double ThrustFactor(double w_mps, double v_h_mps);

// Per rotor, the thrust factor T'/T in (0, 1] from all rotors of other
// vehicles above it; all ones when disabled. Pairs that cannot touch
// (source rotor below the lower disk, or the disk beyond cutoff widths) are
// skipped before any exponential is evaluated.
std::vector<double> ThrustFactors(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors);
// The same into f (resized; no allocation once sized), as a simulation's
// every step calls it.
void ThrustFactors(const PropwashConfig& cfg, const std::vector<RotorDisk>& rotors, std::vector<double>& f);

}  // namespace raven::vehicles
