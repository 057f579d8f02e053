// The moment the piston goes (paper II B 3) and the fall fit that follows it (Eq. 7): the
// velocity rescale to protocol.v_rms_at_removal, and Gamma fitted with the measured v_cm(0) and
// the lattice's S0.
#include <gtest/gtest.h>

#include <cmath>

#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/run.hpp"
#include "small_pile.hpp"
#include "same_bits.hpp"

using namespace fallens;

namespace {

Scene small_scene() { return small_pile_scene(300, 0.01, 0.03); }

double rms_speed(const Snapshot& s) {
  double sum = 0.0;
  for (size_t i = 0; i < s.vx.size(); ++i) sum += s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i];
  return std::sqrt(sum / static_cast<double>(s.vx.size()));
}

// Records the state the observers see at t = 0.
struct AtRemoval : Observer {
  Snapshot seen;
  std::vector<double> sample_times() const override { return {0.0}; }
  void on_sample(const Snapshot& s, const SnapshotContext&) override { seen = s; }
};

}  // namespace

TEST(FallProtocol, RemovalRescalesEveryVelocityByOneFactor) {
  const Scene plain = small_scene();
  Scene scaled = plain;
  scaled.protocol.v_rms_at_removal = 0.03;
  AtRemoval a, b;
  Engine ea(plain, build_initial_state(plain)), eb(scaled, build_initial_state(scaled));
  ea.add_observer(a);
  eb.add_observer(b);
  ASSERT_TRUE(ea.run_until(0.0).ok());
  ASSERT_TRUE(eb.run_until(0.0).ok());

  // The relaxation is the same run up to t = 0; the observers at t = 0 already see the rescale.
  EXPECT_TRUE(same_bits(a.seen.x, b.seen.x) && same_bits(a.seen.y, b.seen.y));
  const double v_plain = rms_speed(a.seen);
  EXPECT_GT(std::abs(v_plain - 0.03), 0.01);  // the relaxed pile is elsewhere (0.07 m/s here)
  EXPECT_NEAR(rms_speed(b.seen), 0.03, 1e-15);
  const double f = 0.03 / v_plain;
  for (size_t i = 0; i < a.seen.vx.size(); ++i) {
    EXPECT_NEAR(b.seen.vx[i], f * a.seen.vx[i], 1e-15);
    EXPECT_NEAR(b.seen.vy[i], f * a.seen.vy[i], 1e-15);
    EXPECT_EQ(b.seen.w[i], 0.0);  // the relaxation is smooth: nothing spins yet
  }
  // The engine's own state carries the new velocities on: the run goes on from them.
  const Snapshot now = eb.snapshot(0.0);
  EXPECT_NEAR(rms_speed(now), 0.03, 1e-15);
  ASSERT_TRUE(eb.run_until(0.002).ok());
}

TEST(FallProtocol, WithoutRelaxationTheInitialVelocitiesAreRescaled) {
  Scene s = small_scene();
  s.protocol.t_relax = 0.0;
  s.protocol.v_rms_at_removal = 0.02;
  const ParticleArrays p = build_initial_state(s);
  double sum = 0.0;
  for (size_t i = 0; i < p.size(); ++i) sum += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
  const double f = 0.02 / std::sqrt(sum / static_cast<double>(p.size()));
  const Engine e(s, p);
  const Snapshot at0 = e.snapshot(0.0);
  EXPECT_NEAR(rms_speed(at0), 0.02, 1e-15);
  for (size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(at0.vx[i], f * p.vx[i], 1e-15);
}

TEST(FallProtocol, ZeroLeavesTheRelaxedVelocities) {
  const Scene s = small_scene();  // v_rms_at_removal = 0 by default
  AtRemoval a;
  Engine e(s, build_initial_state(s));
  e.add_observer(a);
  ASSERT_TRUE(e.run_until(0.0).ok());
  EXPECT_EQ(s.protocol.v_rms_at_removal, 0.0);
  EXPECT_GT(rms_speed(a.seen), 0.05);  // heated by the settling lattice, never rescaled
}

TEST(FallProtocol, RunReportsTheRescaledSpeed) {
  Scene s = small_scene();
  s.protocol.v_rms_at_removal = 0.04;
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, "ok") << r.message;
  EXPECT_NEAR(r.v_rms_t0, 0.04, 1e-15);
  // What the relaxation alone gave is kept: the same scene without the rescale.
  const RunResult plain = run_scene(small_scene());
  EXPECT_EQ(plain.v_rms_relaxed, plain.v_rms_t0);
  EXPECT_NEAR(r.v_rms_relaxed, plain.v_rms_t0, 1e-15 * plain.v_rms_t0);
  EXPECT_GT(r.v_rms_relaxed, 0.05);
}

TEST(FallProtocol, GammaIsFittedWithTheMeasuredVelocityAndTheLatticeAspectRatio) {
  Scene s = small_scene();
  s.measure.top.enabled = true;  // mu_w = 1: the walls hold the pile back
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, "ok") << r.message;
  const TopResult& top = r.top;
  ASSERT_EQ(top.v_cm.size(), top.t.size());
  ASSERT_GT(top.t.size(), 10u);

  // S0 from the lattice: layers times the row height over L (paper: 80 layers, S0 ~ 3.5).
  EXPECT_EQ(r.fall.h0, initial_pile_height(s));
  EXPECT_EQ(r.fall.S0, initial_aspect_ratio(s));
  EXPECT_LT(r.fall.h0, top.h_top.front());  // the flyers' top is higher

  // Least squares by hand: y = h_cm - v_cm(0) t = c - Gamma g t^2 / 2 over [0, t_fit_end],
  // two unknowns (c, Gamma), closed-form normal equations.
  const double v0 = top.v_cm.front(), g = s.gravity;
  double n = 0, su = 0, suu = 0, sy = 0, suy = 0;
  for (size_t i = 0; i < top.t.size(); ++i) {
    if (top.t[i] > r.fall.t_fit_end) continue;
    const double u = -0.5 * g * top.t[i] * top.t[i], y = top.h_cm[i] - v0 * top.t[i];
    n += 1; su += u; suu += u * u; sy += y; suy += u * y;
  }
  const double gamma = (n * suy - su * sy) / (n * suu - su * su);
  EXPECT_EQ(r.fall.points, static_cast<int>(n));
  EXPECT_NEAR(r.fall.gamma, gamma, 1e-9);
  EXPECT_NEAR(r.fall.K_mu_w, -std::log(r.fall.gamma) / r.fall.S0, 1e-14);
  EXPECT_LT(r.fall.gamma, 0.95);
}
