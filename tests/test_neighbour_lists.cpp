#include "fallens/neighbour_lists.hpp"

#include <gtest/gtest.h>

#include <Random123/philox.h>

#include <cmath>
#include <utility>
#include <vector>

using namespace fallens;

TEST(ShellsWithin, GapBetweenSquaresAgainstSigma) {
  const double h = 0.2, sigma = 1.0;
  EXPECT_TRUE(shells_within(1.4, 0.0, h, sigma));     // side by side: gap 1.4 - 0.4 = 1.0
  EXPECT_FALSE(shells_within(1.4001, 0.0, h, sigma));
  EXPECT_TRUE(shells_within(0.0, -1.4, h, sigma));
  // Corner to corner: gaps 0.6 and 0.8 per axis, 0.6^2 + 0.8^2 = 1.
  EXPECT_TRUE(shells_within(1.0, 1.2, h, sigma));
  EXPECT_FALSE(shells_within(1.0, 1.2001, h, sigma));
  EXPECT_TRUE(shells_within(0.1, -0.3, h, sigma));  // overlapping squares: no gap at all
}

TEST(NeighbourLists, LinksAreSymmetricAndUnlinkingClearsBothSides) {
  NeighbourLists lists(4);
  ASSERT_TRUE(lists.link(0, 1));
  ASSERT_TRUE(lists.link(0, 2));
  ASSERT_TRUE(lists.link(3, 2));
  EXPECT_EQ(lists.count(0), 2);
  EXPECT_EQ(lists.count(2), 2);
  lists.unlink_all(0);
  EXPECT_EQ(lists.count(0), 0);
  EXPECT_EQ(lists.count(1), 0);
  ASSERT_EQ(lists.count(2), 1);
  EXPECT_EQ(lists.ids(2)[0], 3);
}

TEST(NeighbourLists, FullListRefusesALink) {
  NeighbourLists lists(kNeighbourSlots + 2);
  for (int32_t j = 1; j <= kNeighbourSlots; ++j) ASSERT_TRUE(lists.link(0, j));
  EXPECT_FALSE(lists.link(0, kNeighbourSlots + 1));
  EXPECT_EQ(lists.count(kNeighbourSlots + 1), 0);  // nothing half-linked
}

namespace {

// Particles of the densest packing, a triangular lattice at spacing d (9 rows of 9), each with
// its shell centre moved by shift(x, y) from the particle at (x, y) (the central particle, row 0
// and k = 0, included): how many shells come within sigma = d of the central one.
template <class Shift>
int neighbours_of_the_centre(double h, double d, Shift shift) {
  std::vector<double> cx, cy;
  for (int row = -4; row <= 4; ++row)
    for (int k = -4; k <= 4; ++k) {
      const double x = (k + 0.5 * (row & 1)) * d, y = row * d * std::sqrt(3.0) / 2.0;
      const auto [sx, sy] = shift(x, y);
      cx.push_back(x + sx);
      cy.push_back(y + sy);
    }
  const size_t centre = cx.size() / 2;
  int n = 0;
  for (size_t j = 0; j < cx.size(); ++j)
    if (j != centre && shells_within(cx[j] - cx[centre], cy[j] - cy[centre], h, d)) ++n;
  return n;
}

}  // namespace

// The slot count rests on a packing bound: at the densest packing with every shell centre
// anywhere within h of its particle, no particle has more than kNeighbourSlots neighbours.
// Checked over random centre offsets; the six touching neighbours are always in, since their
// shells' gap per axis is at most the particles' own.
TEST(NeighbourLists, DensestPackingFitsTheSlots) {
  const double d = 1.0, h = kShellHalfWidth * d;
  using Rng = r123::Philox4x64;
  const auto uniform = [](uint64_t c, unsigned lane) {
    const Rng::ctr_type r = Rng()(Rng::ctr_type{{c, 0, 0, 0}}, Rng::key_type{{42, 7}});
    return static_cast<double>(r[lane] >> 11) * 0x1.0p-53;
  };
  uint64_t counter = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = neighbours_of_the_centre(h, d, [&](double, double) {
      const std::pair<double, double> shift{h * (2.0 * uniform(counter, 0) - 1.0),
                                            h * (2.0 * uniform(counter, 1) - 1.0)};
      ++counter;
      return shift;
    });
    ASSERT_LE(n, kNeighbourSlots) << "trial " << trial;
    ASSERT_GE(n, 6) << "trial " << trial;
  }
}

// The same lattice with the shells placed to gain neighbours: the central shell at the corner
// (h, h) of its range and every other shell moved by h per axis towards it. Per axis the gap
// is the particles' distance less 2h (the half-widths), h (the neighbour's move) and +-h (the
// central shell's, towards or away): besides the six touching neighbours, the two at
// (1.5, +-0.866) d get in (gaps 1.5 - 4h = 0.82 and 0.866 - 4h = 0.186 or 0.866 - 2h = 0.526:
// 0.82^2 + 0.186^2 = 0.707, 0.82^2 + 0.526^2 = 0.949); those at (2, 0) d (gap 2 - 4h = 1.32),
// (-1.5, +-0.866) d (gap 1.5 - 2h = 1.16 along x) and the rows at +-1.732 d (gap at least
// 1.732 - 4h = 1.05 along y) stay out: 8, well within the slots.
TEST(NeighbourLists, DensestPackingWithShellsMovedInwardFitsTheSlots) {
  const double d = 1.0, h = kShellHalfWidth * d;
  const auto towards = [h](double from, double to) { return from < to ? h : from > to ? -h : 0.0; };
  const int n = neighbours_of_the_centre(h, d, [&](double x, double y) {
    if (x == 0.0 && y == 0.0) return std::pair{h, h};
    return std::pair{towards(x, h), towards(y, h)};
  });
  EXPECT_EQ(n, 8);
  EXPECT_LE(n, kNeighbourSlots);
}
