#include "fallens/observers/blocks_and_cracks.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fallens/initial_state.hpp"

using namespace fallens;

namespace {

// The h0 crack heights are given relative to (the run layer passes the lattice's height).
constexpr double kPileHeight = 0.03;

// Twenty lattice rows at rest in a box 10.1 d wide (190 particles); the upper ten rows are
// lifted so that `gap` separates the lower block's highest disk top from the upper block's
// lowest disk bottom (gap <= 0: the plain, compact lattice).
struct TwoBlocks {
  Scene scene;
  ParticleArrays lattice;
  double row_height = 0.0, y0 = 0.0;

  TwoBlocks() {
    scene.width = 10.1 * scene.particles.diameter;
    scene.particles.count = lattice_count(scene.width, scene.particles.diameter, scene.protocol.lattice_spacing, 20);
    scene.protocol.v0 = 0.0;
    lattice = build_initial_state(scene);
    row_height = scene.protocol.lattice_spacing * scene.particles.diameter * std::sqrt(3.0) / 2.0;
    y0 = lattice.y.front();
  }
  [[nodiscard]] bool upper(size_t i) const { return lattice.y[i] > y0 + 9.5 * row_height; }
  [[nodiscard]] double lower_top() const { return y0 + 9.0 * row_height + scene.radius(); }
  [[nodiscard]] double lift(double gap) const { return gap > 0.0 ? gap + scene.particles.diameter - row_height : 0.0; }
  [[nodiscard]] Snapshot at(double t, double gap) const {
    Snapshot s{t, lattice.x, lattice.y, lattice.vx, lattice.vy, lattice.w};
    for (size_t i = 0; i < s.y.size(); ++i)
      if (upper(i)) s.y[i] += lift(gap);
    return s;
  }
  // The crack width by the cross-pair rule: facing rows offset by half a lattice spacing.
  [[nodiscard]] double width(double gap) const {
    const double d = scene.particles.diameter, sp = scene.protocol.lattice_spacing * d;
    return std::hypot(row_height + lift(gap), 0.5 * sp) - d;
  }
  [[nodiscard]] SnapshotContext context() const {
    return {scene.radius(), scene.mass(), scene.inertia(), scene.gravity, scene.width, false};
  }
};

// Forty lattice rows (spacing s = 1.01 d) in a box 10.1 d wide, cut along an inverted V of two
// lattice lines at 30 degrees to the walls (60 and 120 degrees to the horizontal), apex near
// the middle of the box. The part above the V is lifted by 2 k s / sqrt(3): each branch opens
// by k s / sqrt(3) normal to itself and slides k lattice spacings along itself, so across each
// branch the disks still face each other half a spacing apart.
struct InvertedV {
  static constexpr double kD = 1.5e-3;
  double s = 1.01 * kD, r = 0.5 * kD, width = 10.1 * kD, h = 0.0;
  double u_c = 0.0, v_c = 0.0;  // the cut lines x -+ y/sqrt(3) = u_c, v_c (between lattice lines)
  std::vector<double> x, y;
  std::vector<bool> above;

  InvertedV() {
    h = s * std::sqrt(3.0) / 2.0;
    u_c = r + (-10 + 0.5) * s;
    v_c = r + (18 + 0.5) * s;
    for (int j = 0; j < 40; ++j)
      for (int i = 0; i < (j % 2 == 0 ? 10 : 9); ++i) {
        x.push_back(r + i * s + (j % 2) * 0.5 * s);
        y.push_back(j * h);
        const double u = x.back() - y.back() / std::sqrt(3.0), v = x.back() + y.back() / std::sqrt(3.0);
        above.push_back(u < u_c || v > v_c);
      }
  }
  [[nodiscard]] double lift(int k) const { return 2.0 * k * s / std::sqrt(3.0); }
  [[nodiscard]] Snapshot at(double t, int k) const {
    Snapshot snap{t, x, y, std::vector<double>(x.size()), std::vector<double>(x.size()), std::vector<double>(x.size())};
    for (size_t i = 0; i < x.size(); ++i)
      if (above[i]) snap.y[i] += lift(k);
    return snap;
  }
  // Facing disks across a branch: normal distance h + k s / sqrt(3), half a spacing along it.
  [[nodiscard]] double crack_width(int k) const { return std::hypot(h + k * s / std::sqrt(3.0), 0.5 * s) - kD; }
  // The crack's centre line is y = sqrt(3) (x - u_c) + lift/2 on the left branch (mirror on the
  // right); its mean over x from the wall to the apex, above the pile bottom (-r).
  [[nodiscard]] double mean_height(int k) const {
    const double x_apex = 0.5 * (u_c + v_c);
    return std::sqrt(3.0) * (0.5 * x_apex - u_c) + 0.5 * lift(k) + r;
  }
  [[nodiscard]] SnapshotContext context() const { return {r, 1.0, 1.0, 9.81, width, false}; }
};

CrackSpec every_millisecond() {
  CrackSpec spec;
  spec.enabled = true;
  spec.dt = 1e-3;
  return spec;
}

}  // namespace

TEST(FindBlocks, GapOfThreeDiametersSplitsTheLatticeInTwo) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  const std::vector<Block> blocks = find_blocks(p.at(0.0, 3.0 * d), p.scene.radius(), p.scene.width, CrackSpec{});
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(blocks[0].particles.size(), 95u);  // ten rows of 10 and 9
  EXPECT_EQ(blocks[1].particles.size(), 95u);
  EXPECT_LT(blocks[0].cm, blocks[1].cm);
  EXPECT_NEAR(blocks[0].bottom, p.y0 - p.scene.radius(), 1e-15);
  EXPECT_NEAR(blocks[0].top, p.lower_top(), 1e-15);
  EXPECT_NEAR(blocks[1].bottom - blocks[0].top, 3.0 * d, 1e-14);
}

TEST(FindBlocks, CompactLatticeIsOneBlock) {
  const TwoBlocks p;
  const std::vector<Block> blocks = find_blocks(p.at(0.0, 0.0), p.scene.radius(), p.scene.width, CrackSpec{});
  ASSERT_EQ(blocks.size(), 1u);
  EXPECT_EQ(blocks[0].particles.size(), p.lattice.size());
}

TEST(FindBlocks, AGapBelowTheBondCutoffDoesNotSplit) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  CrackSpec rule;  // bond cutoff bond_gap d = 0.2 d
  // Rows lifted 0.05 d apart: facing disks, half a spacing aside, are 0.165 d apart (bonded);
  // lifted 0.15 d apart they are 0.256 d apart (not bonded).
  ASSERT_LT(p.width(0.05 * d), 0.2 * d);
  ASSERT_GT(p.width(0.15 * d), 0.2 * d);
  EXPECT_EQ(find_blocks(p.at(0.0, 0.05 * d), p.scene.radius(), p.scene.width, rule).size(), 1u);
  EXPECT_EQ(find_blocks(p.at(0.0, 0.15 * d), p.scene.radius(), p.scene.width, rule).size(), 2u);
  rule.bond_gap = 0.3;
  EXPECT_EQ(find_blocks(p.at(0.0, 0.15 * d), p.scene.radius(), p.scene.width, rule).size(), 1u);
}

TEST(FindBlocks, InvertedVCutSplitsIntoTwoBlocks) {
  const InvertedV v;
  const std::vector<Block> blocks = find_blocks(v.at(0.0, 1), v.r, v.width, CrackSpec{});
  ASSERT_EQ(blocks.size(), 2u);
  const auto n_above = static_cast<size_t>(std::count(v.above.begin(), v.above.end(), true));
  EXPECT_EQ(blocks[1].particles.size(), n_above);
  EXPECT_EQ(blocks[0].particles.size(), v.x.size() - n_above);
  // Horizontal bins would see no gap: the lowest disk of the upper block (at a wall) lies
  // below the highest disk of the lower block (the apex).
  EXPECT_LT(blocks[1].bottom, blocks[0].top);
}

TEST(FindBlocks, FlyersAndRainAreNotBlocks) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  Snapshot s = p.at(0.0, 0.0);
  const double top = *std::max_element(s.y.begin(), s.y.end());
  const double bottom = *std::min_element(s.y.begin(), s.y.end());
  // Nine flyers in a touching row 3 d above the pile (a cluster, but less than a row of 10), and
  // five raining particles scattered below it.
  for (int k = 0; k < 9; ++k) {
    s.x.push_back((0.5 + 1.01 * k) * d);
    s.y.push_back(top + 3.0 * d);
  }
  for (int k = 0; k < 5; ++k) {
    s.x.push_back((0.5 + 2.0 * k) * d);
    s.y.push_back(bottom - (2.0 + 1.5 * k) * d);
  }
  s.vx.resize(s.x.size());
  s.vy.resize(s.x.size());
  s.w.resize(s.x.size());
  const std::vector<Block> blocks = find_blocks(s, p.scene.radius(), p.scene.width, CrackSpec{});
  ASSERT_EQ(blocks.size(), 1u);
  EXPECT_EQ(blocks[0].particles.size(), p.lattice.size());
  EXPECT_NEAR(pile_bottom(blocks), bottom - p.scene.radius(), 1e-15);
}

TEST(FindBlocks, EmptySnapshotHasNoBlock) {
  const TwoBlocks p;
  EXPECT_TRUE(find_blocks(Snapshot{}, p.scene.radius(), p.scene.width, CrackSpec{}).empty());
  EXPECT_TRUE(std::isnan(pile_bottom({})));
}

TEST(CrackInterface, HorizontalGapFacingRows) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  const Snapshot s = p.at(0.0, 3.0 * d);
  const std::vector<Block> blocks = find_blocks(s, p.scene.radius(), p.scene.width, CrackSpec{});
  ASSERT_EQ(blocks.size(), 2u);
  const CrackInterface face = crack_interface(s, p.scene.radius(), blocks[0], blocks[1], CrackSpec{});
  EXPECT_GE(face.pairs, 9u);  // one pair per particle of the lower block's top row
  EXPECT_NEAR(face.width, p.width(3.0 * d), 1e-12);
  EXPECT_NEAR(face.height, p.y0 + 9.5 * p.row_height + 0.5 * p.lift(3.0 * d), 1e-12);
}

TEST(CrackInterface, InvertedVAtThirtyDegreesToTheWalls) {
  const InvertedV v;
  for (const int k : {1, 2, 4}) {
    const Snapshot s = v.at(0.0, k);
    const std::vector<Block> blocks = find_blocks(s, v.r, v.width, CrackSpec{});
    ASSERT_EQ(blocks.size(), 2u);
    const CrackInterface face = crack_interface(s, v.r, blocks[0], blocks[1], CrackSpec{});
    EXPECT_GE(face.pairs, 9u) << "k = " << k;
    EXPECT_NEAR(face.width, v.crack_width(k), 0.1 * InvertedV::kD) << "k = " << k;
    EXPECT_NEAR(face.height - pile_bottom(blocks), v.mean_height(k), 0.5 * InvertedV::kD) << "k = " << k;
  }
}

TEST(BlockFinder, FindsTheBlocksOncePerSnapshotTime) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  BlockFinder finder(every_millisecond());
  EXPECT_EQ(finder.blocks(p.at(0.0, 3.0 * d), p.context()).size(), 2u);
  // The engine hands every observer one snapshot per time: a second call at that time is the
  // first one's answer, whatever it is given.
  EXPECT_EQ(finder.blocks(p.at(0.0, 0.0), p.context()).size(), 2u);
  EXPECT_EQ(finder.blocks(p.at(1e-3, 0.0), p.context()).size(), 1u);
}

TEST(BlocksAndCracks, OneCrackAtTheGapHeight) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  BlocksAndCracks obs(every_millisecond(), 0.0, p.scene.gravity, kPileHeight);
  const Snapshot s = p.at(0.0, 3.0 * d);
  obs.on_sample(s, p.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);
  const double bottom = p.y0 - p.scene.radius();
  const double height = p.y0 + 9.5 * p.row_height + 0.5 * p.lift(3.0 * d) - bottom;  // mid-gap
  EXPECT_EQ(cracks[0].t_open, 0.0);
  EXPECT_NEAR(cracks[0].height, height, 1e-12);
  EXPECT_EQ(obs.initial_height(), kPileHeight);
  EXPECT_NEAR(cracks[0].relative_height, height / kPileHeight, 1e-12);
  const auto lower = std::count_if(s.y.begin(), s.y.end(), [&](double y) { return y < p.lower_top(); });
  EXPECT_EQ(lower, 95);  // rows of 10 and 9 disks, five of each below the gap
  EXPECT_EQ(cracks[0].mass_below, 95.0 / 190.0);
  ASSERT_EQ(cracks[0].width.size(), 1u);
  EXPECT_NEAR(cracks[0].width[0], p.width(3.0 * d), 1e-12);
  EXPECT_LT(cracks[0].t_close, 0.0);
}

// Three blocks, two gaps: every crack's height is measured from the pile's bottom, not from the
// bottom of the block below it (found by mutation testing: every test looked at the lowest
// crack only, whose lower block starts at the pile's bottom anyway).
TEST(BlocksAndCracks, TheSecondCrackIsMeasuredFromThePileBottom) {
  TwoBlocks p;
  const double d = p.scene.particles.diameter, gap = 3.0 * d;
  p.scene.particles.count = lattice_count(p.scene.width, d, p.scene.protocol.lattice_spacing, 30);
  const ParticleArrays lattice = build_initial_state(p.scene);
  Snapshot snap{0.0, lattice.x, lattice.y, lattice.vx, lattice.vy, lattice.w};
  for (double& y : snap.y) {
    if (y > p.y0 + 9.5 * p.row_height) y += p.lift(gap);
    if (y > p.y0 + 19.5 * p.row_height + p.lift(gap)) y += p.lift(gap);
  }
  BlocksAndCracks obs(every_millisecond(), 0.0, p.scene.gravity, kPileHeight);
  obs.on_sample(snap, p.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 2u);
  const double bottom = p.y0 - p.scene.radius();
  EXPECT_NEAR(cracks[0].height, p.y0 + 9.5 * p.row_height + 0.5 * p.lift(gap) - bottom, 1e-12);
  EXPECT_NEAR(cracks[1].height, p.y0 + 19.5 * p.row_height + 1.5 * p.lift(gap) - bottom, 1e-12);
  EXPECT_EQ(cracks[0].mass_below, 95.0 / 285.0);  // 30 rows of 10 and 9: 285 disks
  EXPECT_EQ(cracks[1].mass_below, 190.0 / 285.0);
}

TEST(BlocksAndCracks, ADilatedLowerBlockRaisesTheCrackButNotTheMassBelowIt) {
  // The continuum model splits a compact pile (paper III B): its h_d counts material, which a
  // dilated lower part spreads over more height. Stretch the lower block's rows by 15 %
  // (neighbour gaps stay below the 0.2 d bond cutoff, so it stays one block).
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  Snapshot s = p.at(0.0, 3.0 * d);
  const double compact_height = [&] {
    BlocksAndCracks obs(every_millisecond(), 0.0, p.scene.gravity, kPileHeight);
    obs.on_sample(s, p.context());
    return obs.cracks().at(0).height;
  }();
  for (size_t i = 0; i < s.y.size(); ++i) {
    if (p.upper(i)) s.y[i] += 0.15 * 9.0 * p.row_height;  // the upper block keeps its distance
    else s.y[i] = p.y0 + 1.15 * (s.y[i] - p.y0);
  }
  BlocksAndCracks obs(every_millisecond(), 0.0, p.scene.gravity, kPileHeight);
  obs.on_sample(s, p.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);
  EXPECT_NEAR(cracks[0].height - compact_height, 0.15 * 9.0 * p.row_height, 1e-12);
  EXPECT_EQ(cracks[0].mass_below, 95.0 / 190.0);
}

TEST(BlocksAndCracks, InvertedVCrackHeightAndWidth) {
  const InvertedV v;
  BlocksAndCracks obs(every_millisecond(), 0.0, 9.81, kPileHeight);
  obs.on_sample(v.at(0.0, 2), v.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);
  EXPECT_NEAR(cracks[0].height, v.mean_height(2), 0.5 * InvertedV::kD);
  EXPECT_NEAR(cracks[0].width[0], v.crack_width(2), 0.1 * InvertedV::kD);
  EXPECT_NEAR(cracks[0].relative_height, cracks[0].height / obs.initial_height(), 1e-12);
}

TEST(BlocksAndCracks, NoGapNoCrack) {
  const TwoBlocks p;
  BlocksAndCracks obs(every_millisecond(), 0.002, p.scene.gravity, kPileHeight);
  for (const double t : obs.sample_times()) obs.on_sample(p.at(t, 0.0), p.context());
  EXPECT_TRUE(obs.cracks().empty());
  const InvertedV v;
  BlocksAndCracks compact(every_millisecond(), 0.002, 9.81, kPileHeight);
  for (const double t : compact.sample_times()) compact.on_sample(v.at(t, 0), v.context());
  EXPECT_TRUE(compact.cracks().empty());
}

TEST(BlocksAndCracks, WideningCrackIsStable) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  BlocksAndCracks obs(every_millisecond(), 0.002, p.scene.gravity, kPileHeight);
  ASSERT_EQ(obs.sample_times().size(), 3u);
  const double gaps[] = {3.0 * d, 4.0 * d, 7.0 * d};
  for (size_t k = 0; k < 3; ++k) obs.on_sample(p.at(obs.sample_times()[k], gaps[k]), p.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);  // the same two blocks: one crack followed in time
  ASSERT_EQ(cracks[0].width.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(cracks[0].width[k], p.width(gaps[k]), 1e-12);
  EXPECT_LT(cracks[0].t_close, 0.0);
  EXPECT_TRUE(cracks[0].stable);
}

TEST(BlocksAndCracks, WideningInvertedVIsStable) {
  const InvertedV v;
  BlocksAndCracks obs(every_millisecond(), 0.002, 9.81, kPileHeight);
  const int ks[] = {1, 3, 5};  // widths ~0.54, 1.67, 2.82 d
  for (size_t k = 0; k < 3; ++k) obs.on_sample(v.at(obs.sample_times()[k], ks[k]), v.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);
  ASSERT_EQ(cracks[0].width.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(cracks[0].width[k], v.crack_width(ks[k]), 0.1 * InvertedV::kD);
  EXPECT_LT(cracks[0].t_close, 0.0);
  EXPECT_TRUE(cracks[0].stable);
}

TEST(BlocksAndCracks, ClosingInvertedVHasItsCloseTimeAndIsNotStable) {
  const InvertedV v;
  BlocksAndCracks obs(every_millisecond(), 0.002, 9.81, kPileHeight);
  const int ks[] = {3, 1, 0};
  for (size_t k = 0; k < 3; ++k) obs.on_sample(v.at(obs.sample_times()[k], ks[k]), v.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);
  EXPECT_DOUBLE_EQ(cracks[0].t_close, 0.002);
  EXPECT_EQ(cracks[0].width.size(), 2u);
  EXPECT_LT(cracks[0].width[1], cracks[0].width[0]);
  EXPECT_FALSE(cracks[0].stable);
}

TEST(BlocksAndCracks, ClosingCrackHasItsCloseTimeAndIsNotStable) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  BlocksAndCracks obs(every_millisecond(), 0.002, p.scene.gravity, kPileHeight);
  const double gaps[] = {3.0 * d, 2.0 * d, 0.0};
  for (size_t k = 0; k < 3; ++k) obs.on_sample(p.at(obs.sample_times()[k], gaps[k]), p.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);
  EXPECT_DOUBLE_EQ(cracks[0].t_close, 0.002);
  EXPECT_EQ(cracks[0].width.size(), 2u);
  EXPECT_FALSE(cracks[0].stable);
}

TEST(BlocksAndCracks, CrackOpeningLaterIsDatedAndSteadyWidthIsNotStable) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter;
  BlocksAndCracks obs(every_millisecond(), 0.002, p.scene.gravity, kPileHeight);
  const double gaps[] = {0.0, 3.0 * d, 3.0 * d};
  for (size_t k = 0; k < 3; ++k) obs.on_sample(p.at(obs.sample_times()[k], gaps[k]), p.context());
  const std::vector<Crack> cracks = obs.cracks();
  ASSERT_EQ(cracks.size(), 1u);
  EXPECT_DOUBLE_EQ(cracks[0].t_open, 0.001);
  EXPECT_FALSE(cracks[0].stable);
}

// Thirty rows of TwoBlocks' lattice (285 disks), cut below the rows named and lifted so that
// each cut opens by its gap: cuts below rows 10 and 15 leave blocks of 95, 48 and 142 disks.
struct CutRows {
  TwoBlocks p;
  ParticleArrays lattice;
  CutRows() {
    p.scene.particles.count =
        lattice_count(p.scene.width, p.scene.particles.diameter, p.scene.protocol.lattice_spacing, 30);
    lattice = build_initial_state(p.scene);
  }
  [[nodiscard]] int row(size_t i) const { return static_cast<int>(std::lround((lattice.y[i] - p.y0) / p.row_height)); }
  struct Cut {
    int row;
    double gap;
  };
  [[nodiscard]] Snapshot at(double t, std::initializer_list<Cut> cuts) const {
    Snapshot s{t, lattice.x, lattice.y, lattice.vx, lattice.vy, lattice.w};
    for (size_t i = 0; i < s.y.size(); ++i)
      for (const Cut& cut : cuts)
        if (row(i) >= cut.row) s.y[i] += p.lift(cut.gap);
    return s;
  }
  // Cracks after two analyses, 1 ms apart.
  [[nodiscard]] std::vector<Crack> cracks(const Snapshot& first, const Snapshot& second) const {
    BlocksAndCracks obs(every_millisecond(), 0.001, p.scene.gravity, kPileHeight);
    obs.on_sample(first, p.context());
    obs.on_sample(second, p.context());
    return obs.cracks();
  }
};

// The two blocks above a crack merge into one that holds more of the upper block than of the
// lower: the crack below them goes on (it was closed and opened again at the same height when
// an interface followed only its blocks' most-shared sources).
TEST(BlocksAndCracks, AMergeAboveACrackDoesNotCloseIt) {
  const CutRows r;
  const double d = r.p.scene.particles.diameter;
  const std::vector<Crack> cracks = r.cracks(r.at(0.0, {{10, 3 * d}, {15, 3 * d}}), r.at(0.001, {{10, 3 * d}}));
  ASSERT_EQ(cracks.size(), 2u);
  EXPECT_EQ(cracks[0].mass_below, 95.0 / 285.0);
  EXPECT_LT(cracks[0].t_close, 0.0);
  ASSERT_EQ(cracks[0].width.size(), 2u);
  EXPECT_NEAR(cracks[0].width[1], r.p.width(3 * d), 1e-12);
  EXPECT_EQ(cracks[1].mass_below, 143.0 / 285.0);
  EXPECT_DOUBLE_EQ(cracks[1].t_close, 0.001);
}

// The mirror case: the two blocks below a crack merge into one that holds more of the lower.
TEST(BlocksAndCracks, AMergeBelowACrackDoesNotCloseIt) {
  const CutRows r;
  const double d = r.p.scene.particles.diameter;
  const std::vector<Crack> cracks = r.cracks(r.at(0.0, {{15, 3 * d}, {20, 3 * d}}), r.at(0.001, {{20, 3 * d}}));
  ASSERT_EQ(cracks.size(), 2u);
  EXPECT_DOUBLE_EQ(cracks[0].t_close, 0.001);
  EXPECT_EQ(cracks[1].mass_below, 190.0 / 285.0);
  EXPECT_LT(cracks[1].t_close, 0.0);
  EXPECT_EQ(cracks[1].width.size(), 2u);
}

// The block above a crack splits, its upper part the larger: the crack goes on, the new one
// opens at the second analysis.
TEST(BlocksAndCracks, ASplitAboveACrackKeepsItAndOpensANewOne) {
  const CutRows r;
  const double d = r.p.scene.particles.diameter;
  const std::vector<Crack> cracks = r.cracks(r.at(0.0, {{10, 3 * d}}), r.at(0.001, {{10, 3 * d}, {15, 3 * d}}));
  ASSERT_EQ(cracks.size(), 2u);
  EXPECT_LT(cracks[0].t_close, 0.0);
  EXPECT_EQ(cracks[0].width.size(), 2u);
  EXPECT_DOUBLE_EQ(cracks[1].t_open, 0.001);
  EXPECT_EQ(cracks[1].mass_below, 143.0 / 285.0);
}

// As in AMergeAboveACrackDoesNotCloseIt, and three disks of the middle block's lowest row drop
// back onto the lower block: fewer than a block's least size (a row), so they do not make the
// middle block a source of the lower one, and the crack between them goes on.
TEST(BlocksAndCracks, AFewDisksHoppingAcrossDoNotCloseACrack) {
  const CutRows r;
  const double d = r.p.scene.particles.diameter;
  Snapshot second = r.at(0.001, {{10, 3 * d}});
  int dropped = 0;
  for (size_t i = 0; i < second.y.size() && dropped < 3; ++i)
    if (r.row(i) == 10) {
      second.y[i] = r.lattice.y[i];
      ++dropped;
    }
  const std::vector<Crack> cracks = r.cracks(r.at(0.0, {{10, 3 * d}, {15, 3 * d}}), second);
  ASSERT_EQ(cracks.size(), 2u);
  EXPECT_LT(cracks[0].t_close, 0.0);
  EXPECT_EQ(cracks[0].width.size(), 2u);
  EXPECT_DOUBLE_EQ(cracks[1].t_close, 0.001);
}

// The upper block's whole lowest row drops back onto the lower block: the gap moves up a row and
// the crack goes on (its blocks' main sources are still the crack's blocks, though the lower
// block now has the upper one as a source too).
TEST(BlocksAndCracks, ARowDroppingAcrossMovesTheCrackWithoutClosingIt) {
  const CutRows r;
  const double d = r.p.scene.particles.diameter;
  Snapshot second = r.at(0.001, {{10, 3 * d}});
  for (size_t i = 0; i < second.y.size(); ++i)
    if (r.row(i) == 10) second.y[i] = r.lattice.y[i];
  const std::vector<Crack> cracks = r.cracks(r.at(0.0, {{10, 3 * d}}), second);
  ASSERT_EQ(cracks.size(), 1u);
  EXPECT_LT(cracks[0].t_close, 0.0);
  EXPECT_EQ(cracks[0].width.size(), 2u);
}

TEST(BlocksAndCracks, BlockAccelerationsAndTheirProduct) {
  const TwoBlocks p;
  const double d = p.scene.particles.diameter, g = p.scene.gravity, dt = 1e-3;
  BlocksAndCracks obs(every_millisecond(), dt, g, kPileHeight);
  obs.on_sample(p.at(0.0, 3.0 * d), p.context());
  // After dt the lower block falls freely (Gamma = 1), the upper one at half of g (Eq. 8).
  Snapshot s = p.at(dt, 3.0 * d);
  for (size_t i = 0; i < s.vy.size(); ++i) s.vy[i] = p.upper(i) ? -0.5 * g * dt : -g * dt;
  obs.on_sample(s, p.context());
  const BlockAccelerations a = obs.accelerations();
  ASSERT_EQ(a.t, (std::vector<double>{dt}));
  ASSERT_EQ(a.gamma.cols, 2u);
  EXPECT_NEAR(a.gamma.at(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(a.gamma.at(0, 1), 0.5, 1e-12);
  ASSERT_EQ(a.product.size(), 1u);
  EXPECT_NEAR(a.product[0], 0.5, 1e-12);  // Eq. 9: prod Gamma_i
}

TEST(BlocksAndCracks, RejectsNonPositiveRules) {
  CrackSpec spec = every_millisecond();
  spec.bond_gap = 0.0;
  EXPECT_THROW(BlocksAndCracks(spec, 0.01, 9.81, kPileHeight), std::invalid_argument);
  spec = every_millisecond();
  spec.min_gap = 0.0;
  EXPECT_THROW(BlocksAndCracks(spec, 0.01, 9.81, kPileHeight), std::invalid_argument);
  EXPECT_THROW(BlocksAndCracks(every_millisecond(), 0.01, 9.81, 0.0), std::invalid_argument);
}
