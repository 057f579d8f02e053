#include "fallens/observers/snapshot_recorder.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/observers/pile_top.hpp"
#include "small_pile.hpp"
#include "same_bits.hpp"

using namespace fallens;

TEST(SnapshotRecorder, RecordsEveryParticleAtTheChosenTimes) {
  const Scene scene = small_pile_scene(150, 0.005, 0.01);
  Engine engine(scene, build_initial_state(scene));
  SnapshotSpec spec;
  spec.enabled = true;
  spec.times = {0.01, 0.0, 0.5};  // unsorted; 0.5 s lies beyond t_end and is never reached
  SnapshotRecorder obs(spec);
  engine.add_observer(obs);
  ASSERT_TRUE(engine.run().ok());
  const Snapshots& r = obs.result();
  ASSERT_EQ(r.times, (std::vector<double>{0.0, 0.01}));
  ASSERT_EQ(r.positions.size(), 2u);
  const Snapshot now = engine.snapshot();  // the state at t_end = 0.01 s
  const Table& last = r.positions[1];
  ASSERT_EQ(last.rows, 150u);
  ASSERT_EQ(last.cols, 5u);
  for (size_t i = 0; i < last.rows; ++i) {
    EXPECT_EQ(last.at(i, 0), now.x[i]);
    EXPECT_EQ(last.at(i, 1), now.y[i]);
    EXPECT_EQ(last.at(i, 2), now.vx[i]);
    EXPECT_EQ(last.at(i, 3), now.vy[i]);
    EXPECT_EQ(last.at(i, 4), now.w[i]);
  }
  // At t = 0 the pile still rests on the piston: every disk above y = 0.
  ASSERT_EQ(r.positions[0].rows, 150u);
  ASSERT_EQ(r.positions[0].cols, 5u);
  for (size_t i = 0; i < r.positions[0].rows; ++i)
    EXPECT_GE(r.positions[0].at(i, 1) - scene.radius(), -1e-6 * scene.particles.diameter);
}

// Observers only watch: sample times split the run into segments (run_until stops at each), and
// a collision observer switches the engine to its observed path, yet the run is the same one bit
// for bit, and so is every counter.
TEST(SnapshotRecorder, WatchedRunIsThePlainRunBitForBit) {
  const Scene scene = small_pile_scene(300, 0.01, 0.03);
  const ParticleArrays initial = build_initial_state(scene);

  Engine plain(scene, initial);
  ASSERT_TRUE(plain.run().ok());

  Engine watched(scene, initial);
  SnapshotSpec snaps;
  snaps.enabled = true;
  snaps.times = {-0.005, 0.0, 0.0101, 0.02, 0.0299};  // within the relaxation too
  SnapshotRecorder recorder(snaps);
  TopSpec top;
  top.enabled = true;
  top.dt = 7e-4;  // off the snapshot times: more segments
  PileTop pile_top(top, CrackSpec{}, scene.protocol.t_end);
  struct Count : Observer {
    int64_t n = 0;
    bool wants_collisions() const override { return true; }
    void on_collision(const CollisionRecord&) override { ++n; }
  } count;
  watched.add_observer(recorder);
  watched.add_observer(pile_top);
  watched.add_observer(count);
  ASSERT_TRUE(watched.run().ok());
  ASSERT_EQ(recorder.result().times.size(), 5u);
  ASSERT_EQ(pile_top.result().t.size(), 43u);  // 0, 0.7 ms, ..., 29.4 ms

  EXPECT_EQ(plain.time(), watched.time());
  const Snapshot a = plain.snapshot(), b = watched.snapshot();
  ASSERT_EQ(a.x.size(), 300u);
  expect_same_state(a, b);
  const EngineCounters& p = plain.counters();
  const EngineCounters& q = watched.counters();
  expect_same_counters(p, q);
  EXPECT_EQ(count.n, q.collisions());
  EXPECT_GT(p.collisions(), 10000);  // a run long enough to part at the first difference
}
