#include "fallens/engine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "fallens/initial_state.hpp"

using namespace fallens;

namespace {

Scene small_pile(int64_t n = 200, double width_d = 10.1) {
  Scene s;
  s.particles.count = n;
  s.width = width_d * s.particles.diameter;
  s.protocol.t_relax = 0.01;
  s.protocol.t_end = 0.02;
  return s;
}

ParticleArrays one_ball(double x, double y, double vx, double vy) {
  ParticleArrays p;
  p.x = {x}; p.y = {y}; p.vx = {vx}; p.vy = {vy}; p.w = {0.0};
  return p;
}

// Records apex heights between piston bounces from the collision stream.
struct PistonBounces : Observer {
  std::vector<double> rebound_speed;
  bool wants_collisions() const override { return true; }
  void on_collision(const CollisionRecord& r) override {
    if (r.j == static_cast<int32_t>(Partner::kPiston)) rebound_speed.push_back(r.py);  // m = 1 below
  }
};

double min_gap_over_d(const Snapshot& s, const Scene& scene) {
  const double d = scene.particles.diameter, a = 0.5 * d;
  double worst = kNever;
  for (size_t i = 0; i < s.x.size(); ++i) {
    worst = std::min({worst, (s.x[i] - a) / d, (scene.width - a - s.x[i]) / d});
    for (size_t j = i + 1; j < s.x.size(); ++j)
      worst = std::min(worst, (std::hypot(s.x[i] - s.x[j], s.y[i] - s.y[j]) - d) / d);
  }
  return worst;
}

}  // namespace

TEST(Engine, FreeFallIsAnExactParabola) {
  Scene s = small_pile(1);
  s.protocol.t_relax = 0.0;
  s.protocol.t_end = 0.3;
  const ParticleArrays p = one_ball(0.01, 0.5, 0.0, 0.7);
  Engine e(s, p);
  ASSERT_TRUE(e.run().ok());
  const Snapshot snap = e.snapshot();
  const double t = 0.3;
  EXPECT_NEAR(snap.y[0], 0.5 + 0.7 * t - 0.5 * 9.81 * t * t, 1e-15);
  EXPECT_NEAR(snap.vy[0], 0.7 - 9.81 * t, 1e-15);
  EXPECT_EQ(e.counters().collisions(), 0);
}

TEST(Engine, BallOnPistonLosesHeightAsEpsSquaredPerBounce) {
  Scene s = small_pile(1);
  s.particles.density = 6.0 / (M_PI * std::pow(s.particles.diameter, 3));  // m = 1 kg
  s.protocol.t_relax = 0.0;
  s.protocol.remove_piston = false;
  s.piston = {0.8, 0.0, -1.0};
  s.stability.t_c = 0.0;
  s.protocol.t_end = 1.2;
  const double a = s.radius();
  Engine e(s, one_ball(0.01, a + 0.1, 0.0, 0.0));
  PistonBounces bounces;
  e.add_observer(bounces);
  ASSERT_TRUE(e.run().ok());
  ASSERT_GE(bounces.rebound_speed.size(), 5u);
  // Impulse (1 + eps) v_k; apex height v_k'^2 / 2g falls by eps^2 from bounce to bounce.
  for (size_t k = 1; k < 5; ++k) {
    const double ratio = std::pow(bounces.rebound_speed[k] / bounces.rebound_speed[k - 1], 2);
    EXPECT_NEAR(ratio, 0.64, 1e-10) << "bounce " << k;
  }
  EXPECT_NEAR(bounces.rebound_speed[0], 1.8 * std::sqrt(2 * 9.81 * 0.1), 1e-12);
}

TEST(Engine, RelaxedLatticeHasNoOverlap) {
  Scene s = small_pile(400);
  s.protocol.t_end = 0.0;
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run().ok());
  EXPECT_GT(e.counters().collisions(), 1000);
  EXPECT_GT(min_gap_over_d(e.snapshot(), s), -1e-9);
  EXPECT_LT(e.counters().max_overlap, 1e-9);
}

TEST(Engine, SameSeedGivesBitIdenticalStates) {
  Scene s = small_pile(300);
  struct Outcome {
    Snapshot snap;
    double time;
    EngineCounters counters;
  };
  const auto run = [&](uint64_t seed) {
    s.protocol.seed = seed;
    Engine e(s, build_initial_state(s));
    EXPECT_TRUE(e.run().ok());
    return Outcome{e.snapshot(), e.time(), e.counters()};
  };
  const Outcome a = run(7), b = run(7), c = run(8);
  const auto same_bits = [](const std::vector<double>& u, const std::vector<double>& v) {
    return u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(double)) == 0;
  };
  ASSERT_EQ(a.snap.x.size(), 300u);
  EXPECT_TRUE(same_bits(a.snap.x, b.snap.x));
  EXPECT_TRUE(same_bits(a.snap.y, b.snap.y));
  EXPECT_TRUE(same_bits(a.snap.vx, b.snap.vx));
  EXPECT_TRUE(same_bits(a.snap.vy, b.snap.vy));
  EXPECT_TRUE(same_bits(a.snap.w, b.snap.w));
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.counters.pair_collisions, b.counters.pair_collisions);
  EXPECT_EQ(a.counters.wall_collisions, b.counters.wall_collisions);
  EXPECT_EQ(a.counters.piston_collisions, b.counters.piston_collisions);
  EXPECT_EQ(a.counters.shell_crossings, b.counters.shell_crossings);
  EXPECT_EQ(a.counters.stale_events, b.counters.stale_events);
  EXPECT_EQ(a.counters.tc_collisions, b.counters.tc_collisions);
  EXPECT_EQ(a.counters.energy_dissipated, b.counters.energy_dissipated);
  EXPECT_EQ(a.counters.max_overlap, b.counters.max_overlap);
  // Another seed starts from other velocities, so the states part.
  EXPECT_FALSE(same_bits(a.snap.x, c.snap.x));
}

TEST(Engine, ObserversDoNotChangeTheRun) {
  Scene s = small_pile(300);
  Engine plain(s, build_initial_state(s));
  ASSERT_TRUE(plain.run().ok());
  Engine watched(s, build_initial_state(s));
  PistonBounces obs;
  watched.add_observer(obs);
  ASSERT_TRUE(watched.run().ok());
  const Snapshot a = plain.snapshot(), b = watched.snapshot();
  EXPECT_EQ(std::memcmp(a.y.data(), b.y.data(), a.y.size() * sizeof(double)), 0);
}

TEST(Engine, ElasticRunConservesEnergy) {
  Scene s = small_pile(300);
  s.pair = kElasticSmooth;
  s.left_wall = WallFrictionMap(kElasticSmooth);
  s.right_wall = WallFrictionMap(kElasticSmooth);
  Engine e(s, build_initial_state(s));
  const double e0 = energies(e.snapshot(), e.context()).total();
  ASSERT_TRUE(e.run().ok());
  const double e1 = energies(e.snapshot(), e.context()).total();
  EXPECT_NEAR((e1 - e0) / e0, 0.0, 1e-9);
  EXPECT_FALSE(e.spins_active());
}

TEST(Engine, FrictionlessSceneNeverSpins) {
  Scene s = small_pile(300);
  s.pair = {0.9, 0.0, 0.3};
  s.left_wall = WallFrictionMap({0.9, 0.0, 0.3});
  s.right_wall = WallFrictionMap({0.9, 0.0, 0.3});
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run().ok());
  for (double w : e.snapshot().w) ASSERT_EQ(w, 0.0);
}

TEST(Engine, DissipationNeverCreatesEnergy) {
  Scene s = small_pile(300);
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run_until(0.0).ok());
  const double e0 = energies(e.snapshot(), e.context()).total();
  ASSERT_TRUE(e.run().ok());
  const Energies e1 = energies(e.snapshot(), e.context());
  EXPECT_GT(e.counters().energy_dissipated, 0.0);
  // Energy balance: what is left plus what collisions dissipated is what there was.
  EXPECT_NEAR((e1.total() + e.counters().energy_dissipated - e0) / e0, 0.0, 1e-9);
  EXPECT_TRUE(e.spins_active());
}

// A dense dissipative pile kept on the piston (eps = 0.3, mu = 1 everywhere) until t = 0.5 s.
// The runs with and without the TC model differ only in t_c, so they share this pile of N.
constexpr int64_t kDensePile = 400;
Scene dense_dissipative_pile(double t_c) {
  Scene s = small_pile(kDensePile);
  const ContactCoefficients c{0.3, 1.0, 0.2};
  s.pair = s.piston = c;
  s.left_wall = s.right_wall = WallFrictionMap(c);
  s.protocol.remove_piston = false;
  s.protocol.t_end = 0.5;
  s.stability.t_c = t_c;
  return s;
}

TEST(Engine, DenseDissipativePileWithTcModelRunsToHalfASecond) {
  // t_c = 5e-4 s keeps this test fast; the stress suite and the t_c study cover small t_c.
  const Scene s = dense_dissipative_pile(5e-4);
  Engine e(s, build_initial_state(s));
  const StopReason stop = e.run();
  EXPECT_TRUE(stop.ok()) << stop.message;
  EXPECT_DOUBLE_EQ(e.time(), 0.5);
  EXPECT_GT(e.counters().tc_collisions, 0);
  EXPECT_GT(min_gap_over_d(e.snapshot(), s), -1e-6);
}

TEST(Engine, DenseDissipativePileWithoutTcModelStopsWithCollapse) {
  const Scene s = dense_dissipative_pile(0.0);
  Engine e(s, build_initial_state(s));
  const StopReason stop = e.run();
  EXPECT_EQ(stop.status, RunStatus::kInelasticCollapse) << stop.message;
  EXPECT_LT(e.time(), 0.5);
  EXPECT_EQ(stop.time, e.time());
  // Bounded: the watchdog looks at every block of max(10^4, 10 N) = 10^4 events.
  EXPECT_LT(e.counters().collisions(), 50'000'000);
  // The block's span is the one number the test cannot know in advance; it must be below the
  // 10^4 sqrt(d/g) / (10^6 N) that the default rate limit allows.
  double span = 0.0;
  ASSERT_EQ(std::sscanf(stop.message.c_str(), "%*d events within %lf s", &span), 1) << stop.message;
  EXPECT_LT(span, 1e4 * s.time_unit() / (1e6 * kDensePile));
  std::ostringstream expected;
  expected << "10000 events within " << span << " s at t = " << stop.time
           << " s (limit 1e+06 events per particle per sqrt(d/g)); the TC model is off (t_c = 0) in a "
              "dissipative phase";
  EXPECT_EQ(stop.message, expected.str());
}

TEST(Engine, RelaxationKeepsSpinsZeroAndPistonPresent) {
  Scene s = small_pile(200);
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run_until(-0.001).ok());
  EXPECT_TRUE(e.piston_present());
  EXPECT_FALSE(e.spins_active());
  ASSERT_TRUE(e.run_until(0.001).ok());
  EXPECT_FALSE(e.piston_present());
  EXPECT_TRUE(e.spins_active());
}

TEST(Engine, EventLimitStopsWithItsName) {
  Scene s = small_pile(200);
  s.stability.max_events = 1000;
  Engine e(s, build_initial_state(s));
  const StopReason stop = e.run();
  EXPECT_EQ(stop.status, RunStatus::kEventLimit);
  EXPECT_EQ(e.counters().collisions(), 1000);
  EXPECT_EQ(to_string(stop.status), "event_limit");
}

TEST(InitialState, PaperLatticeHas39ParticlesPerTwoRows) {
  const auto rows = lattice_rows(20.2, 1.0, 1.01);
  EXPECT_EQ(rows.even, 20);
  EXPECT_EQ(rows.odd, 19);
  EXPECT_EQ(lattice_count(20.2, 1.0, 1.01, 80), 1560);
  EXPECT_EQ(lattice_layers(20.2, 1.0, 1.01, 1562), 81);
}

TEST(InitialState, VelocitiesAreUniformInRangeAndSeeded) {
  Scene s = small_pile(2000, 40.4);
  const ParticleArrays p = build_initial_state(s);
  double sum2 = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    ASSERT_LE(std::fabs(p.vx[i]), s.protocol.v0);
    sum2 += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
  }
  // Uniform on [-v0, v0]: <v_x^2 + v_y^2> = 2 v0^2 / 3, within 5% for 2000 particles.
  EXPECT_NEAR(sum2 / p.size() / (2.0 * s.protocol.v0 * s.protocol.v0 / 3.0), 1.0, 0.05);
  EXPECT_EQ(philox_uniform(3, RandomStream::kInitialVelocities, 10),
            philox_uniform(3, RandomStream::kInitialVelocities, 10));
  EXPECT_NE(philox_uniform(3, RandomStream::kInitialVelocities, 10),
            philox_uniform(4, RandomStream::kInitialVelocities, 10));
}

TEST(WallFrictionMap, UniformBandedAndStrip) {
  WallFrictionMap m({0.98, 1.0, 0.2});
  EXPECT_TRUE(m.uniform());
  EXPECT_EQ(m.at(0.5).mu, 1.0);
  m.add_band({0.0, 1.0, {0.98, 0.5, 0.2}});
  m.add_band({1.0, 2.0, {0.98, 0.7, 0.2}});
  m.add_band({0.4, 0.6, {0.9, 3.0, 0.5}});  // an engraved strip over the first segment
  EXPECT_FALSE(m.uniform());
  EXPECT_EQ(m.at(-0.1).mu, 1.0);
  EXPECT_EQ(m.at(0.1).mu, 0.5);
  EXPECT_EQ(m.at(0.5).mu, 3.0);
  EXPECT_EQ(m.at(0.5).eps, 0.9);
  EXPECT_EQ(m.at(0.7).mu, 0.5);
  EXPECT_EQ(m.at(1.5).mu, 0.7);
  EXPECT_EQ(m.at(2.0).mu, 1.0);
  EXPECT_THROW(m.add_band({1.0, 1.0, {}}), std::invalid_argument);
}

TEST(Engine, OverlapBeyondToleranceStopsWithItsName) {
  // Two particles placed 1 % of d too close and approaching: their first collision finds the
  // overlap, 0.01 d > the 1e-6 d tolerance, and the watchdog names it.
  Scene s = small_pile(2);
  s.protocol.t_relax = 0.0;
  s.gravity = 0.0;
  const double d = s.particles.diameter;
  ParticleArrays p;
  p.x = {0.004, 0.004 + 0.99 * d};
  p.y = {0.01, 0.01};
  p.vx = {0.1, -0.1};
  p.vy = {0.0, 0.0};
  p.w = {0.0, 0.0};
  Engine e(s, p);
  const StopReason stop = e.run();
  EXPECT_EQ(stop.status, RunStatus::kOverlap);
  EXPECT_NEAR(e.counters().max_overlap, 0.01, 1e-12);
  EXPECT_EQ(stop.message.rfind("particles 0 and 1 overlap by 0.01 d at t = 0 s (tolerance 1e-06 d)", 0), 0u)
      << stop.message;
}

// A hot elastic gas makes every particle leave its shell many times: the neighbour lists are
// rebuilt often, and a contact they missed would let two particles pass through each other.
// Sampled snapshots check every pair directly.
TEST(Engine, HotGasRebuildsNeighbourListsWithoutMissingAContact) {
  Scene s = small_pile(150, 20.2);
  s.pair = kElasticSmooth;
  s.left_wall = WallFrictionMap(kElasticSmooth);
  s.right_wall = WallFrictionMap(kElasticSmooth);
  s.protocol.v0 = 0.5;  // fast enough to spread the lattice into a gas above the piston
  s.protocol.remove_piston = false;
  s.protocol.t_relax = 0.0;
  s.protocol.t_end = 0.2;
  struct Gaps : Observer {
    const Scene& scene;
    double worst = kNever;
    explicit Gaps(const Scene& sc) : scene(sc) {}
    std::vector<double> sample_times() const override {
      std::vector<double> t;
      for (int k = 1; k <= 40; ++k) t.push_back(0.005 * k);
      return t;
    }
    void on_sample(const Snapshot& snap, const SnapshotContext&) override {
      worst = std::min(worst, min_gap_over_d(snap, scene));
    }
  } gaps(s);
  Engine e(s, build_initial_state(s));
  e.add_observer(gaps);
  const double e0 = energies(e.snapshot(), e.context()).total();
  ASSERT_TRUE(e.run().ok());
  EXPECT_GT(e.counters().shell_crossings, 20 * 150);
  EXPECT_GT(gaps.worst, -1e-9);
  EXPECT_LT(e.counters().max_overlap, 1e-9);
  EXPECT_NEAR(energies(e.snapshot(), e.context()).total() / e0 - 1.0, 0.0, 1e-9);
}

// The shells follow the pile's mean fall, so a pile falling as a whole rebuilds few lists: a
// fall of D = g t^2 / 2 with shells fixed in space would cost about N D / h crossings.
TEST(Engine, ShellsFollowAFallingPile) {
  Scene s = small_pile(400);
  s.protocol.t_end = 0.08;
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run().ok());
  const double fall = 0.5 * s.gravity * 0.08 * 0.08;
  const double fixed_shells = 400 * fall / (kShellHalfWidth * s.particles.diameter);
  EXPECT_LT(static_cast<double>(e.counters().shell_crossings), 0.3 * fixed_shells)
      << e.counters().shell_crossings << " crossings";
  EXPECT_LT(e.counters().max_overlap, 1e-9);
}

// Overlapping particles are refused before any event: more of them near one place than the
// packing bound allows fills a neighbour list, and the constructor names the particle.
TEST(Engine, OverlappingInitialStateIsRefused) {
  Scene s = small_pile(17);
  ParticleArrays p;
  for (int k = 0; k < 17; ++k) {
    p.x.push_back(0.005);
    p.y.push_back(0.005);
    p.vx.push_back(0.0);
    p.vy.push_back(0.0);
    p.w.push_back(0.0);
  }
  try {
    Engine e(s, p);
    FAIL() << "accepted 17 particles at one point";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "particle 16 starts overlapping others: more than 15 neighbours");
  }
}
