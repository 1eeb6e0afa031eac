#include "vehicles/inner_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>
#include <stdexcept>

#include "controllers/analysis.h"
#include "controllers/linalg.h"
#include "controllers/plant.h"
#include "engine/random.h"
#include "vehicles/gain_rule.h"

namespace raven::vehicles {
namespace {

// Indices into x_p (3.2).
enum : int { kX = 0, kVx, kY, kVy, kZ, kVz, kPhi, kP, kTheta, kQ, kPsi, kR };

// Default LQR weights. Position and heading errors and their integrals carry
// the weight. With a loop delay (the flight tests' 40 ms), attitudes and
// rates are left to the closed loop and the onboard stabilisation: a closed
// loop of about 1.5-2 rad/s in x, y, z and psi, slow enough to keep phase
// margin with the delay and the 50 ms motor lag, which the design model
// (3.2) does not contain. Without a delay (the thesis's simulations) the
// attitude loop is made stiff enough to carry a failed rotor's bias: an 80%
// loss on one rotor of a 0.5 kg vehicle needs about 0.98 N of pitch input,
// which the delay weights (K_theta = 1.9 N/rad) reach only 0.5 rad off
// level; these give 9.5 N/rad.
Eigen::VectorXd DefaultQ(bool delayed) {
  Eigen::VectorXd q(kExtendedStates);
  //   x    vx   y    vy   z    vz   phi  p     theta q     psi  r     Ix   Iy   Iz   Ipsi
  q << 4.0, 1.0, 4.0, 1.0, 8.0, 2.0, 1.0, 0.05, 1.0, 0.05, 2.0, 0.05, 1.0, 1.0, 4.0, 0.5;
  if (!delayed) q(kPhi) = q(kTheta) = 100.0, q(kP) = q(kQ) = 1.0;
  return q;
}
Eigen::VectorXd DefaultR(bool delayed) {
  Eigen::VectorXd r(kInputs);
  // dU1, U2, U3, u4 = U4 / c, all [N]: a 1 N collective change weighs like 1 m of error.
  r << 1.0, 20.0, 20.0, 0.5;
  if (!delayed) r(1) = r(2) = 2.0;
  return r;
}

// The predictor's LQR weights (PredictorDesignPlant's states; w unweighted).
// Position, velocity and their integrals weighted five, two and ten times
// DefaultQ's: with the delay compensated the position loop can be faster,
// and a failed rotor's bias is carried sooner (a 0.3 N pitch bias moves the
// draganflyer 0.28 m where DefaultQ(true) on the measured state lets it go
// 0.36 m; vehicles/INNER_LOOPS.md, "The predictor"). The attitude: with a
// loop delay, angles 3 and rates 1 against inputs 10, so that every mode of
// the closed loop, the onboard attitude loop behind the motor lag included,
// has a damping ratio of at least 0.5 (2.4 Hz at 0.55 for the draganflyer,
// whose onboard stiffness alone rings at 2.0 Hz with 0.14 through the 50 ms
// lag) and the loop stays stable at twice the delay; without one, angles
// 100 against inputs 2 (DefaultQ(false)'s stiffness, K_theta about 9 N/rad,
// which carries an 80% loss on one rotor), damping 0.66.
Eigen::VectorXd PredictorQ(int n_w, bool delayed) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(kExtendedStates + n_w);
  const double ang = delayed ? 3.0 : 100.0;
  //                          x     vx   y     vy   z    vz   phi  p    theta q    psi  r     Ix    Iy    Iz   Ipsi
  q.head(kExtendedStates) << 20.0, 2.0, 20.0, 2.0, 8.0, 2.0, ang, 1.0, ang, 1.0, 2.0, 0.05, 10.0, 10.0, 4.0, 0.5;
  return q;
}
Eigen::VectorXd PredictorR(bool delayed) {
  Eigen::VectorXd r(kInputs);
  const double att = delayed ? 10.0 : 2.0;
  r << 1.0, att, att, 0.5;
  return r;
}

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

}  // namespace

Eigen::MatrixXd OnboardGain(const QuadrotorParams& p) {
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(kInputs, kDesignStates);
  K(1, kP) = K(2, kQ) = p.onboard_rate_gain;            // U2 -= k p, U3 -= k q [N per rad/s]
  K(1, kPhi) = K(2, kTheta) = p.onboard_attitude_gain;  // U2 -= k phi, U3 -= k theta [N per rad]
  // U4 -= k_r r [N m per rad/s], in the yaw input's thrust units u4 = U4 / c.
  K(3, kR) = p.drag_torque_ratio_m > 0 ? p.onboard_yaw_rate_gain / p.drag_torque_ratio_m : 0.0;
  return K;
}

control::DelayedPlant PredictorDesignPlant(const RotorSetModel& rotors) {
  const QuadrotorParams& p = rotors.params;
  const HoverModel h = LinearHoverModel(p, rotors.g_mps2);
  const bool lag = rotors.motor_lag && p.motor_tau_s > 0;
  if (!lag) return control::AugmentOutputIntegral(h.A_p, h.B_p, h.C_p, 0.0);
  const Eigen::MatrixXd K_onb = OnboardGain(p);
  const Eigen::MatrixXd A_rb = h.A_p + h.B_p * K_onb;  // the onboard terms taken out of (3.2)'s A
  const int n = kExtendedStates + kMotorStates;
  const int w = kExtendedStates;  // first motor state
  control::DelayedPlant d;
  d.A = Eigen::MatrixXd::Zero(n, n);
  d.B = Eigen::MatrixXd::Zero(n, kInputs);
  d.B_c = Eigen::MatrixXd::Zero(n, kInputs);
  d.C = Eigen::MatrixXd::Zero(kInputs, n);
  d.A.topLeftCorner(kDesignStates, kDesignStates) = A_rb;
  d.A.block(0, w, kDesignStates, kMotorStates) = h.B_p;
  d.A.block(kDesignStates, 0, kInputs, kDesignStates) = h.C_p;
  const double a = 1.0 / p.motor_tau_s;
  d.A.block(w, 0, kMotorStates, kDesignStates) = -a * K_onb;
  d.A.block(w, w, kMotorStates, kMotorStates) = -a * Eigen::MatrixXd::Identity(kMotorStates, kMotorStates);
  d.B.block(w, 0, kMotorStates, kInputs) = a * Eigen::MatrixXd::Identity(kMotorStates, kInputs);
  d.B_c.block(kDesignStates, 0, kInputs, kInputs) = -Eigen::MatrixXd::Identity(kInputs, kInputs);
  d.C.leftCols(kDesignStates) = h.C_p;
  d.tau = 0.0;
  return d;
}

Eigen::VectorXcd DesignClosedLoopPoles(const InnerLoopModel& m) {
  // x_(k+1) = Phi x_k + Gam u_(k-p), u_k = K_x x_k + sum_j K_j u_(k-j) over
  // the buffer slots j = 1..p (u_(k-j)). With the predictor K_x = K Phi^p
  // and K_j = K Phi^(j-1) Gam; without it the design model's ZOH, K_j = 0.
  const Eigen::Index n = m.model.n;
  const int p = m.predictive ? m.p : static_cast<int>(std::lround(m.delay_s / m.dT));
  Eigen::MatrixXd Phi, Gam, K_x = m.model.K_x;
  if (m.predictive) {
    Phi = m.Phi;
    Gam = m.Gam;
    K_x = m.model.K_x * m.Phi_p;
  } else {
    const control::Zoh z = control::DiscretizeZoh(m.model.plant.A, m.model.plant.B, m.dT);
    Phi = z.Phi;
    Gam = z.Gamma;
  }
  const Eigen::Index N = n + kInputs * p;
  auto slot = [&](int j) { return n + kInputs * (j - 1); };
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N);
  A.topLeftCorner(n, n) = Phi;
  if (p == 0) {
    A.topLeftCorner(n, n) += Gam * K_x;
    return A.eigenvalues();
  }
  A.block(0, slot(p), n, kInputs) = Gam;
  A.block(slot(1), 0, kInputs, n) = K_x;
  if (m.predictive)
    for (int j = 1; j <= p; ++j)  // G_u's column block p - j multiplies u_(k-j)
      A.block(slot(1), slot(j), kInputs, kInputs) = m.model.K_x * m.G_u.middleCols(kInputs * (p - j), kInputs);
  for (int j = 2; j <= p; ++j) A.block(slot(j), slot(j - 1), kInputs, kInputs).setIdentity();
  return A.eigenvalues();
}

HoverModel LinearHoverModel(const QuadrotorParams& p, double g) {
  HoverModel h;
  h.A_p = Eigen::MatrixXd::Zero(kDesignStates, kDesignStates);
  h.B_p = Eigen::MatrixXd::Zero(kDesignStates, kInputs);
  h.C_p = Eigen::MatrixXd::Zero(kInputs, kDesignStates);
  for (int i : {kX, kY, kZ, kPhi, kTheta, kPsi}) h.A_p(i, i + 1) = 1.0;
  h.A_p(kVx, kTheta) = g;               // x'' = g theta
  h.A_p(kVy, kPhi) = -g;                // y'' = -g phi
  h.B_p(kVz, 0) = 1.0 / p.mass_kg;      // z'' = dU1 / m
  h.B_p(kP, 1) = p.arm_m / p.Ixx_kgm2;  // phi'' = L U2 / Ixx
  h.B_p(kQ, 2) = p.arm_m / p.Iyy_kgm2;  // theta'' = L U3 / Iyy
  // The yaw input in thrust units, u4 = U4 / c (c = k_Q/k_T): a yaw command
  // of 1 N is the differential thrust that makes it, so all four inputs and
  // their adaptive gains share one scale (without it the yaw column adapts
  // some 60 times faster than the others and limit-cycles).
  h.B_p(kR, 3) = p.drag_torque_ratio_m / p.Izz_kgm2;  // psi'' = U4 / Izz
  h.C_p(0, kX) = h.C_p(1, kY) = h.C_p(2, kZ) = h.C_p(3, kPsi) = 1.0;
  // The onboard rate damping is part of the plant the ground loop sees.
  h.A_p(kP, kP) = -p.arm_m * p.onboard_rate_gain / p.Ixx_kgm2;
  h.A_p(kQ, kQ) = -p.arm_m * p.onboard_rate_gain / p.Iyy_kgm2;
  h.A_p(kR, kR) = -p.onboard_yaw_rate_gain / p.Izz_kgm2;
  h.A_p(kP, kPhi) = -p.arm_m * p.onboard_attitude_gain / p.Ixx_kgm2;
  h.A_p(kQ, kTheta) = -p.arm_m * p.onboard_attitude_gain / p.Iyy_kgm2;
  return h;
}

Eigen::VectorXd Gains323(const control::AdaptiveModel& M, double lambda_bar, double r_max, double gamma0) {
  // (3.23)-(3.24) with Lambda_bar = lambda_bar I over the regressor [x_t - x_eq(r), 1]; see controllers/analysis.h.
  return control::Gains323(M, Eigen::VectorXd::Constant(M.m, lambda_bar), r_max, gamma0, false, true).gamma;
}

Eigen::VectorXd MeasureHoverErrorNoise(const HoverModel& h, const Eigen::MatrixXd& K_x, double dT, double delay_s,
                                       const NoiseLevels& noise, double duration_s) {
  using Vec12 = Eigen::Matrix<double, kDesignStates, 1>;
  using Vec16 = Eigen::Matrix<double, kExtendedStates, 1>;
  const double sig[kDesignStates] = {noise.position, noise.velocity, noise.position, noise.velocity,
                                     noise.position, noise.velocity, noise.attitude, noise.rate,
                                     noise.attitude, noise.rate,     noise.attitude, noise.rate};
  Vec16 peak = Vec16::Zero();
  if (*std::max_element(sig, sig + kDesignStates) <= 0) return peak;  // no noise, no wander
  const control::Zoh z = control::DiscretizeZoh(h.A_p, h.B_p, dT);
  const Eigen::Matrix<double, kDesignStates, kDesignStates> Phi = z.Phi;
  const Eigen::Matrix<double, kDesignStates, kInputs> Gam = z.Gamma;
  const Eigen::Matrix<double, kInputs, kExtendedStates> K = K_x;
  const Eigen::Matrix<double, kInputs, kDesignStates> C = h.C_p;
  const int p = static_cast<int>(std::lround(delay_s / dT));
  const long steps = static_cast<long>(std::lround(duration_s / dT));
  engine::RandomStream rng(0, "dead_zone_hover");
  Vec12 x_p = Vec12::Zero();  // true deviation from hover
  Vec16 x = Vec16::Zero();    // the loop's measured x_t
  std::vector<Vec4> u_hist(static_cast<size_t>(p + 1), Vec4::Zero());
  for (long k = 0; k < steps; ++k) {
    for (int i = 0; i < kDesignStates; ++i) x(i) = x_p(i) + (sig[i] > 0 ? sig[i] * rng.gaussian() : 0.0);
    // The integrated output errors (3.6) from the measured outputs, as UpdateInnerLoop does.
    x.tail<4>() += dT * (C * x.head<kDesignStates>());
    peak = peak.cwiseMax(x.cwiseAbs());
    u_hist[static_cast<size_t>(k % (p + 1))] = K * x;
    const Vec4 u = u_hist[static_cast<size_t>((k + 1) % (p + 1))];  // issued p steps ago (zero before)
    x_p = Phi * x_p + Gam * u;
  }
  return peak;
}

namespace {

// MeasureHoverErrorNoise for the predictor's loop: the design plant itself
// (motor lag included) behind the loop delay, noise on the measured x_p,
// the integrals from the measured outputs, the motors' state from the
// model, the LQR on the prediction; the peaks of the measured state's
// components, the law's error to a reference model at rest.
Eigen::VectorXd PredictedHoverErrorNoise(const InnerLoopModel& m, const NoiseLevels& noise, double duration_s) {
  const double sig[kDesignStates] = {noise.position, noise.velocity, noise.position, noise.velocity,
                                     noise.position, noise.velocity, noise.attitude, noise.rate,
                                     noise.attitude, noise.rate,     noise.attitude, noise.rate};
  const Eigen::Index n = m.Phi.rows();
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(n);
  if (*std::max_element(sig, sig + kDesignStates) <= 0) return peak;
  const int p = m.p;
  const Eigen::MatrixXd C = m.model.plant.C.leftCols(kDesignStates);
  engine::RandomStream rng(0, "dead_zone_hover");
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);  // true state
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n);  // the loop's: measured x_p, own integrals, modelled w
  Eigen::MatrixXd buf = Eigen::MatrixXd::Zero(kInputs, p + 1);
  const long steps = static_cast<long>(std::lround(duration_s / m.dT));
  for (long k = 0; k < steps; ++k) {
    for (int i = 0; i < kDesignStates; ++i) z(i) = x(i) + (sig[i] > 0 ? sig[i] * rng.gaussian() : 0.0);
    z.segment<4>(kDesignStates) += m.dT * (C * z.head(kDesignStates));
    Eigen::VectorXd xh = m.Phi_p * z;
    for (int i = 0; i < p; ++i) xh += m.G_u.middleCols(kInputs * i, kInputs) * buf.col((k - p + i + (p + 1)) % (p + 1));
    peak = peak.cwiseMax(z.cwiseAbs());  // the law's error reads the measured state
    buf.col(k % (p + 1)) = m.model.K_x * xh;
    const Eigen::Vector4d u_now = buf.col((k + 1) % (p + 1));  // u_(k-p), at the motors now
    if (m.n_w) {
      const Eigen::VectorXd zn = m.Phi * z + m.Gam * u_now;
      z.tail(m.n_w) = zn.tail(m.n_w);
    }
    // The true plant: the design plant, its integrals the loop's own.
    const Eigen::VectorXd xi = x.segment<4>(kDesignStates);
    x = m.Phi * x + m.Gam * u_now;
    x.segment<4>(kDesignStates) = xi;
  }
  return peak;
}

// The law the loop flies (table 4.1's configuration) and the readings of
// the thesis it is flown in; the options' spellings checked.
control::Law SelectLaw(const InnerLoopConfig& c, InnerLoopModel& im) {
  const std::string law = c.law == "baseline" ? "Baseline" : c.law;
  control::Law which;
  try {
    which = control::LawFromName(law);
  } catch (const std::exception&) {
    throw std::invalid_argument("controller.type: unknown inner loop '" + c.law +
                                "' (known: baseline, mrac, cmrac, apc, bgf, capc, tdr)");
  }
  // MRAC as in ch. 3 knows nothing of the delay; the laws with a delay model
  // (posicast, indirect) use the loop delay, as ch. 5 does with its 40 ms.
  im.law = control::Table41Config(which);
  if (c.cmrac_form != "ch5" && c.cmrac_form != "ch4")
    throw std::invalid_argument("controller.cmrac_form: '" + c.cmrac_form + "' is not ch5 or ch4");
  if (c.reference_model != "auto" && c.reference_model != "delayed" && c.reference_model != "undelayed")
    throw std::invalid_argument("controller.reference_model: '" + c.reference_model +
                                "' is not auto, delayed or undelayed");
  if (c.dead_zone != "measured" && c.dead_zone != "uniform")
    throw std::invalid_argument("controller.dead_zone: '" + c.dead_zone + "' is not measured or uniform");
  // Chapter 5's CMRAC is (5.1)-(5.3), not chapter 4's (4.45)-(4.47).
  im.law.features.bilinear = which == control::Law::CMRAC && c.cmrac_form == "ch5";
  // Section 5.1: "the direct adaptive controller described in section 3.2 uses
  // the error between the plant state, given by (3.7), and the reference
  // model, given by (3.11)": the ch. 5 CMRAC's direct part is judged against
  // the undelayed model, as MRAC is; the delay stays in
  // its predictor, u_f(t - tau) of (5.2), in either cmrac_form. The chapter-4
  // laws keep (4.33). Under (4.33) the vehicle's integrators still integrate
  // y - r(t), the model's y_m - r(t - tau): after a step the two differ by up
  // to Delta_r tau while the model's lags (vehicles/INNER_LOOPS.md).
  im.law.features.reference_delayed =
      c.reference_model == "auto" ? which != control::Law::CMRAC : c.reference_model == "delayed";
  return which;
}

// The plant the loop is designed on: the predictor's design plant, or the
// hover model with its output integrals (and the delay, for a law with a
// delay model); sets im.predictive and im.delay_s. pred_delay_s_out: the
// delay the predictor covers.
control::DelayedPlant DesignPlant(const InnerLoopConfig& c, const RotorSetModel& rotors, const HoverModel& h, double dT,
                                  double delay_s, InnerLoopModel& im, double& pred_delay_s_out) {
  const bool delay_aware = im.law.features.posicast || im.law.features.indirect;
  // The predictor covers the delay the loop is told of (known_delay); with
  // none there is nothing to predict, and the loop is the LQR on the
  // measured state of (3.2).
  // A law with a delay model is designed on whole controller steps (its
  // delay must be one); for the others the predictor covers the whole steps
  // of the delay, the remainder under one step left to the loop's margin.
  const double known_s = c.known_delay ? delay_s : 0.0;
  const double pred_delay_s = delay_aware ? known_s : std::floor(known_s / dT + 1e-9) * dT;
  im.predictive = c.predictor && pred_delay_s > 0;
  im.delay_s = im.predictive ? pred_delay_s : delay_s;
  const double tau = (!im.predictive && delay_aware && c.known_delay) ? delay_s : 0.0;
  control::DelayedPlant plant =
      im.predictive ? PredictorDesignPlant(rotors) : control::AugmentOutputIntegral(h.A_p, h.B_p, h.C_p, tau);
  if (im.predictive) {
    // The laws read the measured state, which follows the predicted one's
    // undelayed closed loop tau later: the plant with its input delay, the
    // reference model driven by r(t - tau) (4.33), each error paired with
    // the regressor of the input that made it, phi(t - tau) (4.35), and the
    // baseline gain on the prediction (control::Update's x_feedback).
    plant.tau = pred_delay_s;
    im.law.features.reference_delayed = c.reference_model != "undelayed";
    im.law.features.delayed_regressor = true;
  }
  pred_delay_s_out = pred_delay_s;
  return plant;
}

// The LQR baseline (3.2) on the design plant, with the scenario's weights or
// the defaults.
control::LqrResult DesignLqr(const InnerLoopConfig& c, const control::DelayedPlant& plant, double delay_s,
                             const InnerLoopModel& im) {
  const Eigen::Index n = plant.n();
  Eigen::VectorXd Q = c.Q.size() ? c.Q : im.predictive ? PredictorQ(im.n_w, im.delay_s > 0) : DefaultQ(delay_s > 0);
  const Eigen::VectorXd R = c.R.size() ? c.R : im.predictive ? PredictorR(im.delay_s > 0) : DefaultR(delay_s > 0);
  if (c.Q.size() && c.Q.size() != kExtendedStates) throw std::invalid_argument("controller.Q: needs 16 entries");
  if (R.size() != kInputs) throw std::invalid_argument("controller.R: needs 4 entries");
  if (Q.minCoeff() < 0) throw std::invalid_argument("controller.Q: entries must be >= 0");
  if (!(R.minCoeff() > 0)) throw std::invalid_argument("controller.R: entries must be > 0");
  if (Q.size() < n) {  // a user's 16 weights; the motor states unweighted
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
    q.head(Q.size()) = Q;
    Q = q;
  }
  return control::Lqr(plant.A, plant.B, Eigen::MatrixXd(Q.asDiagonal()), Eigen::MatrixXd(R.asDiagonal()));
}

// x(t + tau) from x(t) and the inputs issued in the last tau, over one
// ZOH step of the design plant; the command held over the delay.
void DesignPredictor(const control::DelayedPlant& plant, double pred_delay_s, double dT, InnerLoopModel& im) {
  const Eigen::Index n = plant.n();
  im.p = static_cast<int>(control::DelaySteps(pred_delay_s, dT, "plant.tau"));
  Eigen::MatrixXd G(n, 2 * kInputs);
  G << plant.B, plant.B_c;
  const control::Zoh z = control::DiscretizeZoh(plant.A, G, dT);
  im.Phi = z.Phi;
  im.Gam = z.Gamma.leftCols(kInputs);
  im.Gam_r = z.Gamma.rightCols(kInputs);
  im.G_u = Eigen::MatrixXd::Zero(n, kInputs * im.p);
  im.G_r = Eigen::MatrixXd::Zero(n, kInputs);
  Eigen::MatrixXd Pk = Eigen::MatrixXd::Identity(n, n);  // Phi^i
  for (int i = 0; i < im.p; ++i) {
    im.G_u.middleCols(kInputs * (im.p - 1 - i), kInputs) = Pk * im.Gam;
    im.G_r += Pk * im.Gam_r;
    Pk = im.Phi * Pk;
  }
  im.Phi_p = Pk;
}

// The regressor's coordinates and the dead-zones (3.19).
void SetRegressorAndDeadZones(const InnerLoopConfig& c, const HoverModel& h, const control::DelayedPlant& plant,
                              const control::LqrResult& lqr, double dT, double delay_s, const NoiseLevels& noise,
                              InnerLoopModel& im) {
  const Eigen::Index n = plant.n();
  // The regressor of (3.12) in deviation coordinates: [x_t - x_eq(r), 1].
  // (3.12) writes [x_t, r, 1]; with absolute coordinates the altitude, its
  // command and the altitude integrator (about -2 z at equilibrium) enter
  // phi, so the effective adaptation rate grows with z^2 and a no-failure
  // climb to 5 m diverges. About the reference model's equilibrium x_eq(r)
  // the matching condition is the same (K_x x_eq(r) = 0 about hover) and the
  // r entries carry nothing the deviation does not.
  im.law.features.regressor_reference = false;
  im.law.features.regressor_deviation = true;
  im.law.features.regressor_bias = true;
  im.law.robustness.theta_max = c.theta_max;
  im.law.gains.gamma_c = c.gamma_c;
  im.law.gains.lambda_f = c.lambda_f;
  im.law.gains.gamma_Lambda = im.law.features.indirect ? c.gamma_Lambda : 0.0;
  // Dead-zone (3.19) just above the noise (section 3.5).
  const double sigma = std::max({noise.position, noise.velocity, noise.attitude, noise.rate});
  im.law.robustness.dead_zone = c.dead_zone_sigmas * sigma;
  if (c.dead_zone == "measured") {
    // Per component (section 3.5 used "several minutes worth of flight
    // data"): the positions, velocities, angles, rates and integrals each get
    // their own, from the hover the simulator flew (dead_zone_noise), or else
    // from 180 s of the design model's loop, which has no motor lag and
    // underestimates the flown rates' noise (vehicles/INNER_LOOPS.md).
    if (!(c.dead_zone_margin >= 1.0) || !std::isfinite(c.dead_zone_margin))
      throw std::invalid_argument("controller.dead_zone_margin: must be >= 1 (just larger than the noise), got " +
                                  std::to_string(c.dead_zone_margin));
    if (c.dead_zone_noise.size() && c.dead_zone_noise.size() != n)
      throw std::invalid_argument("controller.dead_zone_noise: needs " + std::to_string(n) + " entries");
    if (c.dead_zone_noise.size()) {
      im.law.robustness.dead_zones = c.dead_zone_margin * c.dead_zone_noise;
    } else if (im.predictive) {
      InnerLoopModel probe = im;
      probe.model.K_x = lqr.K_x;
      probe.model.plant = plant;
      im.law.robustness.dead_zones = c.dead_zone_margin * PredictedHoverErrorNoise(probe, noise, 180.0);
    } else {
      im.law.robustness.dead_zones = c.dead_zone_margin * MeasureHoverErrorNoise(h, lqr.K_x, dT, delay_s, noise, 180.0);
    }
  }

  if (im.n_w) {
    // The motors' modelled state carries the law's own commands, not the
    // plant's response to them: its error to the reference model is the
    // loop's effort against a disturbance, which the law must not learn as
    // one. Its components are kept out of the adaptation (an infinite
    // dead-zone: (3.19) zeroes them).
    if (im.law.robustness.dead_zones.size() == 0)
      im.law.robustness.dead_zones = Eigen::VectorXd::Constant(n, im.law.robustness.dead_zone);
    im.law.robustness.dead_zones.tail(im.n_w).setConstant(std::numeric_limits<double>::max());
  }
}

// The adaptation gains: none for the baseline, else (3.23) (or the
// scenario's), scaled by the gain rule and gain_scale.
void SetGains(const InnerLoopConfig& c, control::Law which, const control::DelayedPlant& plant,
              const control::LqrResult& lqr, double dT, const NoiseLevels& noise, InnerLoopModel& im) {
  if (which == control::Law::Baseline) {
    im.law.gains.gamma_theta = 0.0;
    im.law.gains.gamma_Lambda = 0.0;
    im.law.gains.gamma_c = im.law.features.indirect ? im.law.gains.gamma_c : 0.0;
  } else {
    // (3.23) covers the regressor [x_t, r, 1] of (3.12). The posicast laws
    // (APC, CAPC) append p = tau/dT past inputs (4.28), which (3.23) does not
    // cover: they get the smallest of the (3.23) gains, the slowest
    // adaptation of any entry. A user's `gamma` gives either the first part
    // or every entry.
    const Eigen::Index n_base = im.model.n_past > 0 ? im.model.n_past : im.model.N;
    const Eigen::VectorXd gamma = c.gamma.size() ? c.gamma : Gains323(im.model, c.lambda_bar, c.r_max, 1e-3);
    if (gamma.size() != n_base && gamma.size() != im.model.N)
      throw std::invalid_argument("controller.gamma: needs " + std::to_string(n_base) +
                                  (n_base != im.model.N ? " or " + std::to_string(im.model.N) : std::string()) +
                                  " entries");
    auto set_gains = [&](InnerLoopModel& t, double scale) {
      const Eigen::VectorXd gs = gamma * scale;
      Eigen::VectorXd full = Eigen::VectorXd::Constant(t.model.N, gs.head(std::min(gs.size(), n_base)).minCoeff());
      full.head(gs.size()) = gs;
      t.law.gains.Gamma_theta = full.asDiagonal();
      // BGF and TDR bound ||Gamma(t)|| by gamma_0 (4.50), which must be at
      // least ||Gamma(0)|| in the norm the law's rho uses (forgetting_norm);
      // twice that leaves Gamma room to grow, the F-16 tuning's starting point
      // (worlds/experiments/f16/f16.cpp, gamma_0_margin = 1).
      if (t.law.features.bgf) {
        const double g0 =
            t.law.forgetting.forgetting_norm == control::ForgettingNorm::Spectral
                ? std::max(t.law.gains.gamma_Lambda, t.law.gains.Gamma_theta.diagonal().maxCoeff())
                : std::sqrt(static_cast<double>(kInputs) * t.law.gains.gamma_Lambda * t.law.gains.gamma_Lambda +
                            t.law.gains.Gamma_theta.squaredNorm());
        t.law.forgetting.gamma_0 = 2.0 * std::max(g0, 1e-12);
      }
    };
    double scale = 1.0;
    if (!c.gamma.size()) {
      if (c.gain_rule) {  // vehicles/gain_rule.h
        InnerLoopModel full = im;
        set_gains(full, 1.0);
        full.model = control::CompileAdaptive(full.law, plant, lqr.K_x, dT);
        const GainRuleResult rr = SafeGainFraction(full, noise);
        im.gain_fraction = rr.fraction;
        im.gain_rule_why = rr.why;
        im.gain_test_delay_s = rr.test_delay_s;
        im.gain_test_lambda = rr.test_lambda;
        im.gain_test_collective = rr.test_collective;
        im.gain_test_v_step = rr.test_v_step;
        scale = rr.fraction;
      }
      scale *= c.gain_scale;
    }
    set_gains(im, scale);
  }
}

}  // namespace

InnerLoopModel CompileInnerLoop(const InnerLoopConfig& c, const RotorSetModel& rotors, double dT, double delay_s,
                                const NoiseLevels& noise) {
  if (c.law == "ftc") {  // the law before the takeover, with the takeover armed
    InnerLoopConfig b = c;
    b.law = c.ftc.before;
    b.ftc.enabled = true;
    if (b.law == "ftc") throw std::invalid_argument("controller.ftc.before: must be another inner loop");
    return CompileInnerLoop(b, rotors, dT, delay_s, noise);
  }
  InnerLoopModel im;
  im.config = c;
  im.rotors = rotors;
  im.dT = dT;
  const HoverModel h = LinearHoverModel(rotors.params, rotors.g_mps2);
  const control::Law which = SelectLaw(c, im);
  double pred_delay_s = 0.0;
  const control::DelayedPlant plant = DesignPlant(c, rotors, h, dT, delay_s, im, pred_delay_s);
  const Eigen::Index n = plant.n();
  im.n_w = static_cast<int>(n - kExtendedStates);
  const control::LqrResult lqr = DesignLqr(c, plant, delay_s, im);
  if (im.predictive) DesignPredictor(plant, pred_delay_s, dT, im);
  SetRegressorAndDeadZones(c, h, plant, lqr, dT, delay_s, noise, im);
  im.pause_steps = 1 + static_cast<int>(std::ceil(delay_s / dT - 1e-9));
  // Compile once with unit gains to get P, then set (3.23) gains. (The BGF
  // bound gamma_0 is set below, once Gamma(0) is known.)
  im.law.gains.gamma_theta = 1.0;
  if (im.law.features.bgf) im.law.forgetting.gamma_0 = 1e300;
  im.model = control::CompileAdaptive(im.law, plant, lqr.K_x, dT);
  SetGains(c, which, plant, lqr, dT, noise, im);
  im.model = control::CompileAdaptive(im.law, plant, lqr.K_x, dT);
  return im;
}

InnerLoopState MakeInnerLoopState(const InnerLoopModel& m, const Eigen::Vector4d& y0) {
  InnerLoopState s;
  // Start in trim: hovering at rest at the output y0, with the integrators
  // holding the values at which the baseline's output is zero, so a vehicle
  // already in the air does not drop while they wind up. K_I of the 4x4
  // integral block is invertible for a stabilising LQR design.
  s.x = Eigen::VectorXd::Zero(kExtendedStates);
  s.x(kX) = y0[0];
  s.x(kY) = y0[1];
  s.x(kZ) = y0[2];
  s.x(kPsi) = y0[3];
  const Eigen::MatrixXd K_p = m.model.K_x.leftCols(kDesignStates);
  const Eigen::MatrixXd K_I = m.model.K_x.middleCols(kDesignStates, 4);
  s.x.tail<4>() = K_I.fullPivLu().solve(-K_p * s.x.head(kDesignStates));
  // The horizontal integrals in the world frame (the heading frame at rest is
  // rotated by y0's heading psi0).
  const double c = m.heading_frame ? std::cos(y0[3]) : 1.0, sn = m.heading_frame ? std::sin(y0[3]) : 0.0;
  s.int_xy_W = Eigen::Matrix2d((Eigen::Matrix2d() << c, -sn, sn, c).finished()) * s.x.segment<2>(kDesignStates);
  // The motors in trim (w = 0) and nothing issued yet beyond trim.
  s.x_law = Eigen::VectorXd::Zero(m.model.n);
  s.x_law.head(kExtendedStates) = s.x;
  s.z = s.x_law;
  s.u_buf = Eigen::MatrixXd::Zero(kInputs, m.p + 1);
  s.law = control::MakeState(m.law, m.model, s.x_law);
  if (m.config.ftc.enabled)
    s.ftc_detect = MakeFtcDetector(m.rotors, static_cast<int>(std::floor(m.delay_s / m.dT + 1e-9)));
  return s;
}

namespace {

// The predictor: x(t + tau) = Phi^p x(t) + sum Phi^(p-1-i) Gam u_(k-p+i)
// + G_r r, x(t) the measured x_t with the motors' modelled state.
void Predict(const InnerLoopModel& m, InnerLoopState& s, const Eigen::Vector4d& r) {
  s.x_law.noalias() = m.Phi_p * (m.n_w ? s.z : s.x);
  const long P = m.p + 1;
  for (int i = 0; i < m.p; ++i)
    s.x_law.noalias() += m.G_u.middleCols(kInputs * i, kInputs) * s.u_buf.col((s.k - m.p + i + P) % P);
  s.x_law.noalias() += m.G_r * r;
}

// After the step's command U: the buffer takes the input the motors will
// make (after the allocator's limits), and the motors' modelled state
// advances by the input that reaches them now, u_(k-p).
void Advance(const InnerLoopModel& m, InnerLoopState& s, const Vec4& U, const Eigen::Vector4d& r, const Vec4& U_ff) {
  const QuadrotorParams& p = m.rotors.params;
  const Vec4 Ua = (m.rotors.saturation ? Unmix(m.rotors, Mix(m.rotors, U)) : U) - U_ff;
  const double c = p.drag_torque_ratio_m;
  const long P = m.p + 1;
  s.u_buf.col(s.k % P) = Eigen::Vector4d(Ua[0] - p.mass_kg * m.rotors.g_mps2, Ua[1], Ua[2], c > 0 ? Ua[3] / c : 0.0);
  if (m.n_w) {
    const Eigen::Vector4d u_now = s.u_buf.col((s.k + 1) % P);  // u_(k-p)
    s.w_hat = m.Phi.bottomRows(m.n_w) * s.z + m.Gam.bottomRows(m.n_w) * u_now + m.Gam_r.bottomRows(m.n_w) * r;
  }
  ++s.k;
}

}  // namespace

Vec4 UpdateInnerLoop(const InnerLoopModel& m, InnerLoopState& s, const Measurement& meas, const Eigen::Vector4d& cmd,
                     const Eigen::Vector2d& cmd_v_W, double t_s, const Eigen::Vector2d& cmd_a_W) {
  if (s.ftc_model) return UpdateFtc(*s.ftc_model, s.ftc, meas, cmd, cmd_v_W, t_s);
  // The fault-tolerant loop's own detection (takeover: estimate) reads each
  // sample before the law flies it; the caller engages it when it decides.
  // Every ftc loop models the thrusts it sends: its predictor starts from them.
  const bool before_ftc = m.config.ftc.enabled && std::isnan(s.ftc.t_engaged_s);
  if (before_ftc && DetectsLoss(m)) ObserveFtcDetector(m.rotors, m.dT, s.ftc_detect, meas);
  // Hover calibration (section 3.5): average the attitude over the first
  // calibration_s of hover, then re-centre the errors on it.
  const bool calibrating = m.config.calibration_s > 0 && t_s < m.config.calibration_s;
  if (calibrating) {
    s.trim_sum += Eigen::Vector3d(meas.rpy.x(), meas.rpy.y(), 0.0);
    ++s.trim_samples;
  } else if (m.config.calibration_s > 0 && !s.calibrated) {
    if (s.trim_samples > 0) s.trim_rpy = s.trim_sum / static_cast<double>(s.trim_samples);
    s.calibrated = true;
  }

  // The design state. Horizontal errors are taken relative to the command
  // and expressed in the frame of the MEASURED heading, so that pitch and
  // roll act along the axes they act on even when the heading drifts (after
  // a single-rotor loss the drag torques no longer cancel and the yaw may
  // not be holdable: vehicles/PHYSICS.md); in the world frame when the
  // plant's tilts act there (heading_frame false). The horizontal reference
  // is then 0.
  // The velocities are taken relative to the command's, so that e_h' = v_h
  // and a vehicle that follows a moving waypoint sits at the design state's
  // equilibrium, where the reference model (horizontal reference 0) is: with
  // absolute velocities a vehicle flying the circle at 0.6 m/s carries a
  // persistent model error e = x - x_m that the adaptation learns as a bias.
  const double c = m.heading_frame ? std::cos(meas.rpy.z()) : 1.0, sn = m.heading_frame ? std::sin(meas.rpy.z()) : 0.0;
  const Eigen::Matrix2d RT = (Eigen::Matrix2d() << c, sn, -sn, c).finished();
  const Eigen::Vector2d e_W = meas.p_W.head<2>() - cmd.head<2>();
  const Eigen::Vector2d e_h = RT * e_W;
  const Eigen::Vector2d v_h = RT * (m.config.feed_forward.velocity ? Eigen::Vector2d(meas.v_W.head<2>() - cmd_v_W)
                                                                   : Eigen::Vector2d(meas.v_W.head<2>()));
  const double psi = cmd[3] + Wrap(meas.rpy.z() - cmd[3]);
  const Eigen::Vector4d r(0.0, 0.0, cmd[2], cmd[3]);
  // The tilt that makes the command's acceleration (x'' = g theta, y'' =
  // -g phi in (3.2)), in the measured heading's frame, and the moments the
  // onboard stiffness takes from it (v = u - K_onb x_p): the roll and pitch
  // below are relative to it, U2 and U3 carry the moments.
  double phi_ff = 0.0, theta_ff = 0.0;
  if (m.config.feed_forward.acceleration) {
    const Eigen::Vector2d a_h = RT * cmd_a_W;
    theta_ff = a_h.x() / m.rotors.g_mps2;
    phi_ff = -a_h.y() / m.rotors.g_mps2;
  }
  const double ka = m.rotors.params.onboard_attitude_gain;
  const Vec4 U_ff(0.0, ka * phi_ff, ka * theta_ff, 0.0);

  Eigen::VectorXd& x = s.x;
  x(kX) = e_h.x();
  x(kVx) = v_h.x();
  x(kY) = e_h.y();
  x(kVy) = v_h.y();
  x(kZ) = meas.p_W.z();
  x(kVz) = meas.v_W.z();
  x(kPhi) = meas.rpy.x() - s.trim_rpy.x() - phi_ff;
  x(kP) = meas.w_B.x();
  x(kTheta) = meas.rpy.y() - s.trim_rpy.y() - theta_ff;
  x(kQ) = meas.w_B.y();
  x(kPsi) = psi;
  x(kR) = meas.w_B.z();
  // The integrated output error (3.6), e_y = y - r (3.5), forward Euler; the
  // horizontal integrals accumulate in the world frame and are rotated like
  // the errors.
  s.int_xy_W += m.dT * e_W;
  x.segment<2>(kDesignStates) = RT * s.int_xy_W;
  x(kDesignStates + 2) += m.dT * (meas.p_W.z() - cmd[2]);
  x(kDesignStates + 3) += m.dT * (psi - cmd[3]);

  // The law reads the measured state (with the motors' modelled state when
  // they lag); with the predictor the baseline gain acts on x(t + tau).
  if (m.n_w) {
    s.z.head(kExtendedStates) = x;
    s.z.tail(m.n_w) = s.w_hat;
  }
  const Eigen::VectorXd& xm = m.n_w ? s.z : x;
  if (m.predictive) Predict(m, s, r);
  const Eigen::VectorXd* xf = m.predictive ? &s.x_law : nullptr;
  Eigen::Vector4d u;
  if (calibrating) {
    u = m.model.K_x * (xf ? *xf : xm);  // the baseline alone while the trim is measured
  } else {
    if (m.config.calibration_s > 0 && s.law.step == 0) s.law = control::MakeState(m.law, m.model, xm);
    const bool pausing = m.config.pause_when_saturated && s.paused > 0;
    if (pausing) {
      s.theta_saved = s.law.theta_hat;
      s.Lambda_saved = s.law.Lambda_hat;
    }
    control::Update(m.law, m.model, s.law, xm, r, m.dT, u, xf);
    if (pausing) {  // a command of the last pause_steps was cut: keep the estimates
      s.law.theta_hat = s.theta_saved;
      s.law.Lambda_hat = s.Lambda_saved;
      --s.paused;
      ++s.paused_steps;
    }
  }
  s.u = u;
  const QuadrotorParams& p = m.rotors.params;
  Vec4 U(p.mass_kg * m.rotors.g_mps2 + u[0], u[1], u[2], p.drag_torque_ratio_m * u[3]);
  if (m.config.feed_forward.acceleration) U += U_ff;
  // Saturation as the allocator will meet it: a rotor outside [0, T_max] in
  // the unclamped mix means the command is cut (vehicles::Mix).
  const Vec4 T = MixUnclamped(m.rotors, U);
  if (m.rotors.saturation && (T.minCoeff() < 0.0 || T.maxCoeff() > m.rotors.max_thrust_N)) s.paused = m.pause_steps;
  if (m.predictive) Advance(m, s, U, r, U_ff);
  if (before_ftc && s.ftc_detect.rotor < 0) PredictFtcDetector(m.rotors, m.dT, s.ftc_detect, meas, Mix(m.rotors, U));
  return U;
}

bool DetectsLoss(const InnerLoopModel& m) { return m.config.ftc.enabled && m.config.ftc.takeover == "estimate"; }

std::string EngageFtc(const InnerLoopModel& m, InnerLoopState& s, const Vec4& lambda, const AeroCoefficients* aero,
                      double t_s) {
  if (!m.config.ftc.enabled || s.ftc_model || !std::isnan(s.ftc.t_engaged_s)) return "";
  const std::array<bool, 4> lost = LostRotors(m.rotors, lambda);
  if (std::none_of(lost.begin(), lost.end(), [](bool l) { return l; })) return "";
  s.ftc.t_engaged_s = t_s;  // tried once: a failure it cannot fly is not retried
  std::string why;
  auto f = CompileFtc(m.config.ftc, m.rotors, aero, lost, m.dT, m.delay_s, &why);
  if (!f) return "no relaxed hover (" + why + "); " + (m.config.ftc.before) + " flies on";
  const RelaxedHover& h = f->hover;
  char buf[240];
  std::snprintf(
      buf, sizeof buf,
      "relaxed hover on thrusts [%.3f %.3f %.3f %.3f] N: spin %.2f rad/s, tilt %.1f deg, margin %.0f%% of T_max",
      h.thrust_N[0], h.thrust_N[1], h.thrust_N[2], h.thrust_N[3], h.w_B.z(), h.tilt_rad * 180 / M_PI, 100 * h.margin);
  s.ftc = MakeFtcState(*f, t_s, s.ftc_detect.sent.size() ? &s.ftc_detect : nullptr);
  s.ftc_model = std::move(f);
  return buf;
}

double CollectiveHealthEstimate(const InnerLoopModel& m, const InnerLoopState& s) {
  if (m.law.features.indirect || m.law.gains.gamma_Lambda > 0) return s.law.Lambda_hat(0);
  // MRAC: with the collective's effectiveness Lambda_11 the vehicle gets
  // Lambda_11 (m g + u_1); matching the baseline's closed loop m g + K_1 x
  // needs u_1 = K_1 x + c (K_1 x + m g), c = 1/Lambda_11 - 1: the ideal
  // increment is theta_1* = c [K_1 on the states; m g on the bias entry 1 of
  // the regressor]. Least squares of theta_hat's collective column on that
  // direction, over the collective's own states (z, vz, int e_z) and the
  // bias entry, where a collective loss mostly shows (without it a loss the
  // bias had learnt would read as no loss).
  const Eigen::VectorXd k = m.model.K_x.row(0).transpose();
  const Eigen::VectorXd th = s.law.theta_hat.col(0);
  double num = 0, den = 0;
  for (int i : {static_cast<int>(kZ), static_cast<int>(kVz), kDesignStates + 2}) {
    num += th(i) * k(i);
    den += k(i) * k(i);
  }
  if (m.law.features.regressor_bias && !m.law.features.regressor_reference && th.size() > m.model.n) {
    const double mg = m.rotors.params.mass_kg * m.rotors.g_mps2;
    num += th(m.model.n) * mg;  // the bias entry follows the n state entries
    den += mg * mg;
  }
  const double c = den > 0 ? num / den : 0.0;
  return 1.0 / (1.0 + c);
}

}  // namespace raven::vehicles
