#include "fallens/engine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "fallens/initial_state.hpp"
#include "small_pile.hpp"
#include "same_bits.hpp"

using namespace fallens;

namespace {

Scene small_pile(int64_t n = 200, double width_d = 10.1) { return small_pile_scene(n, 0.01, 0.02, width_d); }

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
  ASSERT_EQ(a.snap.x.size(), 300u);
  expect_same_state(a.snap, b.snap);
  EXPECT_EQ(a.time, b.time);
  expect_same_counters(a.counters, b.counters);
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
  EXPECT_TRUE(same_bits(a.y, b.y));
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
  EXPECT_FALSE(e.spins_active());
  for (double w : e.snapshot().w) ASSERT_EQ(w, 0.0);
}

// Friction without a rough surface (mu > 0, beta_0 = -1) is smooth too: beta = min(-1, ...) = -1
// leaves the tangential impulse, and with it every spin, at zero.
TEST(Engine, SmoothSurfaceWithFrictionNeverSpins) {
  Scene s = small_pile(300);
  s.pair = {0.9, 0.5, -1.0};
  s.left_wall = WallFrictionMap({0.9, 1.0, -1.0});
  s.right_wall = WallFrictionMap({0.9, 1.0, -1.0});
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run().ok());
  EXPECT_FALSE(e.spins_active());
  EXPECT_GT(e.counters().pair_collisions, 1000);
  EXPECT_GT(e.counters().wall_collisions, 100);
  for (double w : e.snapshot().w) ASSERT_EQ(w, 0.0);
}

// The rough path with no rough contact reached: a rough band far above the pile switches spins
// on, yet pair contacts with mu > 0 and beta_0 = -1, at every angle, leave every spin exactly 0
// (the spin change is -(a/I) p_t with p_t = 0, not a difference of rounded products).
TEST(Engine, SmoothContactsInTheRoughPathLeaveSpinsExactlyZero) {
  Scene s = small_pile(300);
  s.pair = {0.9, 0.5, -1.0};
  const double d = s.particles.diameter;
  for (WallFrictionMap* wall : {&s.left_wall, &s.right_wall}) {
    *wall = WallFrictionMap({0.9, 0.0, -1.0});
    wall->add_band({40.0 * d, 42.0 * d, {0.9, 1.0, 0.2}});  // the pile's top is at ~28 d
  }
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run().ok());
  EXPECT_TRUE(e.spins_active());
  EXPECT_GT(e.counters().pair_collisions, 10000);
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
           << " s (limit 1e+06 events per particle per time unit of " << s.time_unit()
           << " s); the TC model is off (t_c = 0) in a dissipative phase";
  EXPECT_EQ(stop.message, expected.str());
}

TEST(Engine, RelaxationKeepsSpinsZeroAndPistonPresent) {
  Scene s = small_pile(200);  // the paper's rough, dissipative coefficients after t = 0
  Engine e(s, build_initial_state(s));
  const double e_start = energies(e.snapshot(), e.context()).total();
  ASSERT_TRUE(e.run_until(-0.001).ok());
  EXPECT_TRUE(e.piston_present());
  EXPECT_FALSE(e.spins_active());
  EXPECT_GT(e.counters().collisions(), 1000);
  for (double w : e.snapshot().w) ASSERT_EQ(w, 0.0);
  // Relaxation is elastic and smooth everywhere (paper II B 3): energy is conserved by the
  // collisions themselves, not by the bookkeeping, and nothing is booked as dissipated.
  ASSERT_TRUE(e.run_until(0.0).ok());
  EXPECT_LT(std::fabs(energies(e.snapshot(), e.context()).total() - e_start) / e_start, 1e-9);
  EXPECT_EQ(e.counters().energy_dissipated, 0.0);
  EXPECT_EQ(e.counters().tc_collisions, 0);
  for (double w : e.snapshot().w) ASSERT_EQ(w, 0.0);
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
  EXPECT_EQ(stop.message, "reached max_events = 1000");
  EXPECT_EQ(stop.time, e.time());
  EXPECT_LT(e.time(), 0.0);  // 1000 collisions come well within the relaxation
  EXPECT_EQ(e.counters().collisions(), 1000);
  EXPECT_EQ(to_string(stop.status), "event_limit");
}

TEST(InitialState, PaperLatticeHas39ParticlesPerTwoRows) {
  const auto rows = lattice_rows(20.2, 1.0, 1.01);
  EXPECT_EQ(rows.even, 20);
  EXPECT_EQ(rows.odd, 19);
  EXPECT_EQ(lattice_count(20.2, 1.0, 1.01, 80), 1560);
  EXPECT_EQ(lattice_layers(20.2, 1.0, 1.01, 1562), 81);
  // The paper's "80 layers": h0 counts the 81st row, which holds 2 of its 20, by its fill.
  Scene paper;  // N = 1562, L = 20.2 d
  const double row = lattice_row_height(paper), d = paper.particles.diameter;
  EXPECT_NEAR(initial_pile_height(paper) / row, 80.1, 1e-12);
  EXPECT_NEAR(initial_aspect_ratio(paper), 80.1 * row / (20.2 * d), 1e-12);
  for (const auto& [count, rows] : {std::pair{1560, 80.0}, {1580, 81.0}, {1599, 82.0}, {1, 0.05}}) {
    paper.particles.count = count;
    EXPECT_NEAR(initial_pile_height(paper) / row, rows, 1e-12) << count << " particles";
  }
}

// The lattice is centred between the walls: the gaps beside the two walls are equal, for the
// longer of the two kinds of rows, whatever the width (it used to put all the leftover width on
// the right: 0.005 d against 0.305 d at L = 20.5 d). Rows stay a half spacing apart.
TEST(InitialState, LatticeIsCentredBetweenTheWalls) {
  for (const double width_d : {20.2, 20.5, 24.0, 20.7, 1.5}) {
    Scene s = small_pile(200, width_d);
    const double d = s.particles.diameter, a = 0.5 * d, sp = s.protocol.lattice_spacing * d;
    const auto rows = lattice_rows(s.width, d, s.protocol.lattice_spacing);
    s.particles.count = rows.even + rows.odd;
    const ParticleArrays p = build_initial_state(s);
    const double left = *std::min_element(p.x.begin(), p.x.end()) - a;
    const double right = s.width - a - *std::max_element(p.x.begin(), p.x.end());
    EXPECT_NEAR(left, right, 1e-12 * d) << "L = " << width_d << " d";
    EXPECT_GE(left, 0.5 * (s.protocol.lattice_spacing - 1.0) * d - 1e-12 * d) << "L = " << width_d << " d";
    if (rows.odd > 0) {  // the first odd row starts a half spacing right of the first even one
      EXPECT_NEAR(p.x[static_cast<size_t>(rows.even)] - p.x[0], 0.5 * sp, 1e-12 * d) << "L = " << width_d << " d";
    }
  }
  // The paper's width fits whole spacings: nothing moves, to the bit (0.005 d beside each wall).
  Scene paper = small_pile(39, 20.2);
  const ParticleArrays p = build_initial_state(paper);
  const double d = paper.particles.diameter;
  EXPECT_EQ(p.x[0], 0.5 * d + 0.5 * (paper.protocol.lattice_spacing - 1.0) * d);
}

TEST(InitialState, VelocitiesAreUniformInRangeAndSeeded) {
  Scene s = small_pile(2000, 40.4);
  const ParticleArrays p = build_initial_state(s);
  ASSERT_EQ(p.size(), 2000u);
  double sum2 = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    ASSERT_LE(std::fabs(p.vx[i]), s.protocol.v0) << "particle " << i;
    ASSERT_LE(std::fabs(p.vy[i]), s.protocol.v0) << "particle " << i;
    ASSERT_EQ(p.w[i], 0.0) << "particle " << i;
    sum2 += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
  }
  // Uniform on [-v0, v0]: <v_x^2 + v_y^2> = 2 v0^2 / 3, within 5% for 2000 particles.
  EXPECT_NEAR(sum2 / p.size() / (2.0 * s.protocol.v0 * s.protocol.v0 / 3.0), 1.0, 0.05);
  // The state depends on the seed alone: built twice, bit for bit the same; another seed gives
  // other velocities on the same lattice.
  const ParticleArrays again = build_initial_state(s);
  expect_same_state(p, again);
  s.protocol.seed += 1;
  const ParticleArrays other = build_initial_state(s);
  EXPECT_TRUE(same_bits(p.x, other.x));
  EXPECT_TRUE(same_bits(p.y, other.y));
  size_t differ = 0;
  for (size_t i = 0; i < p.size(); ++i) differ += p.vx[i] != other.vx[i] && p.vy[i] != other.vy[i];
  EXPECT_EQ(differ, p.size());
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
  // Bands are half-open, [lo, hi): each lower edge is the band's own, each upper edge the next's.
  EXPECT_EQ(m.at(0.0).mu, 0.5);
  EXPECT_EQ(m.at(0.4).mu, 3.0);
  EXPECT_EQ(m.at(0.6).mu, 0.5);
  EXPECT_EQ(m.at(1.0).mu, 0.7);
  EXPECT_EQ(m.at(std::nextafter(0.0, -1.0)).mu, 1.0);
  // Heights outside every band, a NaN among them, get the base itself (a NaN once read one
  // past the last band's value).
  for (double y : {std::nan(""), -HUGE_VAL, HUGE_VAL}) EXPECT_EQ(&m.at(y), &m.base()) << y;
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

// ---- Height-dependent wall friction (Scene::left_wall / right_wall with bands) ----

TEST(WallFrictionMap, RoughAndDissipativeLookAtEveryBand) {
  const WallFrictionMap smooth(kElasticSmooth);
  EXPECT_FALSE(smooth.any_rough());
  EXPECT_FALSE(smooth.any_dissipative());

  WallFrictionMap rough_band(kElasticSmooth);
  rough_band.add_band({0.01, 0.03, {1.0, 0.5, 0.2}});  // elastic but rough
  EXPECT_FALSE(rough_band.base().rough());
  EXPECT_TRUE(rough_band.any_rough());
  EXPECT_TRUE(rough_band.any_dissipative());  // a rough contact loses energy to its tangential part

  WallFrictionMap lossy_band(kElasticSmooth);
  lossy_band.add_band({0.01, 0.03, {0.9, 0.0, -1.0}});  // inelastic but smooth
  EXPECT_FALSE(lossy_band.any_rough());
  EXPECT_TRUE(lossy_band.any_dissipative());

  // Friction on a smooth surface (beta_0 = -1) is no roughness either.
  WallFrictionMap sliding_band(kElasticSmooth);
  sliding_band.add_band({0.01, 0.03, {1.0, 1.0, -1.0}});
  EXPECT_FALSE(sliding_band.any_rough());
  EXPECT_FALSE(sliding_band.any_dissipative());
}

namespace {

// A wall smooth and elastic everywhere except the band [0.01, 0.03) m: eps_w 0.9, mu_w 1, beta_0w 0.2.
WallFrictionMap banded_wall() {
  WallFrictionMap m(kElasticSmooth);
  m.add_band({0.01, 0.03, {0.9, 1.0, 0.2}});
  return m;
}

// One ball 1 mm from a wall, flying at it at 1 m/s and rising at 0.2 m/s, without gravity; it
// hits the wall once, at t = 1 ms, at the height y0 + 0.2 mm, and is at x ~ L/2 by t_end.
Snapshot one_wall_hit(double y0, bool left, bool& spins_active) {
  Scene s = small_pile(1);
  s.gravity = 0.0;
  s.protocol.t_relax = 0.0;
  s.protocol.t_end = 0.01;
  s.pair = kElasticSmooth;
  s.left_wall = s.right_wall = banded_wall();
  const double a = s.radius();
  Engine e(s, left ? one_ball(a + 1e-3, y0, -1.0, 0.2) : one_ball(s.width - a - 1e-3, y0, 1.0, 0.2));
  spins_active = e.spins_active();
  EXPECT_TRUE(e.run().ok());
  EXPECT_EQ(e.counters().wall_collisions, 1);
  return e.snapshot();
}

}  // namespace

TEST(Engine, WallCoefficientsAreTakenAtTheContactHeight) {
  const double a = small_pile(1).radius();
  for (const bool left : {true, false}) {
    SCOPED_TRACE(left ? "left wall" : "right wall");
    const double out = left ? 1.0 : -1.0;  // the wall normal, pointing into the box
    bool spins = false;
    // Below the band the wall is smooth and elastic: a mirror reflection.
    const Snapshot below = one_wall_hit(0.005, left, spins);
    EXPECT_TRUE(spins);  // the band makes the wall rough somewhere, so spins are tracked
    EXPECT_NEAR(below.vx[0], out * 1.0, 1e-12);
    EXPECT_NEAR(below.vy[0], 0.2, 1e-12);
    EXPECT_EQ(below.w[0], 0.0);
    // In the band (Eq. 2 with m_2 = infinity, n = (out, 0), t = z x n = (0, out)):
    // v_n = -1, v_t = 0.2 out; beta = min(0.2, -1 + 1 (1.9) (3.5) 1 / 0.2) = 0.2 (sticking);
    // Delta P = m (1.9 n - (2/7) (1.2) v_t t), so vx' = 0.9 out, vy' = 0.2 - 0.48/7, and
    // w' = -(a/I) (n x Delta P) = -(1 / (0.4 m a)) (-(2/7) m 1.2 0.2 out) = out (0.48/7) / (0.4 a).
    const Snapshot inside = one_wall_hit(0.02, left, spins);
    EXPECT_TRUE(spins);
    EXPECT_NEAR(inside.vx[0], out * 0.9, 1e-12);
    EXPECT_NEAR(inside.vy[0], 0.2 - 0.48 / 7.0, 1e-12);
    EXPECT_NEAR(inside.w[0], out * (0.48 / 7.0) / (0.4 * a), 1e-12 * (0.48 / 7.0) / (0.4 * a));
    // The contact point leaves with -beta_0 of its tangential speed: 0.2 - a w' ... = -0.2 * 0.2.
    EXPECT_NEAR(inside.vy[0] - out * a * inside.w[0], -0.2 * 0.2, 1e-12);
  }
}

// ---- The TC model, collision by collision ----

// engine.cpp: a collision at t is elastic and smooth when either partner's last collision (with
// anything: particle, wall or piston, TC or not, relaxation included) was less than t_c before
// t. The observer keeps its own record of the last collision times from the collision stream.
TEST(Engine, TcModelActsExactlyWhenAPartnerCollidedWithinTc) {
  const Scene s = dense_dissipative_pile(5e-4);
  struct TcRule : Observer {
    double t_c;
    std::vector<double> last;
    int64_t checked = 0, tc = 0, mismatches = 0, tangential = 0, tc_before_zero = 0;
    TcRule(double tc_duration, size_t n) : t_c(tc_duration), last(n, -kNever) {}
    bool wants_collisions() const override { return true; }
    void on_collision(const CollisionRecord& r) override {
      const double t = r.time;
      if (t > 0.0) {
        const bool expected = t - last[r.i] < t_c || (r.j >= 0 && t - last[r.j] < t_c);
        ++checked;
        mismatches += r.tc_elastic != expected;
        if (r.tc_elastic) {
          ++tc;
          // Elastic and smooth: the impulse lies along the normal, Delta P x n = 0 ...
          const double p = std::hypot(r.px, r.py);
          tangential += std::fabs(r.px * r.ny - r.py * r.nx) > 1e-15 * p;
          // ... and nothing is lost.
          tangential += r.energy_lost != 0.0;
        }
      } else {
        tc_before_zero += r.tc_elastic;  // the relaxation has no TC model (t_c = 0 there)
      }
      last[r.i] = t;
      if (r.j >= 0) last[r.j] = t;
    }
  } rule(s.stability.t_c, static_cast<size_t>(s.particles.count));
  Engine e(s, build_initial_state(s));
  e.add_observer(rule);
  const StopReason stop = e.run();
  EXPECT_TRUE(stop.ok()) << stop.message;  // the rule is checked on whatever was run
  EXPECT_EQ(rule.mismatches, 0) << "of " << rule.checked;
  EXPECT_EQ(rule.tangential, 0);
  EXPECT_EQ(rule.tc_before_zero, 0);
  // Both kinds occur in this pile, so the rule is tested both ways.
  EXPECT_GT(rule.tc, 1000);
  EXPECT_GT(rule.checked - rule.tc, 1000);
  EXPECT_EQ(rule.tc, e.counters().tc_collisions);
}

// ---- Watchdog stops with their names ----

TEST(Engine, EventRateBeyondTheLimitStopsAsRunaway) {
  Scene s = small_pile(200);
  s.stability.max_rate_per_particle = 1.0;
  Engine e(s, build_initial_state(s));
  const StopReason stop = e.run();
  // The first block of max(10^4, 10 N) = 10^4 events, started at t = -t_relax, already took less
  // than the 10^4 sqrt(d/g) / N = 0.62 s that a rate of 1 allows (the whole run is 0.03 s). The
  // TC model is on (t_c = 1e-6 s), so it is a plain runaway, not a collapse.
  EXPECT_EQ(stop.status, RunStatus::kEventRateRunaway) << stop.message;
  EXPECT_EQ(to_string(stop.status), "event_rate_runaway");
  EXPECT_GT(stop.time, -s.protocol.t_relax);
  EXPECT_LT(stop.time, s.protocol.t_end);
  EXPECT_EQ(stop.time, e.time());
  const double span = stop.time - (-s.protocol.t_relax);
  EXPECT_LT(span, 1e4 * s.time_unit() / (1.0 * 200));
  std::ostringstream expected;
  expected << "10000 events within " << span << " s at t = " << stop.time
           << " s (limit 1 events per particle per time unit of " << s.time_unit() << " s)";
  EXPECT_EQ(stop.message, expected.str());
}

// A ball coming to rest on a fully plastic piston (eps = 0) without the TC model: its rebounds
// shrink to round-off, and a rise of 2 vy/g below the clock's resolution came back with vy
// still upward, so the piston pulled it (found by review: py = 5.8e-8, 4.7e-24, -1.2e-40).
// The piston only ever pushes, and the run ends named.
TEST(Engine, PistonNeverPullsABallComingToRest) {
  Scene s = small_pile(1, 3.0);
  s.protocol.t_relax = 0.0;
  s.protocol.t_end = 0.01;
  s.protocol.v0 = 0.0;
  s.protocol.remove_piston = false;
  s.piston = {0.0, 0.0, -1.0};
  s.stability.t_c = 0.0;
  struct Pushes : Observer {
    int64_t hits = 0, pulls = 0;
    bool wants_collisions() const override { return true; }
    void on_collision(const CollisionRecord& r) override {
      if (r.j != static_cast<int32_t>(Partner::kPiston)) return;
      ++hits;
      pulls += r.py < 0.0;
    }
  } piston;
  Engine e(s, build_initial_state(s));
  e.add_observer(piston);
  const StopReason stop = e.run();
  EXPECT_EQ(stop.status, RunStatus::kInelasticCollapse) << stop.message;  // TC off, dissipative
  EXPECT_GT(piston.hits, 2);
  EXPECT_EQ(piston.pulls, 0);
  EXPECT_GE(e.snapshot().y[0] - s.radius(), -1e-9 * s.particles.diameter);
}

// A ball at rest on the piston touches it with zero normal speed: each contact is a collision
// now that changes nothing, so time cannot advance. The watchdog names it after one block.
TEST(Engine, BallAtRestOnThePistonStopsAsTimeStuck) {
  Scene s = small_pile(1);
  s.protocol.t_relax = 0.0;
  s.protocol.remove_piston = false;
  Engine e(s, one_ball(0.01, s.radius(), 0.0, 0.0));
  const StopReason stop = e.run();
  EXPECT_EQ(stop.status, RunStatus::kTimeStuck) << stop.message;
  EXPECT_EQ(to_string(stop.status), "time_stuck");
  EXPECT_EQ(stop.time, 0.0);
  EXPECT_EQ(e.time(), 0.0);
  std::ostringstream expected;  // sqrt(d/g): the ball has no speed
  expected << "10000 events within 0 s at t = 0 s (limit 1e+06 events per particle per time unit of "
           << std::sqrt(s.particles.diameter / s.gravity) << " s)";
  EXPECT_EQ(stop.message, expected.str());
  // The 10^4-th event is the one the watchdog refused: 9999 collisions were made.
  EXPECT_EQ(e.counters().piston_collisions, 9999);
  EXPECT_EQ(e.snapshot().vy[0], 0.0);
}

// The only way to a non-finite velocity with finite input is overflow: a ball of m = 1 kg at
// |v| = 1e308 (finite) touching a wall gets a normal impulse m (1 + eps_w) |v| > DBL_MAX.
TEST(Engine, OverflowingVelocityStopsAsNonFinite) {
  Scene s = small_pile(1);
  s.particles.density = 6.0 / (M_PI * std::pow(s.particles.diameter, 3));  // m = 1 kg
  s.gravity = 0.0;
  s.protocol.t_relax = 0.0;
  s.protocol.t_end = 1e-3;
  Engine e(s, one_ball(s.radius(), 0.01, -1e308, 0.0));
  const StopReason stop = e.run();
  EXPECT_EQ(stop.status, RunStatus::kNonFinite) << stop.message;
  EXPECT_EQ(to_string(stop.status), "non_finite");
  EXPECT_EQ(stop.message, "non-finite velocity after a boundary collision of 0 at t = 0 s");
  EXPECT_EQ(stop.time, 0.0);
  EXPECT_EQ(e.counters().wall_collisions, 0);  // the failed collision is not counted
}

// ---- The paper's lattice after relaxation ----

TEST(Engine, PaperLatticeRelaxesWithoutOverlap) {
  const Scene s;  // N = 1562, L = 20.2 d, s = 1.01 d, t_r = 0.05 s
  ASSERT_EQ(s.particles.count, 1562);
  Engine e(s, build_initial_state(s));
  ASSERT_TRUE(e.run_until(0.0).ok());
  EXPECT_GT(e.counters().piston_collisions, 100);
  EXPECT_GT(e.counters().wall_collisions, 100);
  const Snapshot snap = e.snapshot();
  ASSERT_EQ(snap.x.size(), 1562u);
  EXPECT_GT(min_gap_over_d(snap, s), -1e-9);  // pairs and lateral walls
  const double d = s.particles.diameter, a = s.radius();
  double piston = kNever;
  for (const double y : snap.y) piston = std::min(piston, (y - a) / d);
  EXPECT_GT(piston, -1e-9);
  EXPECT_LT(piston, 0.01);  // the bottom row does sit on the piston
  EXPECT_LT(e.counters().max_overlap, 1e-9);
}

// ---- One pair collision in the engine against the closed form ----

namespace {

struct Recorder : Observer {
  std::vector<CollisionRecord> records;
  bool wants_collisions() const override { return true; }
  void on_collision(const CollisionRecord& r) override { records.push_back(r); }
};

Scene two_ball_scene(const ContactCoefficients& pair) {
  Scene s = small_pile(2, 20.2);  // L = 30.3 mm: the balls meet near x = 15 mm
  s.gravity = 0.0;
  s.protocol.t_relax = 0.0;
  s.protocol.t_end = 0.01;
  s.pair = pair;
  return s;
}

ParticleArrays two_balls(double x1, double y1, double vx1, double x2, double y2, double vx2) {
  ParticleArrays p;
  p.x = {x1, x2}; p.y = {y1, y2}; p.vx = {vx1, vx2}; p.vy = {0.0, 0.0}; p.w = {0.0, 0.0};
  return p;
}

}  // namespace

TEST(Engine, HeadOnPairCollisionMatchesTheClosedForm) {
  const ContactCoefficients c{0.8, 0.5, 0.2};  // rough: the engine takes its rough path
  const Scene s = two_ball_scene(c);
  const double d = s.particles.diameter;
  const double x1 = 0.014, x2 = 0.0157, v1 = 0.7, v2 = -0.3;
  Engine e(s, two_balls(x1, 0.01, v1, x2, 0.01, v2));
  Recorder rec;
  e.add_observer(rec);
  ASSERT_TRUE(e.run().ok());
  ASSERT_EQ(rec.records.size(), 1u);
  EXPECT_EQ(e.counters().pair_collisions, 1);
  const CollisionRecord& r = rec.records[0];
  EXPECT_NEAR(r.time, ((x2 - x1) - d) / (v1 - v2), 1e-15 * r.time);
  EXPECT_NEAR(r.nx, -1.0, 1e-15);  // rx / |rx|, computed as rx * (1 / |rx|)
  EXPECT_EQ(r.ny, 0.0);
  const Snapshot snap = e.snapshot();
  // Along the line of centres: relative velocity -eps times what it was, momentum kept.
  EXPECT_NEAR(snap.vx[0] - snap.vx[1], -c.eps * (v1 - v2), 1e-15);
  EXPECT_NEAR(snap.vx[0] + snap.vx[1], v1 + v2, 1e-15);
  EXPECT_NEAR(r.px, -0.5 * s.mass() * (1.0 + c.eps) * (v1 - v2), 1e-15 * s.mass());
  EXPECT_EQ(r.py, 0.0);
  // Head-on there is no tangential contact velocity, hence no spin and no sideways motion.
  EXPECT_EQ(snap.w[0], 0.0);
  EXPECT_EQ(snap.w[1], 0.0);
  EXPECT_EQ(snap.vy[0], 0.0);
  EXPECT_EQ(snap.vy[1], 0.0);
  // Lost: (1 - eps^2)/2 m_12 v_n^2 with m_12 = m/2.
  EXPECT_NEAR(r.energy_lost, 0.5 * (1.0 - c.eps * c.eps) * 0.5 * s.mass() * (v1 - v2) * (v1 - v2),
              1e-12 * s.mass());
}

// Ball 1 moving right at v hits ball 2 at rest, whose centre is b = sigma/2 higher: at contact
// n = (r_1 - r_2)/sigma = (-sqrt(sigma^2 - b^2), -b)/sigma, t = z x n = (-n_y, n_x).
TEST(Engine, ObliquePairCollisionMatchesTheClosedForm) {
  for (const double mu : {0.5, 0.05}) {  // sticking (beta = beta_0) and Coulomb sliding
    SCOPED_TRACE(mu);
    const ContactCoefficients c{0.8, mu, 0.2};
    const Scene s = two_ball_scene(c);
    const double d = s.particles.diameter, a = s.radius(), m = s.mass(), q = 0.4;
    const double x1 = 0.014, y1 = 0.01, x2 = 0.0158, y2 = y1 + 0.5 * d, v = 0.5;
    Engine e(s, two_balls(x1, y1, v, x2, y2, 0.0));
    Recorder rec;
    e.add_observer(rec);
    ASSERT_TRUE(e.run().ok());
    ASSERT_EQ(rec.records.size(), 1u);
    const double b = y2 - y1, dx = std::sqrt(d * d - b * b);
    const CollisionRecord& r = rec.records[0];
    EXPECT_NEAR(r.time, ((x2 - x1) - dx) / v, 1e-14 * r.time);
    const double nx = -dx / d, ny = -b / d, tx = -ny, ty = nx;
    EXPECT_NEAR(r.nx, nx, 1e-12);
    EXPECT_NEAR(r.ny, ny, 1e-12);
    const double vn = v * nx, vt = v * tx;  // v_c = (v, 0): no spin before
    const double beta = std::min(c.beta0, -1.0 + mu * (1.0 + c.eps) * (1.0 + 1.0 / q) * std::fabs(vn) / std::fabs(vt));
    if (mu == 0.5) {
      EXPECT_EQ(beta, c.beta0);
    } else {
      EXPECT_LT(beta, c.beta0);
    }
    const double m12 = 0.5 * m;
    const double pn = -m12 * (1.0 + c.eps) * vn, pt = -(q / (1.0 + q)) * m12 * (1.0 + beta) * vt;
    const double px = pn * nx + pt * tx, py = pn * ny + pt * ty;
    EXPECT_NEAR(r.px, px, 1e-12 * m);
    EXPECT_NEAR(r.py, py, 1e-12 * m);
    const Snapshot snap = e.snapshot();
    EXPECT_NEAR(snap.vx[0], v + px / m, 1e-12);
    EXPECT_NEAR(snap.vy[0], py / m, 1e-12);
    EXPECT_NEAR(snap.vx[1], -px / m, 1e-12);
    EXPECT_NEAR(snap.vy[1], -py / m, 1e-12);
    // Eq. 1b/1d: both spin the same way, dw = -(a/I) (n x Delta P) = -pt / (q m a).
    const double dw = -pt / (q * m * a);
    EXPECT_GT(std::fabs(dw), 10.0);  // 1/s: a spin worth testing
    EXPECT_NEAR(snap.w[0], dw, 1e-12 * std::fabs(dw));
    EXPECT_NEAR(snap.w[1], dw, 1e-12 * std::fabs(dw));
    // Momentum is kept exactly up to round-off; the contact velocity leaves as
    // (-eps v_n, -beta v_t), which is what eps and beta mean.
    EXPECT_NEAR(snap.vx[0] + snap.vx[1], v, 1e-15);
    EXPECT_NEAR(snap.vy[0] + snap.vy[1], 0.0, 1e-15);
    const double rvx = snap.vx[0] - snap.vx[1], rvy = snap.vy[0] - snap.vy[1];
    const double spin = a * (snap.w[0] + snap.w[1]);
    const double vcx = rvx - spin * tx, vcy = rvy - spin * ty;
    EXPECT_NEAR(vcx * nx + vcy * ny, -c.eps * vn, 1e-12);
    EXPECT_NEAR(vcx * tx + vcy * ty, -beta * vt, 1e-12);
  }
}
