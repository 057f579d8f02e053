#include "fallens/observers/packing_fraction.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fallens/initial_state.hpp"

using namespace fallens;

namespace {

constexpr double kPi = std::numbers::pi;

// A lattice at rest whose rows all hold n particles: width (n + 1/2) s leaves room for the
// shifted odd rows, so each row of height s sqrt(3)/2 holds n disks over (n + 1/2) s.
Scene full_row_lattice(int64_t per_row, int64_t rows) {
  Scene s;
  const double d = s.particles.diameter, sp = s.protocol.lattice_spacing * d;
  s.width = (static_cast<double>(per_row) + 0.5) * sp;
  s.particles.count = per_row * rows;
  s.protocol.v0 = 0.0;
  return s;
}

Snapshot at_rest(const ParticleArrays& p, double t) {
  return Snapshot{t, p.x, p.y, p.vx, p.vy, p.w};
}

}  // namespace

TEST(DiskAreaBelow, IsTheCircleSegment) {
  const double a = 0.7;
  EXPECT_DOUBLE_EQ(disk_area_below(2.0, a, 2.0 - a), 0.0);
  EXPECT_NEAR(disk_area_below(2.0, a, 2.0), 0.5 * kPi * a * a, 1e-15);
  EXPECT_NEAR(disk_area_below(2.0, a, 2.0 + a), kPi * a * a, 1e-15);
  // Segment of height a/2: a^2 (theta - sin theta)/2 with theta = 2 acos(1/2) = 2 pi/3.
  const double theta = 2.0 * kPi / 3.0;
  EXPECT_NEAR(disk_area_below(2.0, a, 2.0 - 0.5 * a), 0.5 * a * a * (theta - std::sin(theta)), 1e-15);
}

TEST(PackingProfile, TriangularLatticeGivesDOverSSquaredInItsInterior) {
  const int64_t per_row = 60, rows = 24;
  const Scene scene = full_row_lattice(per_row, rows);
  const ParticleArrays p = build_initial_state(scene);
  ASSERT_EQ(lattice_rows(scene.width, scene.particles.diameter, scene.protocol.lattice_spacing).odd, per_row);
  const double d = scene.particles.diameter, s_over_d = scene.protocol.lattice_spacing;
  // Bins two rows tall integrate whole periods of the row structure, whatever their phase.
  const double bin = 2.0 * s_over_d * std::sqrt(3.0) / 2.0 * d;
  const PackingProfile prof = packing_profile(at_rest(p, 0.0), scene.radius(), scene.width, bin);
  ASSERT_GE(prof.fraction.size(), 10u);
  const double exact = static_cast<double>(per_row) / (static_cast<double>(per_row) + 0.5) / (s_over_d * s_over_d);
  for (size_t k = 2; k + 2 < prof.fraction.size(); ++k) {
    EXPECT_NEAR(prof.fraction[k], exact, 1e-12) << "bin " << k;
    EXPECT_NEAR(prof.fraction[k], 1.0 / (s_over_d * s_over_d), 0.01 / (s_over_d * s_over_d)) << "bin " << k;
  }
}

TEST(PackingProfile, CountsEveryDiskAreaOnce) {
  Scene scene = full_row_lattice(9, 7);
  scene.protocol.v0 = 0.05;
  const ParticleArrays p = build_initial_state(scene);
  const double bin = 0.37 * scene.particles.diameter;  // incommensurate with everything
  const PackingProfile prof = packing_profile(at_rest(p, 0.0), scene.radius(), scene.width, bin);
  double area = 0.0;
  for (const double f : prof.fraction) area += f * kClosePackedFraction * bin * scene.width;
  const double a = scene.radius();
  EXPECT_NEAR(area / (static_cast<double>(p.size()) * kPi * a * a), 1.0, 1e-12);
  EXPECT_EQ(prof.first_bin, static_cast<int64_t>(std::floor((p.y.front() - a) / bin)));
}

// Each bin gets the part of a disk between its own edges: a disk straddling the edge y = h
// puts its lower cap in bin 0 and the rest in bin 1 (found by mutation testing: a profile with
// every share moved one bin up kept the total and a uniform interior, all the tests checked).
TEST(PackingProfile, ADiskOnABinEdgeSplitsAtTheEdge) {
  const double h = 1.0, a = 0.4 * h, yc = 1.25 * h, width = 3.0;
  const Snapshot one{0.0, {1.5}, {yc}, {0.0}, {0.0}, {0.0}};
  const PackingProfile prof = packing_profile(one, a, width, h);
  ASSERT_EQ(prof.first_bin, 0);
  ASSERT_EQ(prof.fraction.size(), 2u);
  // The cap below y = h, of height c = h - (yc - a): a^2 acos((a - c)/a) - (a - c) sqrt(2 a c - c^2).
  const double c = h - (yc - a);
  const double cap = a * a * std::acos((a - c) / a) - (a - c) * std::sqrt(2.0 * a * c - c * c);
  const double norm = h * width * kClosePackedFraction;
  EXPECT_NEAR(prof.fraction[0], cap / norm, 1e-14);
  EXPECT_NEAR(prof.fraction[1], (kPi * a * a - cap) / norm, 1e-14);
}

TEST(RegularTimes, IncludeBothEndsAndNoMore) {
  const std::vector<double> t = regular_times(5e-4, 0.1);
  ASSERT_EQ(t.size(), 201u);
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_DOUBLE_EQ(t.back(), 0.1);
  EXPECT_EQ(regular_times(0.03, 0.1).size(), 4u);  // 0, 0.03, 0.06, 0.09
  EXPECT_THROW(regular_times(0.0, 0.1), std::invalid_argument);
}

TEST(PackingFraction, SharesOneAnchoredGridAcrossTimes) {
  const Scene scene = full_row_lattice(9, 4);
  ParticleArrays p = build_initial_state(scene);
  PackingSpec spec;
  spec.times = {0.0, 0.02};
  PackingFraction obs(spec, scene.radius());
  const SnapshotContext ctx{scene.radius(), scene.mass(), scene.inertia(), scene.gravity, scene.width, true};
  obs.on_sample(at_rest(p, 0.0), ctx);
  obs.on_sample(at_rest(p, 0.01), ctx);  // another observer's time: ignored
  const double drop = 0.05;               // m, the whole lattice 33 d lower at t = 0.02
  for (double& y : p.y) y -= drop;
  obs.on_sample(at_rest(p, 0.02), ctx);
  const PackingResult r = obs.result();
  ASSERT_EQ(r.times, (std::vector<double>{0.0, 0.02}));
  const double bin = spec.bin_height * scene.particles.diameter;
  ASSERT_EQ(r.fraction.rows, 2u);
  ASSERT_EQ(r.fraction.cols, r.heights.size());
  // Bin centres on the grid anchored at y = 0.
  for (const double h : r.heights) EXPECT_NEAR(std::fmod(h / bin + 1000.0, 1.0), 0.5, 1e-9);
  // The same profile, moved down by the drop: each row is zero where the other has the pile.
  double sum0 = 0.0, sum1 = 0.0;
  for (size_t k = 0; k < r.heights.size(); ++k) {
    const double f0 = r.fraction.at(0, k), f1 = r.fraction.at(1, k);
    if (r.heights[k] < 0.0) {
      EXPECT_EQ(f0, 0.0);  // nothing below the piston at t = 0
    }
    if (r.heights[k] > 0.0) {
      EXPECT_EQ(f1, 0.0);  // the lattice is less than 0.05 m tall
    }
    sum0 += f0;
    sum1 += f1;
  }
  EXPECT_NEAR(sum1 / sum0, 1.0, 1e-12);
}
