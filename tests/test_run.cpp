#include "fallens/run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "fallens/continuum_model.hpp"
#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "small_pile.hpp"
#include "same_bits.hpp"

using namespace fallens;

namespace {

// About 32 rows of 10 and 9 in a box 10.1 d wide: S0 = h0/L close to 2.8.
Scene small_scene(bool measure_all) {
  Scene s = small_pile_scene(300, 0.01, 0.03);
  MeasurementSpec& m = s.measure;
  m.packing.enabled = m.pressure.enabled = m.top.enabled = m.cracks.enabled = measure_all;
  m.energy.enabled = m.snapshots.enabled = measure_all;
  return s;
}

}  // namespace

TEST(RunScene, AllMeasurementsFillFieldsOfTheRightShape) {
  Scene scene = small_scene(true);
  // A bond cutoff of 0.01 d cuts the dilating pile into blocks (blocks_and_cracks.hpp: cutoffs
  // of 0.01-0.03 d do), so there are cracks to fill: 45 short-lived ones in this run.
  scene.measure.cracks.bond_gap = 0.01;
  const RunResult r = run_scene(scene);
  ASSERT_EQ(r.status, "ok") << r.message;
  EXPECT_EQ(r.particles, 300);
  EXPECT_DOUBLE_EQ(r.end_time, 0.03);
  EXPECT_GT(r.pair_collisions, 1000);
  EXPECT_GT(r.wall_collisions, 100);
  EXPECT_GT(r.piston_collisions, 0);  // during the relaxation
  EXPECT_GT(r.tc_collisions, 0);
  EXPECT_EQ(r.tc_fraction, static_cast<double>(r.tc_collisions) /
                               static_cast<double>(r.pair_collisions + r.wall_collisions + r.piston_collisions));
  EXPECT_LT(r.max_overlap, 1e-6);
  EXPECT_GT(r.wall_seconds, 0.0);
  EXPECT_GT(r.cpu_seconds, 0.0);
  // Settling of the s = 1.01 d lattice heats the pile beyond v0 sqrt(2/3) = 0.049 m/s
  // (paper II B 3: about 0.05 m/s at t = 0).
  EXPECT_GT(r.v_rms_t0, 0.03);
  EXPECT_LT(r.v_rms_t0, 0.1);

  // Packing at the default times the run reaches (0 and 0.02 s; 0.04 s lies beyond t_end).
  EXPECT_EQ(r.packing.times, (std::vector<double>{0.0, 0.02}));
  EXPECT_EQ(r.packing.fraction.rows, 2u);
  EXPECT_EQ(r.packing.fraction.cols, r.packing.heights.size());
  EXPECT_GT(r.packing.heights.size(), 10u);

  // Pressure: the 0.02 s window, 300 series intervals of 1e-4 s.
  const size_t segments = r.pressure.segment_bottoms.size();
  EXPECT_GT(segments, 3u);
  EXPECT_EQ(r.pressure.profile_times, (std::vector<double>{0.02}));
  EXPECT_EQ(r.pressure.left_profile.rows, 1u);
  EXPECT_EQ(r.pressure.right_profile.cols, segments);
  EXPECT_EQ(r.pressure.left_series.rows, segments);
  EXPECT_EQ(r.pressure.right_series.cols, 300u);
  EXPECT_EQ(r.pressure.total_series.size(), 300u);

  EXPECT_EQ(r.top.t.size(), 61u);  // every 5e-4 s from 0 to 0.03 s
  EXPECT_EQ(r.top.h_bottom.size(), 61u);
  EXPECT_EQ(r.energy.t.size(), 31u);
  EXPECT_LT(r.energy_residual, 1e-9);
  EXPECT_EQ(r.energy_residual, r.energy.max_residual);
  ASSERT_EQ(r.snapshots.positions.size(), 2u);
  EXPECT_EQ(r.snapshots.positions[0].rows, 300u);
  EXPECT_EQ(r.snapshots.positions[0].cols, 5u);
  EXPECT_EQ(r.blocks.t.size(), 30u);  // from the second analysis on, one per ms
  EXPECT_EQ(r.blocks.product.size(), 30u);
  ASSERT_FALSE(r.cracks.empty());
  // The fit of the compact pile ends where the first lasting crack opened, lasting meaning
  // 0.4 sqrt(d/g) (kLastingCrack in run.cpp), else at the end of the run.
  double t_fit_end = r.end_time;
  int lasting = 0;
  for (const Crack& c : r.cracks) {
    SCOPED_TRACE(c.t_open);
    ASSERT_FALSE(c.t.empty());
    EXPECT_EQ(c.t.size(), c.width.size());
    EXPECT_EQ(c.t.front(), c.t_open);  // its width is followed from the analysis that saw it
    EXPECT_GT(c.t_open, 0.0);           // the lattice at t = 0 is one block
    EXPECT_LE(c.t.back(), r.end_time);
    if (c.t_close >= 0.0) {
      EXPECT_GT(c.t_close, c.t.back());  // closed at the next analysis
    }
    for (const double w : c.width) EXPECT_GT(w, 0.0);
    EXPECT_GT(c.relative_height, 0.0);
    EXPECT_LT(c.relative_height, 1.0);
    EXPECT_EQ(c.relative_height, c.height / r.fall.h0);  // the same h0 as S0's: the lattice's
    EXPECT_GT(c.mass_below, 0.0);
    EXPECT_LT(c.mass_below, 1.0);
    EXPECT_EQ(c.predicted_stable, c.mass_below < 0.5);  // the continuum criterion h_d < h0/2
    const double lasted = (c.t_close >= 0.0 ? c.t_close : r.end_time) - c.t_open;
    EXPECT_EQ(c.lasting, lasted >= 0.4 * std::sqrt(scene.particles.diameter / scene.gravity));  // 5 ms
    if (c.lasting) t_fit_end = std::min(t_fit_end, c.t_open);
    lasting += c.lasting;
  }
  EXPECT_EQ(lasting, 1);
  EXPECT_EQ(r.fall.t_fit_end, t_fit_end);  // here 8 ms: one crack lasts 5 ms

  // The fit uses the samples up to the first lasting crack (every 5e-4 s from 0).
  EXPECT_EQ(r.fall.points, static_cast<int>(std::count_if(r.top.t.begin(), r.top.t.end(),
                                                          [&](double t) { return t <= t_fit_end; })));
  EXPECT_GT(r.fall.points, 3);
  EXPECT_EQ(r.fall.h0, initial_pile_height(small_scene(true)));  // the lattice's height, not the flyers'
  EXPECT_NEAR(r.fall.S0, r.fall.h0 / (10.1 * 1.5e-3), 1e-12);
  ASSERT_GT(r.fall.gamma, 0.0);
  EXPECT_EQ(r.fall.K_mu_w, -std::log(r.fall.gamma) / r.fall.S0);  // Eq. 7
}

TEST(RunScene, NothingAskedNothingMeasured) {
  const RunResult r = run_scene(small_scene(false));
  ASSERT_EQ(r.status, "ok") << r.message;
  EXPECT_TRUE(r.packing.times.empty());
  EXPECT_TRUE(r.packing.fraction.empty());
  EXPECT_TRUE(r.pressure.segment_bottoms.empty());
  EXPECT_TRUE(r.pressure.total_series.empty());
  EXPECT_TRUE(r.top.t.empty());
  EXPECT_TRUE(r.cracks.empty());
  EXPECT_TRUE(r.blocks.t.empty());
  EXPECT_TRUE(r.energy.t.empty());
  EXPECT_TRUE(r.snapshots.positions.empty());
  EXPECT_EQ(r.fall.points, 0);
  // Not measured is NaN, not 0: a 0 entered ensemble means as a measured Gamma.
  EXPECT_TRUE(std::isnan(r.fall.gamma));
  EXPECT_TRUE(std::isnan(r.fall.K_mu_w));
  EXPECT_TRUE(std::isnan(r.fall.S0));
  EXPECT_TRUE(std::isnan(r.energy_residual));
  EXPECT_GT(r.v_rms_t0, 0.03);  // always measured
  EXPECT_GT(r.pair_collisions, 1000);
}

// Eq. 7 fits a fall: a pile kept on its piston has none (found by review: a settling pile's fit
// read Gamma 0.02 and K mu_w 4.2).
TEST(RunScene, APileKeptOnItsPistonHasNoFallFit) {
  Scene scene = small_scene(false);
  scene.measure.top.enabled = true;
  scene.protocol.remove_piston = false;
  const RunResult r = run_scene(scene);
  ASSERT_EQ(r.status, "ok") << r.message;
  EXPECT_FALSE(r.top.t.empty());  // the top is still measured
  EXPECT_EQ(r.fall.points, 0);
  EXPECT_TRUE(std::isnan(r.fall.gamma));
  EXPECT_TRUE(std::isnan(r.fall.K_mu_w));
  EXPECT_TRUE(std::isnan(r.fall.gamma_half));
  EXPECT_EQ(r.fall.h0, initial_pile_height(scene));  // the geometry is still there
  EXPECT_EQ(r.fall.S0, initial_aspect_ratio(scene));
}

TEST(RunScene, ProgressReportsChangeNothing) {
  const Scene scene = small_scene(true);
  const RunResult plain = run_scene(scene);
  std::vector<RunProgress> reports;
  RunOptions options;
  options.progress = [&](const RunProgress& p) { reports.push_back(p); };
  const RunResult watched = run_scene(scene, options);
  ASSERT_EQ(reports.size(), 100u);
  EXPECT_DOUBLE_EQ(reports.front().t_start, -0.01);
  EXPECT_EQ(reports.back().time, 0.03);
  for (size_t k = 1; k < reports.size(); ++k) {
    EXPECT_GT(reports[k].time, reports[k - 1].time);
    EXPECT_GE(reports[k].collisions, reports[k - 1].collisions);
  }
  EXPECT_EQ(reports.back().collisions, watched.pair_collisions + watched.wall_collisions + watched.piston_collisions);
  EXPECT_EQ(plain.pair_collisions, watched.pair_collisions);
  EXPECT_EQ(plain.wall_collisions, watched.wall_collisions);
  EXPECT_EQ(plain.shell_crossings, watched.shell_crossings);
  EXPECT_EQ(plain.stale_events, watched.stale_events);
  EXPECT_TRUE(same_bits(plain.v_rms_t0, watched.v_rms_t0));
  EXPECT_TRUE(same_bits(plain.top.h_top, watched.top.h_top));
  EXPECT_TRUE(same_bits(plain.energy.dissipated, watched.energy.dissipated));
  EXPECT_TRUE(same_bits(plain.pressure.total_series, watched.pressure.total_series));
  EXPECT_TRUE(same_bits(plain.packing.fraction.data, watched.packing.fraction.data));
  EXPECT_TRUE(same_bits(plain.snapshots.positions.back().data, watched.snapshots.positions.back().data));
  EXPECT_TRUE(same_bits(plain.fall.gamma, watched.fall.gamma));
}

// Ctrl-C on `fallens run`: the run ends at the engine's next stop check after the request (the
// end of its watchdog block), with status "interrupted", and what was measured up to then is the
// plain run's data up to then.
TEST(RunScene, StopRequestEndsTheRunAndKeepsWhatWasMeasured) {
  const Scene scene = small_scene(true);
  const RunResult plain = run_scene(scene);
  int steps = 0;
  double asked_at = 0.0;
  bool stop = false;
  RunOptions options;
  options.progress = [&](const RunProgress& p) {
    if (++steps == 60) {
      stop = true;
      asked_at = p.time;
    }
  };
  options.stop_requested = [&] { return stop; };
  const RunResult stopped = run_scene(scene, options);
  EXPECT_GE(steps, 60);
  EXPECT_LT(steps, 100);
  EXPECT_DOUBLE_EQ(asked_at, -0.01 + 0.04 * 60 / 100);  // step 60 of 100 over [-0.01, 0.03]
  EXPECT_EQ(stopped.status, "interrupted");
  EXPECT_GE(stopped.end_time, asked_at);
  EXPECT_LT(stopped.end_time, scene.protocol.t_end);
  EXPECT_EQ(stopped.message, "stopped on request at t = " + std::to_string(stopped.end_time) + " s");
  const int64_t events = stopped.pair_collisions + stopped.wall_collisions +
                         stopped.piston_collisions + stopped.stale_events + stopped.shell_crossings;
  EXPECT_EQ(events % 10000, 9999);  // at the end of a watchdog block (10^4 events at this N)
  EXPECT_LT(stopped.pair_collisions, plain.pair_collisions);
  ASSERT_FALSE(stopped.top.h_top.empty());
  ASSERT_LT(stopped.top.h_top.size(), plain.top.h_top.size());
  for (size_t k = 0; k < stopped.top.h_top.size(); ++k)
    EXPECT_TRUE(same_bits(stopped.top.h_top[k], plain.top.h_top[k])) << "sample " << k;
}

// A long step (here the first 1% of a 10 s run on the piston, ~10^5 events) still stops at
// once: the engine asks between events, once per watchdog block of max(10^4, 10 N) events.
TEST(RunScene, StopRequestEndsALongStepBetweenEvents) {
  Scene scene = small_scene(false);
  scene.protocol.t_end = 10.0;
  scene.protocol.remove_piston = false;
  int asked = 0;
  RunOptions options;
  options.stop_requested = [&] { return ++asked == 3; };
  const RunResult stopped = run_scene(scene, options);
  EXPECT_EQ(asked, 3);  // the third block, inside the first step
  EXPECT_EQ(stopped.status, "interrupted");
  EXPECT_LT(stopped.end_time, -0.01 + 10.01 / 100);
  EXPECT_EQ(stopped.pair_collisions + stopped.wall_collisions + stopped.piston_collisions +
                stopped.stale_events + stopped.shell_crossings,
            3 * 10000 - 1);  // every event popped but the 30000th, where it stopped
  EXPECT_EQ(stopped.message, "stopped on request at t = " + std::to_string(stopped.end_time) + " s");
}

// Gamma is fitted to the centre of mass, which only the walls act on (pair impulses cancel, the
// piston is gone after t = 0, flight is exact):
//   h_cm(t) = h_cm(0) + v_cm(0) t - g t^2/2 + sum_k J_y,k (t - t_k) / M   over wall hits 0 < t_k <= t.
// The same run with a collision observer rebuilds h_cm(t) from the wall impulses alone; fitted the
// same way, it must give run_scene's Gamma up to round-off (an identity, not a tolerance on physics).
TEST(RunScene, FrictionalWallsHoldThePileBack) {
  Scene scene = small_scene(false);
  scene.measure.top.enabled = true;
  const RunResult r = run_scene(scene);  // mu_w = 1 (paper II B 1)
  ASSERT_EQ(r.status, "ok") << r.message;
  EXPECT_EQ(r.fall.points, 61);   // no crack measured: the whole run is fitted
  ASSERT_EQ(r.top.t.size(), 61u);

  struct WallImpulses : Observer {
    double mu_w;
    std::vector<double> t, jy;
    int64_t beyond_coulomb = 0;
    explicit WallImpulses(double mu) : mu_w(mu) {}
    bool wants_collisions() const override { return true; }
    void on_collision(const CollisionRecord& c) override {
      if (c.time <= 0.0 || c.j >= 0) return;
      t.push_back(c.time);
      jy.push_back(c.py);
      // Coulomb at the wall: the tangential (vertical) impulse is at most mu_w times the normal one.
      beyond_coulomb += std::fabs(c.py) > mu_w * std::fabs(c.px) * (1.0 + 1e-12);
    }
  } walls(scene.left_wall.base().mu);
  Engine engine(scene, build_initial_state(scene));
  engine.add_observer(walls);
  ASSERT_TRUE(engine.run_until(0.0).ok());
  const Snapshot s0 = engine.snapshot();
  ASSERT_TRUE(engine.run().ok());
  const double n = static_cast<double>(s0.y.size()), total_mass = n * scene.mass();
  double y0 = 0.0, v0 = 0.0;
  for (size_t i = 0; i < s0.y.size(); ++i) {
    y0 += s0.y[i] / n;
    v0 += s0.vy[i] / n;
  }
  std::vector<double> h_cm;
  double lift = 0.0;
  for (const double t : r.top.t) {
    double up = 0.0;
    for (size_t k = 0; k < walls.t.size() && walls.t[k] <= t; ++k) up += walls.jy[k] * (t - walls.t[k]);
    h_cm.push_back(y0 + v0 * t - 0.5 * scene.gravity * t * t + up / total_mass);
    lift = up;
  }
  EXPECT_EQ(walls.beyond_coulomb, 0);
  EXPECT_GT(walls.t.size(), 100u);
  EXPECT_GT(lift, 0.0);  // friction holds the pile up
  // Fitted as run_scene does: with the measured v_cm(0), h_cm(t) - v_cm(0) t = c - Gamma g t^2/2.
  const FallFit ref = fit_fall(r.top.t, h_cm, scene.gravity, r.fall.S0, r.fall.t_fit_end, v0);
  EXPECT_NEAR(r.top.v_cm.front(), v0, 1e-15);
  EXPECT_NEAR(r.fall.gamma, ref.gamma, 1e-12);  // measured 6e-15 apart
  EXPECT_LT(r.fall.gamma, 1.0);
  EXPECT_GT(r.fall.gamma, 0.0);
  EXPECT_EQ(r.fall.K_mu_w, -std::log(r.fall.gamma) / r.fall.S0);
  // The fit window's share: the same fit over the first half of the window, and the misfit.
  const FallFit half = fit_fall(r.top.t, h_cm, scene.gravity, r.fall.S0, 0.5 * r.fall.t_fit_end, v0);
  EXPECT_NEAR(r.fall.gamma_half, half.gamma, 1e-12);
  EXPECT_NE(r.fall.gamma_half, r.fall.gamma);
  EXPECT_NEAR(r.fall.rms_residual, ref.rms_residual, 1e-15);
  EXPECT_GT(r.fall.rms_residual, 0.0);
  // The rebuilt centre of mass is the measured one.
  for (size_t k = 0; k < h_cm.size(); ++k) EXPECT_NEAR(r.top.h_cm[k], h_cm[k], 1e-15) << "t = " << r.top.t[k];
}

TEST(RunScene, FrictionlessWallsLetThePileFallAtG) {
  Scene scene = small_scene(false);
  scene.measure.top.enabled = true;
  scene.left_wall = WallFrictionMap({0.98, 0.0, 0.2});
  scene.right_wall = WallFrictionMap({0.98, 0.0, 0.2});
  const RunResult r = run_scene(scene);
  ASSERT_EQ(r.status, "ok") << r.message;
  EXPECT_GT(r.fall.gamma, 0.95);
  // Frictionless walls give only horizontal impulses and pair impulses cancel: the centre of
  // mass follows a parabola exactly, up to round-off, whatever the window.
  EXPECT_NEAR(r.fall.gamma, 1.0, 1e-9);
  EXPECT_NEAR(r.fall.gamma_half, 1.0, 1e-9);
  EXPECT_LT(r.fall.rms_residual, 1e-12 * scene.particles.diameter);
}

TEST(RunScene, WatchdogStopIsAStatusWithPartialResults) {
  Scene scene = small_scene(true);
  scene.stability.max_events = 5000;  // stops within the relaxation
  const RunResult r = run_scene(scene);
  EXPECT_EQ(r.status, "event_limit");
  EXPECT_EQ(r.message, "reached max_events = 5000");
  EXPECT_LT(r.end_time, 0.0);
  EXPECT_EQ(r.pair_collisions + r.wall_collisions + r.piston_collisions, 5000);
  EXPECT_TRUE(std::isnan(r.v_rms_t0));  // t = 0 never reached
  EXPECT_TRUE(r.top.t.empty());
  // Asked for but never measured: as if not asked for, so no group is written for them.
  EXPECT_TRUE(r.pressure.total_series.empty());
  EXPECT_TRUE(r.pressure.segment_bottoms.empty());
  EXPECT_TRUE(r.energy.t.empty());
  EXPECT_TRUE(std::isnan(r.energy_residual));  // no sample, no balance (it read 0, a perfect one)
}

TEST(RunScene, InvalidMeasurementIsAnExceptionStatus) {
  Scene scene = small_scene(true);
  scene.measure.top.dt = 0.0;  // no sampling grid
  RunResult r;
  ASSERT_NO_THROW(r = run_scene(scene));
  EXPECT_EQ(r.status, "exception");
  EXPECT_NE(r.message.find("interval must be positive"), std::string::npos) << r.message;
  EXPECT_EQ(r.particles, 300);
  EXPECT_EQ(r.pair_collisions, 0);
}
