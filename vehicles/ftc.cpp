#include "vehicles/ftc.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "controllers/linalg.h"

namespace raven::vehicles {

namespace {

// LQR weights on (dp, dq, dn_x, dn_y) and on each attitude input: a
// direction error of 0.06 (3.3 deg) weighs like a rate error of 1 rad/s and
// an input of 0.3 N. Chosen from a grid (vehicles/FTC.md) as the weights
// that fly the draganflyer at T/W 2.5 through rotor 1's loss with loop
// delays of 0, 10 and 20 ms.
constexpr double kQRate = 1.0, kQDir = 300.0, kRInput = 10.0;
// Gain-schedule points from 0.2 to 1.25 times the relaxed hover's rate.
// Not at r = 0: there, with two rotors, the spin's coupling of pitch to roll
// is gone and q - (J_R Omega_R / Iyy) n_y is conserved, an uncontrollable mode.
constexpr int kGridPoints = 11;
constexpr double kGridBottom = 0.2, kGridTop = 1.25;
// Within this of the floor (the collision box's bottom) a landing ends [m].
constexpr double kTouchdownM = 0.05;
// The detector decides on this many consecutive samples under the
// threshold. A complete loss is a residual of T_k d_k at once (about 56
// rad/s^2 in pitch on the draganflyer), so it is read at the first sample
// after the failure, unfiltered: measured (vehicles/FTC.md), every further
// 10 ms before the takeover makes the relaxed hover's transient worse (20
// ms: 1.74 m off and down to 0.29 m; 30 ms: tilted beyond 90 deg), while
// the healthy flights' largest deficit stays far under the threshold.
constexpr int kDetectDwell = 1;
// A rotor commanded under this fraction of T_max tells little of its
// effectiveness: its estimate is held.
constexpr double kDetectMinThrust = 0.1;

Eigen::Matrix3d Rotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

std::array<bool, 4> LostRotors(const RotorSetModel& rotors, const Vec4& lambda) {
  std::array<bool, 4> lost{};
  for (int i = 0; i < 4; ++i) lost[i] = lambda[i] < 1.0 / rotors.params.thrust_to_weight;
  return lost;
}

FtcDetector MakeFtcDetector(const RotorSetModel& rotors, int p) {
  FtcDetector d;
  const double hover = rotors.params.mass_kg * rotors.g_mps2 / 4.0;
  d.sent = Eigen::MatrixXd::Constant(4, p + 1, hover);
  d.T_hat = Vec4::Constant(hover);
  return d;
}

bool ObserveFtcDetector(const RotorSetModel& rotors, double dT, FtcDetector& d, const Measurement& meas) {
  if (d.rotor >= 0 || d.k == 0) return false;                // decided, or nothing predicted yet
  const Eigen::Vector3d resid = (meas.w_B - d.w_pred) / dT;  // [rad/s^2]
  const QuadrotorParams& P = rotors.params;
  const Eigen::Vector3d I(P.Ixx_kgm2, P.Iyy_kgm2, P.Izz_kgm2);
  const double threshold = 1.0 / P.thrust_to_weight;
  int worst = -1;
  for (int i = 0; i < 4; ++i) {
    // One newton on rotor i: its moment at the hub and its drag torque.
    const Eigen::Vector3d tau =
        rotors.p_B[i].cross(Eigen::Vector3d::UnitZ()) + Eigen::Vector3d(0, 0, -rotors.spin[i] * P.drag_torque_ratio_m);
    const Eigen::Vector3d di = tau.cwiseQuotient(I);
    const double deficit = -di.dot(resid) / di.squaredNorm();
    if (d.T_mean[i] < kDetectMinThrust * rotors.max_thrust_N) continue;
    d.deficit_N[i] = deficit;
    d.lambda_hat[i] = 1.0 - d.deficit_N[i] / d.T_mean[i];
    if (d.lambda_hat[i] < threshold && (worst < 0 || d.lambda_hat[i] < d.lambda_hat[worst])) worst = i;
  }
  d.below = worst >= 0 ? d.below + 1 : 0;
  if (d.below < kDetectDwell) return false;
  d.rotor = worst;
  d.t_s = meas.t_s;
  return true;
}

void PredictFtcDetector(const RotorSetModel& rotors, double dT, FtcDetector& d, const Measurement& meas,
                        const Vec4& command_N) {
  const long P = d.sent.cols();
  d.sent.col(d.k % P) = command_N;
  // The command reaching the motors over the next step: the one sent p steps ago.
  Vec4 T_cmd = d.sent.col((d.k + 1) % P);
  T_cmd = OnboardDamping(rotors, T_cmd, meas.w_B, meas.rpy.x(), meas.rpy.y());
  if (rotors.saturation) T_cmd = T_cmd.cwiseMax(0.0).cwiseMin(rotors.max_thrust_N);
  // The motors' lag (exact first order), and the thrust's mean over the step.
  const double tau = rotors.params.motor_tau_s;
  const bool lag = rotors.motor_lag && tau > 0;
  const double e = lag ? std::exp(-dT / tau) : 0.0;
  const double mean_w = lag ? tau / dT * (1.0 - e) : 0.0;  // weight of the old thrust in the mean
  d.T_mean = T_cmd + mean_w * (d.T_hat - T_cmd);
  d.T_hat = T_cmd + e * (d.T_hat - T_cmd);
  d.w_pred = meas.w_B + dT * AngularAcceleration(rotors, nullptr, d.T_mean, Vec4::Ones(), meas.w_B);
  ++d.k;
}

void LinearisedAttitude(const RotorSetModel& rotors, const AeroCoefficients* aero, const RelaxedHover& h,
                        const Eigen::MatrixXd& B_u, double r, Eigen::MatrixXd& A, Eigen::MatrixXd& B) {
  RotorSetModel free = rotors;
  free.max_thrust_N = 1e300;
  const int k = static_cast<int>(B_u.cols());
  // f(s, u): (p', q', n_x', n_y') with w = (p + dp, q + dq, r), n = n_bar +
  // (dn_x, dn_y, .) on the unit sphere, thrusts T_bar + B_u u.
  auto f = [&](const Eigen::Vector4d& s, const Eigen::VectorXd& u) {
    const Eigen::Vector3d w(h.w_B.x() + s[0], h.w_B.y() + s[1], r);
    const double nx = h.n_B.x() + s[2], ny = h.n_B.y() + s[3];
    const Eigen::Vector3d n(nx, ny, std::sqrt(std::max(0.0, 1.0 - nx * nx - ny * ny)));
    const Vec4 T = h.thrust_N + B_u * u;
    const Eigen::Vector3d a = AngularAcceleration(free, aero, T, Vec4::Ones(), w);
    const Eigen::Vector3d nd = n.cross(w);  // a world-fixed direction seen from the turning body
    return Eigen::Vector4d(a.x(), a.y(), nd.x(), nd.y());
  };
  A.resize(4, 4);
  B.resize(4, k);
  const Eigen::VectorXd u0 = Eigen::VectorXd::Zero(k);
  const double d = 1e-6;
  for (int j = 0; j < 4; ++j) {
    Eigen::Vector4d e = Eigen::Vector4d::Zero();
    e[j] = d;
    A.col(j) = (f(e, u0) - f(-e, u0)) / (2 * d);
  }
  for (int j = 0; j < k; ++j) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(k);
    e[j] = d;
    B.col(j) = (f(Eigen::Vector4d::Zero(), e) - f(Eigen::Vector4d::Zero(), -e)) / (2 * d);
  }
}

std::shared_ptr<const FtcModel> CompileFtc(const FtcConfig& c, const RotorSetModel& rotors,
                                           const AeroCoefficients* aero, const std::array<bool, 4>& lost, double dT,
                                           double delay_s, std::string* why) {
  auto m = std::make_shared<FtcModel>();
  m->config = c;
  m->rotors = rotors;
  m->dT = dT;
  m->hover = BestRelaxedHover(rotors, aero, lost);
  if (!m->hover.feasible) {
    if (why) *why = m->hover.why;
    return nullptr;
  }
  // The attitude inputs: the flying rotors' thrust changes of zero sum.
  std::vector<int> live;
  for (int i = 0; i < 4; ++i)
    if (m->hover.thrust_N[i] > 0) live.push_back(i);
  const int a = live.front(), b = live.back();
  m->B_u = Eigen::MatrixXd::Zero(4, static_cast<Eigen::Index>(live.size()) - 1);
  m->B_u(a, 0) = 0.5;  // the pair of neighbours, in differential
  m->B_u(b, 0) = -0.5;
  if (live.size() == 3) {  // the opposite rotor against the two neighbours
    const int o = live[1];
    m->B_u(o, 1) = 2.0 / 3.0;
    m->B_u(a, 1) = m->B_u(b, 1) = -1.0 / 3.0;
  }
  const int k = static_cast<int>(m->B_u.cols());
  const bool lag = rotors.motor_lag && rotors.params.motor_tau_s > 0;
  const int n = 4 + (lag ? k : 0);
  m->p = static_cast<int>(std::floor(delay_s / dT + 1e-9));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  q.head<4>() << kQRate, kQRate, kQDir, kQDir;
  const Eigen::MatrixXd Q = q.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(k, k) * kRInput;
  const double r_bar = m->hover.w_B.z();
  for (int g = 0; g < kGridPoints; ++g) {
    const double r = r_bar * (kGridBottom + (kGridTop - kGridBottom) * g / (kGridPoints - 1));
    Eigen::MatrixXd A4, B4;
    LinearisedAttitude(rotors, aero, m->hover, m->B_u, r, A4, B4);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, k);
    A.topLeftCorner(4, 4) = A4;
    if (lag) {  // w' = (u - w) / tau_m, the thrust changes the motors make
      const double al = 1.0 / rotors.params.motor_tau_s;
      A.topRightCorner(4, k) = B4;
      A.bottomRightCorner(k, k) = -al * Eigen::MatrixXd::Identity(k, k);
      B.bottomRows(k) = al * Eigen::MatrixXd::Identity(k, k);
    } else {
      B.topRows(4) = B4;
    }
    // The predictor's plant: every rotor's thrust, lagged, from its command
    // (the deviations from the relaxed hover's), so that what the loop did
    // not command is predicted too: the commands of the law before it still
    // on their way at the takeover, the stopped rotor's spin-down, the
    // collective. The lost rotors' thrust acts on nothing.
    Eigen::MatrixXd A4f, B4f;
    LinearisedAttitude(rotors, aero, m->hover, Eigen::MatrixXd::Identity(4, 4), r, A4f, B4f);
    for (int i = 0; i < 4; ++i)
      if (lost[i]) B4f.col(i).setZero();
    const int nf = lag ? 8 : 4;
    Eigen::MatrixXd Af = Eigen::MatrixXd::Zero(nf, nf), Bf = Eigen::MatrixXd::Zero(nf, 4);
    Af.topLeftCorner(4, 4) = A4f;
    if (lag) {
      const double al = 1.0 / rotors.params.motor_tau_s;
      Af.topRightCorner(4, 4) = B4f;
      Af.bottomRightCorner(4, 4) = -al * Eigen::MatrixXd::Identity(4, 4);
      Bf.bottomRows(4) = al * Eigen::MatrixXd::Identity(4, 4);
    } else {
      Bf = B4f;
    }
    try {
      const control::LqrResult l = control::Lqr(A, B, Q, R);
      const control::Zoh z = control::DiscretizeZoh(Af, Bf, dT);
      m->r_grid.push_back(r);
      m->K.push_back(l.K_x);
      m->Phi.push_back(z.Phi);
      m->Gam.push_back(z.Gamma);
    } catch (const std::exception& e) {
      if (why) *why = std::string("no LQR design about the relaxed hover: ") + e.what();
      return nullptr;
    }
  }
  m->B_pinv = m->B_u.completeOrthogonalDecomposition().pseudoInverse();
  return m;
}

FtcState MakeFtcState(const FtcModel& m, double t_s, const FtcDetector* before) {
  FtcState s;
  s.t_engaged_s = t_s;
  const int P = m.p + 1;
  s.c_buf = Eigen::MatrixXd::Zero(4, P);
  s.T_dev = Vec4::Zero();
  if (before && before->sent.cols() == P) {
    // The commands the law before sent in the last delay reach the motors
    // over the loop's first p steps (read at columns (i - p) mod P), and the
    // motors start where that law's model of them is.
    for (int i = 0; i < m.p; ++i)
      s.c_buf.col((i - m.p + P) % P) = before->sent.col((before->k - m.p + i + P) % P) - m.hover.thrust_N;
    s.T_dev = before->T_hat - m.hover.thrust_N;
  }
  return s;
}

Vec4 UpdateFtc(const FtcModel& m, FtcState& s, const Measurement& meas, const Eigen::Vector4d& cmd,
               const Eigen::Vector2d& cmd_v_W, double t_s) {
  if (s.landed) return Vec4::Zero();
  const QuadrotorParams& P = m.rotors.params;
  const double g = m.rotors.g_mps2, dT = m.dT;
  // Landing: the altitude command descends from where it was to the floor.
  double z_cmd = cmd[2], vz_cmd = 0.0;
  const bool landing = std::isfinite(m.config.land_after_s) && t_s - s.t_engaged_s >= m.config.land_after_s;
  if (landing) {
    if (std::isnan(s.z_land_cmd)) s.z_land_cmd = cmd[2];
    s.z_land_cmd = std::max(0.0, s.z_land_cmd - m.config.land_rate_mps * dT);
    z_cmd = s.z_land_cmd;
    vz_cmd = s.z_land_cmd > 0 ? -m.config.land_rate_mps : 0.0;
    if (meas.p_W.z() - 0.5 * P.body_height_m < kTouchdownM) {
      s.landed = true;
      return Vec4::Zero();
    }
  }
  // Outer loop: PID on position and altitude, a desired acceleration.
  const Eigen::Vector3d e(meas.p_W.x() - cmd[0], meas.p_W.y() - cmd[1], meas.p_W.z() - z_cmd);
  const Eigen::Vector3d ev(meas.v_W.x() - cmd_v_W.x(), meas.v_W.y() - cmd_v_W.y(), meas.v_W.z() - vz_cmd);
  s.int_xy = (s.int_xy + dT * e.head<2>()).cwiseMax(-1.0).cwiseMin(1.0);
  s.int_z = std::clamp(s.int_z + dT * e.z(), -1.0, 1.0);
  Eigen::Vector2d a_xy = -m.kp_xy * e.head<2>() - m.kd_xy * ev.head<2>() - m.ki_xy * s.int_xy;
  const double a_max = g * std::tan(m.max_tilt_rad);
  if (a_xy.norm() > a_max) a_xy *= a_max / a_xy.norm();
  const double a_z = -m.kp_z * e.z() - m.kd_z * ev.z() - m.ki_z * s.int_z;
  Eigen::Vector3d F(a_xy.x(), a_xy.y(), std::max(0.2 * g, g + a_z));
  const Eigen::Vector3d n_des_W = F.normalized();
  const double s_max = (1.0 - m.config.reserve) * m.rotors.max_thrust_N / m.hover.thrust_N.maxCoeff();
  const double scale = std::clamp(F.norm() / g, 0.0, s_max);

  // Reduced attitude: the desired direction seen from the body, against the relaxed hover's n.
  const Eigen::Vector3d n_B = Rotation(meas.rpy).transpose() * n_des_W;
  const Eigen::Vector4d x(meas.w_B.x() - m.hover.w_B.x(), meas.w_B.y() - m.hover.w_B.y(), n_B.x() - m.hover.n_B.x(),
                          n_B.y() - m.hover.n_B.y());
  // The schedule's point nearest the measured yaw rate.
  size_t j = 0;
  for (size_t i = 1; i < m.r_grid.size(); ++i)
    if (std::abs(m.r_grid[i] - meas.w_B.z()) < std::abs(m.r_grid[j] - meas.w_B.z())) j = i;
  // Predicted one delay ahead: the commands on their way reach the motors in order.
  const int nf = static_cast<int>(m.Phi[j].rows());
  const long Pn = m.p + 1;
  Eigen::VectorXd xf(nf);
  xf.head<4>() = x;
  if (nf > 4) xf.tail<4>() = s.T_dev;
  const Eigen::VectorXd x_now = xf;
  for (int i = 0; i < m.p; ++i) xf = m.Phi[j] * xf + m.Gam[j] * s.c_buf.col((s.k - m.p + i + Pn) % Pn);
  s.s_pred = xf.head<4>();
  s.s_meas = x;
  // The design state: the rates and direction, and the attitude inputs the motors make.
  const int nx = static_cast<int>(m.K[j].cols());
  Eigen::VectorXd xp(nx);
  xp.head<4>() = xf.head<4>();
  if (nx > 4) xp.tail(nx - 4) = m.B_pinv * xf.tail<4>();
  const Eigen::VectorXd u = m.K[j] * xp;
  // Attitude before collective (as vehicles::Mix): the collective is cut
  // (bisection on its scale) until the attitude inputs fit under T_max.
  const Vec4 dT_att = m.B_u * u;
  auto fits = [&](double sc) { return (m.hover.thrust_N * sc + dT_att).maxCoeff() <= m.rotors.max_thrust_N; };
  double sc = scale;
  if (!fits(sc)) {
    double lo = 0.0, hi = sc;
    for (int it = 0; it < 40; ++it) (fits(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
    sc = lo;
  }
  Vec4 T = m.hover.thrust_N * sc + dT_att;
  for (int i = 0; i < 4; ++i)
    if (!(m.hover.thrust_N[i] > 0)) T[i] = 0.0;
  T = T.cwiseMax(0.0).cwiseMin(m.rotors.max_thrust_N);
  s.c_buf.col(s.k % Pn) = T - m.hover.thrust_N;
  if (nf > 4) s.T_dev = (m.Phi[j] * x_now + m.Gam[j] * s.c_buf.col((s.k + 1) % Pn)).tail<4>();
  ++s.k;
  return Unmix(m.rotors, T);
}

}  // namespace raven::vehicles
