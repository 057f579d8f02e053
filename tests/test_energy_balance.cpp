#include "fallens/observers/energy_balance.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "small_pile.hpp"

using namespace fallens;

namespace {

Scene small_pile() { return small_pile_scene(200, 0.005, 0.02); }

EnergyResult measure(const Scene& scene) {
  Engine engine(scene, build_initial_state(scene));
  EnergySpec spec;
  spec.enabled = true;
  spec.dt = 1e-3;
  EnergyBalance obs(spec, scene.protocol.t_end, engine.counters());
  engine.add_observer(obs);
  EXPECT_TRUE(engine.run().ok());
  return obs.result();
}

}  // namespace

TEST(EnergyBalance, ElasticSmoothRunConservesEnergy) {
  Scene scene = small_pile();
  scene.pair = kElasticSmooth;
  scene.left_wall = WallFrictionMap(kElasticSmooth);
  scene.right_wall = WallFrictionMap(kElasticSmooth);
  const EnergyResult r = measure(scene);
  ASSERT_EQ(r.t.size(), 21u);
  EXPECT_EQ(r.t.front(), 0.0);
  EXPECT_LT(r.max_residual, 1e-9);
  // Nothing is booked as dissipated here (the engine books only lossy collisions), so the balance
  // above is the energy itself: E(t) = E(0) from the kinetic, rotational and potential parts.
  const double e0 = r.kinetic.front() + r.rotational.front() + r.potential.front();
  for (size_t k = 0; k < r.t.size(); ++k)
    EXPECT_LT(std::abs(r.kinetic[k] + r.rotational[k] + r.potential[k] - e0) / e0, 1e-9) << "t = " << r.t[k];
  for (const double w : r.rotational) EXPECT_EQ(w, 0.0);
  // The pile falls freely: potential energy turns into kinetic.
  EXPECT_LT(r.potential.back(), r.potential.front());
  EXPECT_GT(r.kinetic.back(), r.kinetic.front());
}

TEST(EnergyBalance, DissipativeRunClosesTheBalance) {
  const EnergyResult r = measure(small_pile());  // the paper's coefficients
  ASSERT_EQ(r.t.size(), 21u);
  EXPECT_GT(r.dissipated.back(), 0.0);
  for (size_t k = 1; k < r.dissipated.size(); ++k) EXPECT_GE(r.dissipated[k], r.dissipated[k - 1]);
  EXPECT_GT(r.rotational.back(), 0.0);  // rough walls and pairs spin the particles up
  EXPECT_LT(r.max_residual, 1e-9);
  // Over a hundred inelastic collisions in every millisecond: the energy itself (not the booked
  // loss) falls from each sample to the next.
  for (size_t k = 1; k < r.t.size(); ++k)
    EXPECT_LT(r.kinetic[k] + r.rotational[k] + r.potential[k],
              r.kinetic[k - 1] + r.rotational[k - 1] + r.potential[k - 1])
        << "t = " << r.t[k];
}

// Collision by collision in a rough dissipative pile (the paper's coefficients): no collision
// creates energy, and each one that is not made elastic by the TC model loses at least its
// normal part. For spheres the loss splits into a normal and a tangential part (the inverse
// mass matrix is diagonal in n, t): (1 - eps^2)/2 m_12 v_n^2 + (1 - beta^2)/2 q/(1+q) m_12 v_t^2,
// the second >= 0 for -1 <= beta <= 1. The normal impulse p_n = -m_12 (1 + eps) v_n gives the
// first from the record alone: (1 - eps)/(1 + eps) p_n^2 / (2 m_12).
TEST(EnergyBalance, NoCollisionCreatesEnergy) {
  const Scene scene = small_pile();
  ASSERT_TRUE(scene.pair.rough() && scene.left_wall.any_rough());
  ASSERT_TRUE(scene.left_wall.uniform() && scene.right_wall.uniform() && scene.protocol.remove_piston);
  struct Losses : Observer {
    double m, eps_pair, eps_wall, tol;
    int64_t records = 0, lossy = 0, created = 0, below_normal = 0;
    double lost = 0.0, worst = 0.0;  // summed over t > 0; the most negative loss seen
    explicit Losses(const Scene& s)
        : m(s.mass()), eps_pair(s.pair.eps), eps_wall(s.left_wall.base().eps),
          tol(1e-12 * s.mass() * 1.0 * 1.0) {}  // 1e-12 of the energy of a particle at 1 m/s
    bool wants_collisions() const override { return true; }
    void on_collision(const CollisionRecord& r) override {
      ++records;
      worst = std::min(worst, r.energy_lost);
      created += r.energy_lost < -tol;
      if (r.time > 0.0) lost += r.energy_lost;
      if (r.time <= 0.0 || r.tc_elastic) return;  // relaxation and TC: elastic and smooth
      ASSERT_NE(r.j, static_cast<int32_t>(Partner::kPiston));  // removed at t = 0
      ++lossy;
      const double m12 = r.j >= 0 ? 0.5 * m : m, eps = r.j >= 0 ? eps_pair : eps_wall;
      const double pn = r.px * r.nx + r.py * r.ny;
      below_normal += r.energy_lost < (1.0 - eps) / (1.0 + eps) * pn * pn / (2.0 * m12) - tol;
    }
  } losses(scene);
  Engine engine(scene, build_initial_state(scene));
  engine.add_observer(losses);
  ASSERT_TRUE(engine.run_until(0.0).ok());
  const double e0 = energies(engine.snapshot(), engine.context()).total();
  const StopReason stop = engine.run();
  EXPECT_TRUE(stop.ok()) << stop.message;  // the records are checked however far it got
  const double e1 = energies(engine.snapshot(), engine.context()).total();
  EXPECT_GT(losses.lossy, 2000);
  EXPECT_EQ(losses.created, 0) << "of " << losses.records << "; worst " << losses.worst << " J";
  EXPECT_GE(losses.worst, -losses.tol);
  EXPECT_EQ(losses.below_normal, 0) << "of " << losses.lossy;
  // The records account for the energy the pile actually lost after t = 0.
  EXPECT_LT(e1, e0);
  EXPECT_NEAR((e0 - e1) / losses.lost, 1.0, 1e-9);
}

// E_diss counts from the first sample: the engine's counter then may already hold losses (here
// 2 J), which must not enter the balance. Two synthetic samples of one particle, m = 1 kg.
TEST(EnergyBalance, DissipationCountsFromTheFirstSample) {
  EngineCounters counters;
  counters.energy_dissipated = 2.0;
  EnergySpec spec;
  spec.enabled = true;
  spec.dt = 0.5;
  EnergyBalance obs(spec, 1.0, counters);
  ASSERT_EQ(obs.sample_times(), (std::vector<double>{0.0, 0.5, 1.0}));
  const SnapshotContext ctx{0.5, 1.0, 0.4, 10.0, 2.0, false};  // a, m, I, g, L
  Snapshot s;
  s.time = 0.0;
  s.x = {1.0}; s.y = {0.1}; s.vx = {3.0}; s.vy = {0.0}; s.w = {1.0};
  obs.on_sample(s, ctx);  // E = 4.5 + 0.2 + 1 = 5.7 J
  counters.energy_dissipated = 2.5;
  s.time = 0.5;
  s.vx = {2.0};
  obs.on_sample(s, ctx);  // E = 2 + 0.2 + 1 = 3.2 J: 2.5 J lost, 0.5 J of them booked
  const EnergyResult& r = obs.result();
  ASSERT_EQ(r.t, (std::vector<double>{0.0, 0.5}));
  EXPECT_EQ(r.dissipated, (std::vector<double>{0.0, 0.5}));
  EXPECT_DOUBLE_EQ(r.kinetic[0], 4.5);
  EXPECT_DOUBLE_EQ(r.rotational[0], 0.2);
  EXPECT_DOUBLE_EQ(r.potential[0], 1.0);
  EXPECT_DOUBLE_EQ(r.max_residual, (5.7 - 3.2 - 0.5) / 5.7);
}
