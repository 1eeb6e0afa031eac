// Raven's LQR baseline re-implemented outside Raven, from its design as the
// installed API gives it (K_x, the predictor's matrices, the trim), flown
// through raven::worlds::Env at collective_and_torques, and compared with
// the built-in baseline flying the same world: the largest differences of
// position [m] and attitude [rad] over the run are printed; the exit status
// is 0 when both are within 1e-6.
//
//   baseline_outside WORLD.yaml
#include <cmath>
#include <cstdio>
#include <vector>

#include "vehicles/inner_loop.h"
#include "worlds/sim/env.h"

using namespace raven;

// The baseline: u = K_x x_law, x_law the design state predicted one loop
// delay ahead; U = (m g + u1, u2, u3, c u4).
class Baseline {
 public:
  Baseline(const vehicles::InnerLoopModel& m, const vehicles::InnerLoopState& s0)
      : m_(m), x_(s0.x), w_(s0.w_hat), u_buf_(s0.u_buf), int_xy_(s0.int_xy_W), k_(s0.k) {}

  vehicles::Vec4 operator()(const double* o, double t) {
    const double* p = o;
    const double *v = o + 3, *rpy = o + 6, *w = o + 9, *cmd = o + 12, *cmd_v = o + 16;
    if (m_.config.calibration_s > 0 && t < m_.config.calibration_s) {
      sum_ += Eigen::Vector2d(rpy[0], rpy[1]);
      ++n_;
    } else if (m_.config.calibration_s > 0 && n_ > 0) {
      trim_ = sum_ / n_;
      n_ = 0;
    }
    const double c = std::cos(rpy[2]), s = std::sin(rpy[2]);
    Eigen::Matrix2d RT;
    RT << c, s, -s, c;
    const Eigen::Vector2d e_W(p[0] - cmd[0], p[1] - cmd[1]);
    const Eigen::Vector2d e_h = RT * e_W;
    const Eigen::Vector2d v_h =
        RT * (m_.config.feed_forward.velocity ? Eigen::Vector2d(v[0] - cmd_v[0], v[1] - cmd_v[1])
                                              : Eigen::Vector2d(v[0], v[1]));
    const double psi = cmd[3] + std::remainder(rpy[2] - cmd[3], 2 * M_PI);
    const Eigen::Vector4d r(0.0, 0.0, cmd[2], cmd[3]);
    int_xy_ += m_.dT * e_W;
    x_.head<12>() << e_h.x(), v_h.x(), e_h.y(), v_h.y(), p[2], v[2], rpy[0] - trim_.x(), w[0], rpy[1] - trim_.y(), w[1],
        psi, w[2];
    x_.segment<2>(12) = RT * int_xy_;
    x_(14) += m_.dT * (p[2] - cmd[2]);
    x_(15) += m_.dT * (psi - cmd[3]);
    Eigen::VectorXd z(x_.size() + m_.n_w);
    z << x_, w_.head(m_.n_w);
    const vehicles::QuadrotorParams& qp = m_.rotors.params;
    const double mg = qp.mass_kg * m_.rotors.g_mps2, cq = qp.drag_torque_ratio_m;
    Eigen::Vector4d u;
    if (!m_.predictive) {
      u = m_.model.K_x * z;
    } else {
      const long P = m_.p + 1;
      Eigen::VectorXd x_law = m_.Phi_p * z + m_.G_r * r;
      for (int i = 0; i < m_.p; ++i) x_law += m_.G_u.middleCols(4 * i, 4) * u_buf_.col((k_ - m_.p + i + P) % P);
      u = m_.model.K_x * x_law;
      const vehicles::Vec4 U(mg + u[0], u[1], u[2], cq * u[3]);
      u_buf_.col(k_ % P) = Eigen::Vector4d(U[0] - mg, U[1], U[2], U[3] / cq);  // as the motors will make it
      if (m_.n_w) {
        const Eigen::Vector4d u_now = u_buf_.col((k_ + 1) % P);
        w_ = m_.Phi.bottomRows(m_.n_w) * z + m_.Gam.bottomRows(m_.n_w) * u_now + m_.Gam_r.bottomRows(m_.n_w) * r;
      }
      ++k_;
    }
    return vehicles::Vec4(mg + u[0], u[1], u[2], cq * u[3]);
  }

 private:
  const vehicles::InnerLoopModel& m_;
  Eigen::VectorXd x_;
  Eigen::Vector4d w_;
  Eigen::MatrixXd u_buf_;
  Eigen::Vector2d int_xy_, sum_ = Eigen::Vector2d::Zero(), trim_ = Eigen::Vector2d::Zero();
  long k_ = 0, n_ = 0;
};

// The true position and attitude of vehicle 0 after every step.
template <typename Act>
std::vector<Eigen::Matrix<double, 6, 1>> Fly(worlds::Env& env, Act act) {
  std::vector<Eigen::Matrix<double, 6, 1>> rows;
  std::vector<double> obs(env.observation_size()), a(env.action_size());
  auto record = [&] {
    const engine::BodyState b = env.sim().vehicle_state(0);
    Eigen::Matrix<double, 6, 1> r;
    r << b.p_WB, vehicles::EulerZYX(b.q_WB);
    rows.push_back(r);
  };
  record();
  while (!env.terminated() && !env.truncated()) {
    env.observation(obs.data());
    act(obs.data(), a.data(), env.sim().time_s());
    env.step(a.data(), a.size());
    record();
  }
  return rows;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: baseline_outside WORLD.yaml (a world whose vehicle 0 flies the baseline)\n");
    return 2;
  }
  try {
    const worlds::WorldSpec spec = worlds::LoadScenario(argv[1]);
    worlds::EnvOptions builtin;
    builtin.level = worlds::ActionLevel::kBuiltin;
    worlds::Env reference(spec, builtin);
    const auto want = Fly(reference, [](const double*, double*, double) {});
    worlds::EnvOptions own;
    own.level = worlds::ActionLevel::kCollectiveAndTorques;
    own.vehicles = {0};
    worlds::Env env(spec, own);
    Baseline law(*env.sim().inner_model(0), *env.sim().inner_state(0));
    const auto got = Fly(env, [&law](const double* o, double* a, double t) { Eigen::Vector4d::Map(a) = law(o, t); });
    if (got.size() != want.size()) {
      std::printf("the flights differ in length: %zu and %zu steps\n", got.size(), want.size());
      return 1;
    }
    double dp = 0, da = 0;
    for (size_t k = 0; k < got.size(); ++k) {
      dp = std::max(dp, (got[k].head<3>() - want[k].head<3>()).cwiseAbs().maxCoeff());
      da = std::max(da, (got[k].tail<3>() - want[k].tail<3>()).cwiseAbs().maxCoeff());
    }
    std::printf("%zu steps: max |dp| %.3g m, max |d angle| %.3g rad\n", got.size(), dp, da);
    return dp <= 1e-6 && da <= 1e-6 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "baseline_outside: %s\n", e.what());
    return 2;
  }
}
