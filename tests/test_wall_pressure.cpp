#include "fallens/observers/wall_pressure.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "small_pile.hpp"

using namespace fallens;

namespace {

// A wall hit handing the wall the normal momentum `normal` >= 0. The record holds the impulse on
// the particle, along the wall normal n (from the contact to the centre, into the box): the left
// wall (n = +x) pushes the particle to the right, px = +normal; the right wall (n = -x) to the
// left, px = -normal.
CollisionRecord wall_hit(Partner wall, double t, double y, double normal) {
  const double nx = wall == Partner::kLeftWall ? 1.0 : -1.0;
  const double cx = wall == Partner::kLeftWall ? 0.0 : 0.03;
  return CollisionRecord{t, 0, static_cast<int32_t>(wall), nx * normal, 0.01, nx, 0.0, cx, y, 0.0, false};
}

double sum(const Table& t) {
  double s = 0.0;
  for (const double v : t.data) s += v;
  return s;
}

}  // namespace

TEST(WallSegments, CoverTheFallAndTheInitialPile) {
  const Scene scene;  // the paper's pile: 1562 particles, L = 20.2 d, t_end = 0.1 s
  const WallSegments w = wall_segments(scene, 6.0);
  const double d = scene.particles.diameter, s = scene.protocol.lattice_spacing * d;
  EXPECT_NEAR(w.height, 6.0 * s * std::sqrt(3.0) / 2.0, 1e-15);
  const double t = scene.protocol.t_end;
  EXPECT_LE(w.bottom, -(0.5 * scene.gravity * t * t + scene.protocol.v0 * t) - d);
  EXPECT_GT(w.bottom, -(0.5 * scene.gravity * t * t + scene.protocol.v0 * t) - d - w.height);
  EXPECT_NEAR(w.bottom / w.height, std::round(w.bottom / w.height), 1e-9);  // anchored at y = 0
  const ParticleArrays p = build_initial_state(scene);
  double top = 0.0;
  for (const double y : p.y) top = std::max(top, y + scene.radius());
  const double frame_top = w.bottom + static_cast<double>(w.count) * w.height;
  EXPECT_GE(frame_top, top + d);
  EXPECT_LT(frame_top, top + d + w.height);
}

TEST(WallSegments, StopADiameterBelowAPistonThatStays) {
  Scene scene;
  scene.protocol.remove_piston = false;  // the pile cannot fall below the piston top
  scene.protocol.t_end = 2.0;            // a free fall would span 13,000 d
  const WallSegments w = wall_segments(scene, 6.0);
  const double d = scene.particles.diameter;
  EXPECT_LE(w.bottom, -d);
  EXPECT_GT(w.bottom, -d - w.height);
  const double frame_top = w.bottom + static_cast<double>(w.count) * w.height;
  EXPECT_LT(frame_top, initial_pile_height(scene) + 2.0 * d + w.height);
}

TEST(WallPressure, KnownImpulseGivesItsPressureInItsSegmentAndWindowOnly) {
  PressureSpec spec;
  spec.profile_times = {0.02, 0.04};
  spec.window = 0.01;
  spec.series_dt = 1e-4;
  const WallSegments seg{-0.05, 0.01, 12};
  WallPressure obs(spec, seg, 0.05);
  const double impulse = 3e-4;                       // kg m/s
  obs.on_collision(wall_hit(Partner::kLeftWall, 0.01505, 0.0037, impulse));  // segment 5, window 1
  const PressureResult r = obs.result(0.05);
  ASSERT_EQ(r.profile_times, spec.profile_times);
  ASSERT_EQ(r.segment_bottoms.size(), 12u);
  EXPECT_NEAR(r.segment_bottoms[5], 0.0, 1e-15);
  ASSERT_EQ(r.left_profile.rows, 2u);
  ASSERT_EQ(r.left_profile.cols, 12u);
  EXPECT_DOUBLE_EQ(r.left_profile.at(0, 5), impulse / (0.01 * 0.01));
  EXPECT_DOUBLE_EQ(sum(r.left_profile), impulse / (0.01 * 0.01));  // nothing anywhere else
  EXPECT_EQ(sum(r.right_profile), 0.0);
  ASSERT_EQ(r.left_series.rows, 12u);
  ASSERT_EQ(r.left_series.cols, 500u);
  EXPECT_DOUBLE_EQ(r.left_series.at(5, 150), impulse / (1e-4 * 0.01));
  EXPECT_DOUBLE_EQ(sum(r.left_series), impulse / (1e-4 * 0.01));
  EXPECT_EQ(sum(r.right_series), 0.0);
  ASSERT_EQ(r.total_series.size(), 500u);
  EXPECT_DOUBLE_EQ(r.total_series[150], impulse / 1e-4);  // N: both walls, all heights
}

TEST(WallPressure, WindowsAreHalfOpenAndWallsSeparate) {
  PressureSpec spec;
  spec.profile_times = {0.0, 0.02, 0.04};  // windows (-0.01, 0], (0.01, 0.02], (0.03, 0.04]
  const WallSegments seg{0.0, 0.01, 3};
  WallPressure obs(spec, seg, 0.05);
  obs.on_collision(wall_hit(Partner::kRightWall, 0.02, 0.025, 1e-4));   // closes window 1
  obs.on_collision(wall_hit(Partner::kRightWall, 0.0299, 0.025, 2e-4)); // between windows
  obs.on_collision(wall_hit(Partner::kLeftWall, -0.005, 0.005, 4e-4));  // relaxation: window 0
  // At a window's open lower end (0.02 - 0.01 is 0.01 exactly in doubles): in no window.
  obs.on_collision(wall_hit(Partner::kRightWall, 0.01, 0.025, 8e-4));
  CollisionRecord pair = wall_hit(Partner::kLeftWall, 0.015, 0.005, 1.0);
  pair.j = 7;  // another particle: not a wall
  obs.on_collision(pair);
  CollisionRecord piston = pair;
  piston.j = static_cast<int32_t>(Partner::kPiston);
  obs.on_collision(piston);
  const PressureResult r = obs.result(0.05);
  const double area = spec.window * seg.height;
  EXPECT_DOUBLE_EQ(r.right_profile.at(1, 2), 1e-4 / area);
  EXPECT_DOUBLE_EQ(sum(r.right_profile), 1e-4 / area);
  EXPECT_DOUBLE_EQ(r.left_profile.at(0, 0), 4e-4 / area);
  EXPECT_DOUBLE_EQ(sum(r.left_profile), 4e-4 / area);
  // The series starts at t = 0: the relaxation hit is only in the profile.
  EXPECT_EQ(sum(r.left_series), 0.0);
  double total = 0.0;
  for (const double f : r.total_series) total += f * spec.series_dt;
  EXPECT_NEAR(total, 1.1e-3, 1e-18);
}

TEST(WallPressure, SeriesLengthIsDurationOverDtAndOutOfFrameHitsOnlyInTheTotal) {
  PressureSpec spec;
  const WallSegments seg{0.0, 0.01, 2};
  WallPressure obs(spec, seg, 0.1);
  obs.on_collision(wall_hit(Partner::kLeftWall, 0.1, -0.5, 2e-4));  // at t_end, below the frame
  const PressureResult full = obs.result(0.1);
  ASSERT_EQ(full.total_series.size(), 1000u);
  ASSERT_EQ(full.left_series.cols, 1000u);
  EXPECT_DOUBLE_EQ(full.total_series.back(), 2e-4 / spec.series_dt);
  EXPECT_EQ(sum(full.left_series), 0.0);
  // A run stopped early keeps the completed intervals and windows only.
  const PressureResult partial = obs.result(0.03);
  EXPECT_EQ(partial.total_series.size(), 300u);
  EXPECT_EQ(partial.left_series.cols, 300u);
  EXPECT_EQ(partial.profile_times, (std::vector<double>{0.02}));
  EXPECT_EQ(partial.left_profile.rows, 1u);
  // A run stopped before any interval or window closed (in the relaxation, or within the first
  // series_dt) measured nothing: an empty result, written as no pressure group at all, not a
  // frame of segments with empty series (which plot_run.py drew as an empty figure).
  obs.on_collision(wall_hit(Partner::kLeftWall, -0.01, 0.005, 2e-4));
  for (const double t_reached : {-0.01, 0.0, 0.5 * spec.series_dt}) {
    const PressureResult none = obs.result(t_reached);
    EXPECT_TRUE(none.segment_bottoms.empty()) << t_reached;
    EXPECT_TRUE(none.total_series.empty() && none.profile_times.empty()) << t_reached;
    EXPECT_TRUE(none.left_profile.empty() && none.left_series.empty()) << t_reached;
  }
  EXPECT_EQ(obs.result(spec.series_dt).total_series.size(), 1u);
}

// A real run: the pressure series is the normal momentum the walls received, sample by sample.
// A second collision observer sums |px| over the wall records itself; the series cover
// [0, t_end] (a hit at exactly t_end goes into the last interval). total_series is a force
// (momentum / series_dt), the per-wall series a force per unit wall length (/ segment height).
TEST(WallPressure, SeriesOfARealRunHoldTheWallImpulses) {
  const Scene scene = small_pile_scene(300, 0.01, 0.03);
  PressureSpec spec;
  spec.enabled = true;
  spec.window = 0.01;
  spec.profile_times = {0.0, 0.02, 0.03};  // the first window lies in the relaxation
  const WallSegments segments = wall_segments(scene, spec.segment_layers);
  WallPressure pressure(spec, segments, scene.protocol.t_end);
  struct Sums : Observer {
    const PressureSpec& spec;
    double t_end, frame_lo, frame_hi;
    double left = 0.0, right = 0.0, total = 0.0;  // kg m/s over [0, t_end]
    std::vector<double> left_window, right_window;  // per profile time
    int64_t hits = 0, wrong_sign = 0, out_of_frame = 0;
    Sums(const PressureSpec& s, double te, const WallSegments& w)
        : spec(s), t_end(te), frame_lo(w.bottom), frame_hi(w.bottom + static_cast<double>(w.count) * w.height),
          left_window(s.profile_times.size(), 0.0), right_window(s.profile_times.size(), 0.0) {}
    bool wants_collisions() const override { return true; }
    void on_collision(const CollisionRecord& r) override {
      const bool is_left = r.j == static_cast<int32_t>(Partner::kLeftWall);
      if (!is_left && r.j != static_cast<int32_t>(Partner::kRightWall)) return;
      ++hits;
      wrong_sign += is_left ? !(r.px > 0.0) : !(r.px < 0.0);
      out_of_frame += !(r.contact_y >= frame_lo && r.contact_y < frame_hi);
      const double p = std::abs(r.px);
      for (size_t k = 0; k < spec.profile_times.size(); ++k)
        if (r.time > spec.profile_times[k] - spec.window && r.time <= spec.profile_times[k])
          (is_left ? left_window : right_window)[k] += p;
      if (r.time < 0.0 || r.time > t_end) return;
      total += p;
      (is_left ? left : right) += p;
    }
  } sums(spec, scene.protocol.t_end, segments);
  Engine engine(scene, build_initial_state(scene));
  engine.add_observer(pressure);
  engine.add_observer(sums);
  ASSERT_TRUE(engine.run().ok());
  const PressureResult r = pressure.result(engine.time());
  EXPECT_GT(sums.hits, 1000);
  EXPECT_EQ(sums.wrong_sign, 0);
  EXPECT_EQ(sums.out_of_frame, 0);  // so every hit is in the per-wall series too
  ASSERT_EQ(r.total_series.size(), 300u);
  ASSERT_GT(sums.left, 0.0);
  ASSERT_GT(sums.right, 0.0);
  double total = 0.0;
  for (const double f : r.total_series) total += f;
  EXPECT_NEAR(total * r.series_dt, sums.total, 1e-12 * sums.total);
  const double per_length = r.series_dt * r.segment_height;
  EXPECT_NEAR(sum(r.left_series) * per_length, sums.left, 1e-12 * sums.left);
  EXPECT_NEAR(sum(r.right_series) * per_length, sums.right, 1e-12 * sums.right);
  // Profiles: momentum in (T - window, T] over window and segment height, relaxation included.
  ASSERT_EQ(r.profile_times, spec.profile_times);
  for (size_t k = 0; k < r.profile_times.size(); ++k) {
    double left = 0.0, right = 0.0;
    for (size_t s = 0; s < r.left_profile.cols; ++s) {
      left += r.left_profile.at(k, s);
      right += r.right_profile.at(k, s);
    }
    ASSERT_GT(sums.left_window[k], 0.0);
    EXPECT_NEAR(left * r.window * r.segment_height, sums.left_window[k], 1e-12 * sums.left_window[k]) << k;
    EXPECT_NEAR(right * r.window * r.segment_height, sums.right_window[k], 1e-12 * sums.right_window[k]) << k;
  }
}

// End to end against an analytic value: one disk bouncing between elastic, smooth walls without
// gravity hands each wall 2 m v per hit, once every 2 (L - d)/v, so the time-averaged force on
// a wall is m v^2/(L - d) and its pressure on the segment holding the disk that force over the
// segment height. Hits are counted exactly: the disk starts touching nothing at x = L/2, moving
// right, so right-wall hits come at (L/2 - a)/v + 2 k (L - d)/v, left-wall hits (L - d)/v later.
TEST(WallPressure, OneDiskBetweenElasticWallsGivesTwoMVPerHit) {
  Scene scene;
  scene.gravity = 0.0;
  scene.particles.count = 1;
  scene.width = 10.1 * scene.particles.diameter;
  scene.protocol.t_relax = 0.0;
  scene.protocol.t_end = 0.1;
  scene.protocol.v0 = 0.0;
  scene.protocol.v_rms_at_removal = 0.0;
  scene.left_wall = WallFrictionMap(kElasticSmooth);
  scene.right_wall = WallFrictionMap(kElasticSmooth);
  const double d = scene.particles.diameter, a = scene.radius(), L = scene.width, m = scene.mass();
  const double v = 0.37;  // m/s
  ParticleArrays p;
  p.x = {0.5 * L};
  p.y = {2.0 * d};  // inside the frame of a one-particle "pile"
  p.vx = {v};
  p.vy = {0.0};
  p.w = {0.0};
  PressureSpec spec;
  spec.enabled = true;
  spec.window = 0.01;
  spec.profile_times = {0.05, 0.1};
  spec.series_dt = 1e-3;
  const WallSegments segments = wall_segments(scene, spec.segment_layers);
  WallPressure pressure(spec, segments, scene.protocol.t_end);
  Engine engine(scene, p);
  engine.add_observer(pressure);
  ASSERT_TRUE(engine.run().ok());
  const PressureResult r = pressure.result(engine.time());
  const auto seg = static_cast<size_t>(std::floor((2.0 * d - segments.bottom) / segments.height));
  ASSERT_LT(seg, segments.count);
  const double period = 2.0 * (L - d) / v, first_right = (0.5 * L - a) / v, first_left = first_right + 0.5 * period;
  const auto hits = [&](double first, double lo, double hi) {  // hits in (lo, hi]
    int64_t n = 0;
    for (double t = first; t <= hi; t += period) n += t > lo;
    return static_cast<double>(n);
  };
  for (size_t k = 0; k < spec.profile_times.size(); ++k) {
    const double T = spec.profile_times[k];
    const double to_pressure = 2.0 * m * v / (spec.window * segments.height);
    EXPECT_NEAR(r.right_profile.at(k, seg), hits(first_right, T - spec.window, T) * to_pressure, 1e-9 * to_pressure);
    EXPECT_NEAR(r.left_profile.at(k, seg), hits(first_left, T - spec.window, T) * to_pressure, 1e-9 * to_pressure);
  }
  // Over the whole run the mean force on both walls together is 2 m v^2/(L - d), up to one hit.
  double impulse = 0.0;
  for (const double f : r.total_series) impulse += f * r.series_dt;
  const double expected = hits(first_right, 0.0, 0.1) + hits(first_left, 0.0, 0.1);
  EXPECT_NEAR(impulse / (2.0 * m * v), expected, 1e-9);
  EXPECT_NEAR(impulse / 0.1, 2.0 * m * v * v / (L - d), 2.0 * m * v / 0.1);
}
