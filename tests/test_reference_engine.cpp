// The Engine against a brute-force reference (reference_engine.hpp), collision by collision:
// same partners, same times, same impulses, same TC decisions. The two agree to round-off, not
// bit for bit (the Engine's vector contact search fuses multiply-adds, and it flies each
// particle from its own last event), and these systems are chaotic: a difference of 1e-16
// grows by about a decade every few hundred events. Measured on these scenes from the common
// initial state with no restart (Release, -march=native, GCC 12.2), the first event outside the
// tolerances below (in each case the same collision, its time off by just over 1e-9) came at
//   hot gas:          event 639 of 3902  (t = 0.033 s); |dt| passed 1e-13 time units at event
//                     240, 1e-12 at event 455;
//   paper-like pile:  event 5086 of 8400 (t = 0.026 s; t = 0 is at event 1480); 1e-12 at event
//                     1728, 1e-11 at event 2652;
//   banded TC pile:   event 4797 of 6191 (t = 0.029 s); 1e-12 at event 2002, 1e-11 at 2981.
// So each scene is checked twice: from the common start with no restart, to a time well inside
// that horizon (past the switch at t = 0 for the piles); and over the whole run with the
// reference restarted from the Engine's particles at short intervals (at most 173, 267 and
// 267 events apart), so that every event is compared while the round-off stays small. A fault
// that shows late (the shells' frame is re-set only after N shell crossings) is caught only so.
//
// Tolerances: |dt| <= 1e-9 of the scene's time unit and |dP| <= 1e-6 |P|. The largest
// differences seen in the checks below are 4e-12 time units and 6e-12 relative, so the bounds
// leave a factor of over 100 for other compilers and instruction sets; a fault (a missed
// contact, an event out of order, wrong coefficients, a wrong TC decision) changes the partners,
// the TC flag or an impulse at once, or a time by far more.
#include "reference_engine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "small_pile.hpp"

using namespace fallens;
using fallens::reference::Collision;
using fallens::reference::ReferenceEngine;

namespace {

constexpr double kTimeTolerance = 1e-9;     // in the scene's time unit
constexpr double kImpulseTolerance = 1e-6;  // relative
constexpr double kNoRestart = kNever;

struct CollisionLog : Observer {
  std::vector<Collision> collisions;
  bool wants_collisions() const override { return true; }
  void on_collision(const CollisionRecord& r) override {
    collisions.push_back({r.time, r.i, r.j, r.px, r.py, r.contact_y, r.tc_elastic});
  }
};

// A pair collision is the same event whichever particle the Engine names first: the lower
// index first, with the impulse on it.
Collision canonical(Collision c) {
  if (c.j >= 0 && c.j < c.i) {
    std::swap(c.i, c.j);
    c.px = -c.px;
    c.py = -c.py;
  }
  return c;
}

std::string describe(const Collision& c) {
  std::ostringstream s;
  s.precision(17);
  s << "t = " << c.time << " s, " << c.i << " with " << c.j << ", P = (" << c.px << ", " << c.py
    << "), tc " << c.tc_elastic;
  return s.str();
}

struct SideBySide {
  std::vector<Collision> engine, reference;
  EngineCounters counters;
  size_t matched = 0;        // events that agree, in order, before the first that does not
  std::string difference;    // that first disagreement, or empty
  double max_time_difference = 0.0;     // over the matched events, in time units
  double max_impulse_difference = 0.0;  // over the matched events, relative
  size_t longest_segment = 0;           // most events between two restarts
  double engine_speed_factor = 1.0, reference_speed_factor = 1.0;  // v_rms_at_removal
};

// Compares the events from `from` on; stops at the first disagreement.
void compare_from(size_t from, const std::vector<Collision>& engine, double time_unit, SideBySide& run) {
  const std::vector<Collision>& reference = run.reference;
  for (size_t k = from; k < std::max(engine.size(), reference.size()); ++k) {
    if (k >= engine.size() || k >= reference.size()) {
      run.difference = "event " + std::to_string(k) + " only in the " +
                       (k < engine.size() ? "engine: " + describe(engine[k]) : "reference: " + describe(reference[k]));
      return;
    }
    const Collision e = canonical(engine[k]), r = canonical(reference[k]);
    const double dt = std::fabs(e.time - r.time) / time_unit;
    const double dp = std::hypot(e.px - r.px, e.py - r.py) / std::hypot(r.px, r.py);
    if (e.i != r.i || e.j != r.j || e.tc_elastic != r.tc_elastic || !(dt <= kTimeTolerance) ||
        !(dp <= kImpulseTolerance)) {
      run.difference = "event " + std::to_string(k) + ": engine " + describe(e) + "; reference " + describe(r);
      return;
    }
    run.matched = k + 1;
    run.max_time_difference = std::max(run.max_time_difference, dt);
    run.max_impulse_difference = std::max(run.max_impulse_difference, dp);
  }
}

// Runs the Engine and the reference from the same initial particles to the scene's t_end, in
// segments of `restart_every` seconds from the start; after each segment the reference goes on
// from the Engine's particles, so that the round-off chaos amplifies starts afresh. Stops at
// the first disagreement.
SideBySide run_side_by_side(const Scene& scene, double restart_every) {
  const ParticleArrays initial = build_initial_state(scene);
  Engine engine(scene, initial);
  CollisionLog log;
  engine.add_observer(log);
  ReferenceEngine reference(scene, initial);
  SideBySide run;
  const double start = engine.time();
  for (int64_t k = 1; run.difference.empty(); ++k) {
    const double t = std::min(start + static_cast<double>(k) * restart_every, scene.protocol.t_end);
    const size_t from = log.collisions.size();
    const StopReason stop = engine.run_until(t);
    EXPECT_TRUE(stop.ok()) << stop.message;
    reference.run_until(t, run.reference);
    run.longest_segment = std::max(run.longest_segment, log.collisions.size() - from);
    compare_from(from, log.collisions, scene.time_unit(), run);
    if (!stop.ok() || t >= scene.protocol.t_end) break;
    reference.take_particles(engine.snapshot());
  }
  run.engine = std::move(log.collisions);
  run.counters = engine.counters();
  run.engine_speed_factor = engine.removal_speed_factor();
  run.reference_speed_factor = reference.removal_speed_factor();
  return run;
}

void expect_all_agree(const SideBySide& run) {
  EXPECT_EQ(run.difference, "");
  EXPECT_EQ(run.matched, run.engine.size());
  EXPECT_EQ(run.engine.size(), run.reference.size());
  EXPECT_LE(run.max_time_difference, kTimeTolerance);
  EXPECT_LE(run.max_impulse_difference, kImpulseTolerance);
}

struct Tally {
  int64_t pair = 0, left = 0, right = 0, piston = 0, tc = 0, after_removal = 0;
  double lowest_wall_contact = kNever;  // m
};
Tally tally(const std::vector<Collision>& collisions) {
  Tally t;
  for (const Collision& c : collisions) {
    t.pair += c.j >= 0;
    t.left += c.j == static_cast<int32_t>(Partner::kLeftWall);
    t.right += c.j == static_cast<int32_t>(Partner::kRightWall);
    t.piston += c.j == static_cast<int32_t>(Partner::kPiston);
    t.tc += c.tc_elastic;
    t.after_removal += c.time > 0.0;
    if (c.j == static_cast<int32_t>(Partner::kLeftWall) || c.j == static_cast<int32_t>(Partner::kRightWall))
      t.lowest_wall_contact = std::min(t.lowest_wall_contact, c.height);
  }
  return t;
}

// (a) An elastic, smooth gas under gravity on the piston: 60 particles leave the s = 1.01 d
// lattice at up to v0 = 2 m/s in a 20.2 d box and rise up to v0^2 / 2g ~ 140 d, so the gas is
// dilute: each particle crosses the box from wall to wall many times in the second simulated,
// leaves its shell (half-width h = 0.17 d) thousands of times, and meets others after long
// flights, on lists rebuilt in between. The default t_c = 1e-6 s still makes some collisions
// (most in the first burst out of the lattice) TC ones.
Scene hot_gas(double t_end) {
  Scene s = small_pile_scene(60, 0.0, t_end, 20.2);
  s.pair = kElasticSmooth;
  s.left_wall = s.right_wall = WallFrictionMap(kElasticSmooth);
  s.protocol.v0 = 2.0;
  s.protocol.remove_piston = false;
  return s;
}

// (b) The paper's pile, small: 200 particles in rows of 10 and 9 (20 rows), the paper's
// coefficients (eps 0.99, eps_w 0.98, mu 0.5, mu_w 1, beta_0 0.2), relaxed on the piston for
// 3 ms, rescaled to 0.05 m/s rms at t = 0 when the piston goes, then falling.
Scene paper_pile(double t_end) {
  Scene s = small_pile_scene(200, 0.003, t_end);
  s.protocol.v_rms_at_removal = 0.05;
  return s;
}

// (c) The same pile between walls with friction maps: each wall alternates 1 d bands of its
// base and of other coefficients from -10 d to 30 d (the right wall's bands offset by d/2 and
// different from the left's), with an engraved strip on each (the right one across a band's
// edge); t_c = 1e-4 s makes about a fifth of the pair collisions TC ones.
Scene banded_pile(double t_end) {
  Scene s = small_pile_scene(200, 0.003, t_end);
  s.stability.t_c = 1e-4;
  const double d = s.particles.diameter;
  for (int k = -10; k < 30; k += 2) {
    s.left_wall.add_band({k * d, (k + 1) * d, {0.95, 0.3, 0.2}});
    s.right_wall.add_band({(k + 0.5) * d, (k + 1.5) * d, {0.9, 1.6, 0.4}});
  }
  s.left_wall.add_band({8.0 * d, 9.0 * d, {0.7, 3.0, 0.5}});
  s.right_wall.add_band({12.3 * d, 13.1 * d, {0.8, 0.1, -0.5}});
  return s;
}

// How many of a wall's intervals of constant coefficients (bands, strip pieces, base) its
// contacts touched.
size_t intervals_touched(const std::vector<Collision>& collisions, Partner wall, const WallFrictionMap& map) {
  std::set<const ContactCoefficients*> touched;
  for (const Collision& c : collisions)
    if (c.j == static_cast<int32_t>(wall)) touched.insert(&map.at(c.height));
  return touched.size();
}

int64_t particles_hitting_both_walls(const std::vector<Collision>& collisions) {
  std::set<int32_t> left, right;
  for (const Collision& c : collisions) {
    if (c.j == static_cast<int32_t>(Partner::kLeftWall)) left.insert(c.i);
    if (c.j == static_cast<int32_t>(Partner::kRightWall)) right.insert(c.i);
  }
  return std::count_if(left.begin(), left.end(), [&](int32_t i) { return right.contains(i); });
}

}  // namespace

TEST(ReferenceEngine, HotGasAgreesFromTheCommonStart) {
  // 173 events, a quarter of the horizon.
  const SideBySide run = run_side_by_side(hot_gas(5e-5), kNoRestart);
  expect_all_agree(run);
  EXPECT_GT(run.engine.size(), 150u);
}

TEST(ReferenceEngine, HotGasAgreesEventByEventWithRestarts) {
  const SideBySide run = run_side_by_side(hot_gas(1.0), 5e-5);
  expect_all_agree(run);
  EXPECT_LT(run.longest_segment, 250u);
  // What the run exercised (measured: 2419 pair, 456 piston and 54 TC collisions, 177849 shell
  // crossings, all 60 particles on both walls); the counts are chaotic like the run itself.
  const Tally t = tally(run.engine);
  EXPECT_GT(t.pair, 2000);
  EXPECT_GT(t.piston, 300);
  EXPECT_GT(t.tc, 10);
  EXPECT_GE(particles_hitting_both_walls(run.engine), 50);
  EXPECT_GT(run.counters.shell_crossings, 2000 * 60);
}

TEST(ReferenceEngine, PaperPileAgreesFromTheCommonStartThroughTheRemoval) {
  // To 1 ms after the removal: 1868 events, 388 of them after t = 0; a third of the horizon.
  const SideBySide run = run_side_by_side(paper_pile(1e-3), kNoRestart);
  expect_all_agree(run);
  const Tally t = tally(run.engine);
  EXPECT_GT(t.after_removal, 300);
  EXPECT_GT(t.left + t.right, 100);
  EXPECT_GT(t.piston, 30);
  // The removal rescaled both, each from its own relaxed state, by the same factor.
  EXPECT_GT(std::fabs(run.engine_speed_factor - 1.0), 1e-3);
  EXPECT_NEAR(run.reference_speed_factor / run.engine_speed_factor - 1.0, 0.0, 1e-9);
}

TEST(ReferenceEngine, PaperPileAgreesEventByEventWithRestarts) {
  const SideBySide run = run_side_by_side(paper_pile(0.05), 5e-4);
  expect_all_agree(run);
  EXPECT_LT(run.longest_segment, 400u);
  // Measured: 6920 collisions after the removal, 786 with the walls, the lowest 7.7 d below
  // where the piston was: the fall, not only the removal, was compared.
  const Tally t = tally(run.engine);
  EXPECT_GT(t.after_removal, 5000);
  EXPECT_GT(t.left + t.right, 500);
  EXPECT_LT(t.lowest_wall_contact, -4.0 * paper_pile(0.05).particles.diameter);
}

TEST(ReferenceEngine, BandedWallsAndTcModelAgreeFromTheCommonStart) {
  // 1918 events, 438 after t = 0 and 226 of those TC ones; two fifths of the horizon.
  const SideBySide run = run_side_by_side(banded_pile(1e-3), kNoRestart);
  expect_all_agree(run);
  const Tally t = tally(run.engine);
  EXPECT_GT(t.tc, 100);
  EXPECT_GT(t.after_removal, 300);
}

TEST(ReferenceEngine, BandedWallsAndTcModelAgreeEventByEventWithRestarts) {
  const Scene scene = banded_pile(0.05);
  const SideBySide run = run_side_by_side(scene, 5e-4);
  expect_all_agree(run);
  EXPECT_LT(run.longest_segment, 400u);
  // TC and ordinary collisions both occur, so the rule is compared both ways (measured: 1085
  // TC of 5602 pair collisions).
  const Tally t = tally(run.engine);
  EXPECT_GT(t.tc, 500);
  EXPECT_GT(t.pair - t.tc, 3000);
  EXPECT_EQ(t.tc, run.counters.tc_collisions);
  // The contacts spread over many bands of each wall, so the height lookup decides often
  // (measured: 23 intervals of the left wall, 20 of the right).
  EXPECT_GE(intervals_touched(run.engine, Partner::kLeftWall, scene.left_wall), 15u);
  EXPECT_GE(intervals_touched(run.engine, Partner::kRightWall, scene.right_wall), 15u);
}
