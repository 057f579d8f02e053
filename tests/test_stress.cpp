// Stiff and extreme scenes (ctest label `stress`). Each must end with status ok or a named
// watchdog cause within bounded time, with no NaN, no overlap beyond the stated tolerance, and
// an energy balance that never shows energy created where eps <= 1.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/run.hpp"

using namespace fallens;

namespace {

// The paper's scene (Fig. 3b values, relaxation 0.05 s, fall 0.1 s), N particles.
Scene base_scene(int64_t n = 1562) {
  Scene s;
  s.particles.count = n;
  s.width = 20.2 * s.particles.diameter;
  s.protocol.t_relax = 0.05;
  s.protocol.t_end = 0.1;
  return s;
}

struct Outcome {
  StopReason stop;
  EngineCounters counters;
  double e_start = 0, e_end = 0, min_gap = 0;
  bool finite = true;
  double wall_s = 0;
};

Outcome run(const Scene& s) {
  const auto t0 = std::chrono::steady_clock::now();
  Engine e(s, build_initial_state(s));
  Outcome out;
  out.e_start = energies(e.snapshot(), e.context()).total();
  out.stop = e.run();
  const Snapshot snap = e.snapshot();
  out.e_end = energies(snap, e.context()).total();
  out.counters = e.counters();
  const double d = s.particles.diameter, a = 0.5 * d;
  double worst = kNever;
  for (size_t i = 0; i < snap.x.size(); ++i) {
    out.finite = out.finite && std::isfinite(snap.x[i] + snap.y[i] + snap.vx[i] + snap.vy[i] + snap.w[i]);
    worst = std::min({worst, (snap.x[i] - a) / d, (s.width - a - snap.x[i]) / d});
  }
  out.min_gap = worst;
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// The invariants every stress scene must keep, whatever its status.
void expect_sound(const Scene& s, const Outcome& o) {
  std::printf("  [%s] status %s, %lld collisions, TC %.3g, max overlap %.2g d, %.2f s %s\n",
              ::testing::UnitTest::GetInstance()->current_test_info()->name(),
              std::string(to_string(o.stop.status)).c_str(), (long long)o.counters.collisions(),
              o.counters.collisions() ? double(o.counters.tc_collisions) / o.counters.collisions() : 0.0,
              o.counters.max_overlap, o.wall_s, o.stop.message.c_str());
  const bool named = o.stop.ok() || !o.stop.message.empty();
  EXPECT_TRUE(named) << to_string(o.stop.status);
  EXPECT_TRUE(o.finite) << "NaN or infinity in the state";
  EXPECT_LE(o.counters.max_overlap, s.stability.overlap_tolerance);
  EXPECT_GT(o.min_gap, -s.stability.overlap_tolerance) << "a particle crossed a wall";
  // Energy: what is left plus what was dissipated equals the start, and dissipation is >= 0.
  EXPECT_GE(o.counters.energy_dissipated, -1e-12 * std::fabs(o.e_start));
  EXPECT_NEAR((o.e_end + o.counters.energy_dissipated - o.e_start) / std::fabs(o.e_start), 0.0, 1e-8);
  EXPECT_LT(o.wall_s, 60.0) << "bounded time";
}

}  // namespace

TEST(Stress, StrongDissipation) {
  for (double eps : {0.1, 0.5}) {
    Scene s = base_scene();
    s.pair.eps = eps;
    s.left_wall = s.right_wall = WallFrictionMap({0.3, 1.0, 0.2});
    const Outcome o = run(s);
    expect_sound(s, o);
    EXPECT_TRUE(o.stop.ok() || o.stop.status == RunStatus::kEventRateRunaway) << o.stop.message;
  }
}

// Found by fuzzing: two perfectly plastic particles (eps = 0) in a box of elastic smooth walls.
// After their first collision the normal velocity is 0 to round-off (3.5e-18 m/s against
// 0.26 m/s); the TC model's elastic impulse was then below the velocities' last bit, so the
// same contact came up again at the same instant until the watchdog stopped the run as
// time_stuck at t = 0.00118 s. Touching pairs approaching slower than round-off no longer
// collide (time_to_pair_contact's floor), and the run ends ok.
TEST(Stress, PerfectlyPlasticPairRoundOffApproach) {
  Scene s;
  s.particles.count = 2;
  s.width = 5.0 * s.particles.diameter;
  s.pair = {0.0, 0.0, -1.0};
  s.left_wall = s.right_wall = WallFrictionMap({1.0, 0.0, -1.0});
  s.protocol.lattice_spacing = 1.1;
  s.protocol.v0 = 0.5;
  s.protocol.t_relax = 0.0;
  s.protocol.t_end = 0.05;
  s.protocol.seed = 18;
  s.stability.t_c = 1e-6;
  const Outcome o = run(s);
  expect_sound(s, o);
  EXPECT_TRUE(o.stop.ok()) << o.stop.message;
  EXPECT_GE(o.counters.pair_collisions, 1);
}

// Found by fuzzing: an elastic gas whose speed comes from v_rms_at_removal (v0 = 1e-6) or that
// feels a gravity of 1e-9 m/s^2 was stopped as a runaway after ~6000 collisions, because the
// watchdog's time unit was sqrt(d/g) or d/v0 alone. It is now the fastest of the scene's scales.
TEST(Stress, ElasticGasWhoseSpeedIsNotInV0OrG) {
  for (int variant = 0; variant < 2; ++variant) {
    Scene s;
    s.particles.count = 300;
    s.width = 10.0 * s.particles.diameter;
    s.pair = {1.0, 0.0, -1.0};
    s.protocol.t_relax = 0.0;
    s.protocol.t_end = 0.05;
    s.stability.t_c = 1e-6;
    if (variant == 0) {
      s.gravity = 0.0;
      s.protocol.v0 = 1e-6;
      s.protocol.v_rms_at_removal = 0.577;
    } else {
      s.gravity = 1e-9;
      s.protocol.v0 = 1.0;
    }
    const Outcome o = run(s);
    expect_sound(s, o);
    EXPECT_TRUE(o.stop.ok()) << "variant " << variant << ": " << o.stop.message;
  }
}

TEST(Stress, VeryHighFriction) {
  Scene s = base_scene();
  s.pair.mu = 10.0;
  s.left_wall = s.right_wall = WallFrictionMap({0.98, 10.0, 0.2});
  const Outcome o = run(s);
  expect_sound(s, o);
  EXPECT_TRUE(o.stop.ok()) << o.stop.message;
}

TEST(Stress, PerfectlyRoughBetaPlusOne) {
  Scene s = base_scene();
  s.pair.beta0 = 1.0;
  s.left_wall = s.right_wall = WallFrictionMap({0.98, 1.0, 1.0});
  const Outcome o = run(s);
  expect_sound(s, o);
  EXPECT_TRUE(o.stop.ok()) << o.stop.message;
}

TEST(Stress, SingleColumnAndTwoDiameterBox) {
  for (double width_d : {1.05, 2.0}) {
    Scene s = base_scene(80);
    s.width = width_d * s.particles.diameter;
    const Outcome o = run(s);
    expect_sound(s, o);
    EXPECT_TRUE(o.stop.ok()) << width_d << ": " << o.stop.message;
  }
}

TEST(Stress, TallPileAspectRatio20) {
  Scene s = base_scene();
  s.width = 10.1 * s.particles.diameter;
  // S0 = 20: h0 = 20 L = 202 d, i.e. about 231 layers of 10 and 9 particles.
  s.particles.count = lattice_count(s.width, s.particles.diameter, 1.01, 231);
  const Outcome o = run(s);
  expect_sound(s, o);
  EXPECT_TRUE(o.stop.ok()) << o.stop.message;
}

TEST(Stress, HundredThousandParticles) {
  Scene s = base_scene(100000);
  s.width = 1250.0 * s.particles.diameter;
  s.protocol.t_relax = 0.001;
  s.protocol.t_end = 0.001;
  const Outcome o = run(s);
  expect_sound(s, o);
  EXPECT_TRUE(o.stop.ok()) << o.stop.message;
  EXPECT_GT(o.counters.collisions(), 100000);
}

TEST(Stress, PileAtRestOnThePiston) {
  Scene s = base_scene();
  s.protocol.v0 = 0.0;
  const Outcome o = run(s);
  expect_sound(s, o);
  EXPECT_TRUE(o.stop.ok() || o.stop.status == RunStatus::kEventRateRunaway) << o.stop.message;
}

TEST(Stress, ExactlyTouchingLatticeTouchingTheWalls) {
  // s = d and L = 20 d: every neighbour and both walls are touched at t = -t_r.
  Scene s = base_scene();
  s.protocol.lattice_spacing = 1.0;
  s.width = 20.0 * s.particles.diameter;
  const ParticleArrays p = build_initial_state(s);
  EXPECT_DOUBLE_EQ(p.x[0], s.radius());
  const Outcome o = run(s);
  expect_sound(s, o);
  EXPECT_TRUE(o.stop.ok() || o.stop.status == RunStatus::kEventRateRunaway) << o.stop.message;
}

TEST(Stress, TcModelOffAndLarge) {
  for (double t_c : {0.0, 1e-3}) {
    Scene s = base_scene();
    s.stability.t_c = t_c;
    const Outcome o = run(s);
    expect_sound(s, o);
    if (t_c == 0.0)
      EXPECT_TRUE(o.stop.ok() || o.stop.status == RunStatus::kInelasticCollapse) << o.stop.message;
    else
      EXPECT_TRUE(o.stop.ok()) << o.stop.message;
  }
}

// In units of d and sqrt(d/g) the dynamics is scale free: the paper's scene at d = 1e-6 m and at
// d = 1 m, with v0, t_r, t_end and t_c scaled, must give the same first 1000 events.
TEST(Stress, ScaleInvarianceOverTheFirstThousandEvents) {
  struct FirstEvents : Observer {
    std::vector<CollisionRecord> seen;
    bool wants_collisions() const override { return true; }
    void on_collision(const CollisionRecord& r) override {
      if (seen.size() < 1000) seen.push_back(r);
    }
  };
  const auto scaled = [](double d) {
    Scene s = base_scene();
    const double ref = 1.5e-3, time_scale = std::sqrt(d / ref), speed_scale = time_scale;
    s.particles.diameter = d;
    s.width = 20.2 * d;
    s.protocol.v0 *= speed_scale;
    s.protocol.t_relax *= time_scale;
    s.stability.t_c *= time_scale;
    return s;
  };
  std::vector<std::vector<CollisionRecord>> events;
  for (double d : {1e-6, 1.0}) {
    Scene s = scaled(d);
    s.protocol.t_end = 0.0;
    Engine e(s, build_initial_state(s));
    FirstEvents obs;
    e.add_observer(obs);
    ASSERT_TRUE(e.run().ok());
    ASSERT_EQ(obs.seen.size(), 1000u);
    // Into units: time from the start in sqrt(d/g).
    const double unit = std::sqrt(d / s.gravity);
    for (auto& r : obs.seen) r.time = (r.time + s.protocol.t_relax) / unit;
    events.push_back(obs.seen);
  }
  for (size_t k = 0; k < 1000; ++k) {
    // The same contact; which partner's prediction came up first may differ by round-off.
    const auto pair = [](const CollisionRecord& r) { return std::minmax(r.i, r.j); };
    ASSERT_EQ(pair(events[0][k]), pair(events[1][k])) << k;
    ASSERT_NEAR(events[0][k].time / events[1][k].time, 1.0, 1e-9) << k;
  }
}

// Beyond the first events ED trajectories are chaotic, so at d = 1e-6 m and d = 1 m (v0, t_r,
// t_end, t_c and the sampling scaled with sqrt(d/g)) the fall's Gamma_0 and the first-crack
// heights must agree within their standard errors over seeds.
TEST(Stress, ScaleInvarianceOfGammaAndCracksOverSeeds) {
  const auto scaled = [](double d, uint64_t seed) {
    Scene s = base_scene();
    const double k = std::sqrt(d / 1.5e-3);  // time and speed scale
    s.particles.diameter = d;
    s.width = 20.2 * d;
    s.protocol.v0 *= k;
    s.protocol.t_relax *= k;
    s.protocol.t_end *= k;
    s.protocol.seed = seed;
    s.stability.t_c = 1e-9 * k;
    s.measure.top.enabled = true;
    s.measure.top.dt *= k;
    s.measure.cracks.enabled = true;
    s.measure.cracks.dt *= k;
    s.measure.cracks.bond_gap = 0.05;
    return s;
  };
  const auto mean_se = [](const std::vector<double>& v) {
    double m = 0, q = 0;
    for (double x : v) m += x;
    m /= v.size();
    for (double x : v) q += (x - m) * (x - m);
    return std::pair{m, std::sqrt(q / (v.size() - 1) / v.size())};
  };
  std::vector<double> gamma[2], crack[2];
  for (int scale = 0; scale < 2; ++scale) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const RunResult r = run_scene(scaled(scale == 0 ? 1e-6 : 1.0, seed));
      ASSERT_EQ(r.status, "ok") << r.message;
      gamma[scale].push_back(r.fall.gamma);
      const Crack* first = nullptr;
      for (const Crack& c : r.cracks)
        if (!first || c.t_open < first->t_open) first = &c;
      if (first) crack[scale].push_back(first->relative_height);
    }
  }
  const auto [g0, se0] = mean_se(gamma[0]);
  const auto [g1, se1] = mean_se(gamma[1]);
  std::printf("  Gamma_0: d = 1e-6 m %.4f +- %.4f, d = 1 m %.4f +- %.4f\n", g0, se0, g1, se1);
  EXPECT_LT(std::fabs(g0 - g1), 3.0 * std::hypot(se0, se1) + 1e-9);
  // A standard error needs two first cracks at each scale.
  ASSERT_GE(crack[0].size(), 2u) << "runs that cracked at d = 1e-6 m";
  ASSERT_GE(crack[1].size(), 2u) << "runs that cracked at d = 1 m";
  const auto [c0, ce0] = mean_se(crack[0]);
  const auto [c1, ce1] = mean_se(crack[1]);
  std::printf("  first-crack height: %.3f +- %.3f (%zu runs) vs %.3f +- %.3f h0 (%zu runs)\n", c0, ce0,
              crack[0].size(), c1, ce1, crack[1].size());
  EXPECT_LT(std::fabs(c0 - c1), 3.0 * std::hypot(ce0, ce1) + 1e-9);
}
