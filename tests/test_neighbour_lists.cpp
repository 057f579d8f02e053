#include "fallens/neighbour_lists.hpp"

#include <gtest/gtest.h>

#include <Random123/philox.h>

#include <cmath>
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

// The slot count rests on a packing bound: at the densest packing (a triangular lattice at
// spacing d) with every shell centre anywhere within h of its particle, no particle has more
// than kNeighbourSlots neighbours. Checked over random centre offsets.
TEST(NeighbourLists, DensestPackingFitsTheSlots) {
  const double d = 1.0, h = kShellHalfWidth * d;
  using Rng = r123::Philox4x64;
  const auto uniform = [](uint64_t c, unsigned lane) {
    const Rng::ctr_type r = Rng()(Rng::ctr_type{{c, 0, 0, 0}}, Rng::key_type{{42, 7}});
    return static_cast<double>(r[lane] >> 11) * 0x1.0p-53;
  };
  int most = 0;
  uint64_t counter = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<double> cx, cy;
    for (int row = -4; row <= 4; ++row)
      for (int k = -4; k <= 4; ++k) {
        const double x = (k + 0.5 * (row & 1)) * d, y = row * d * std::sqrt(3.0) / 2.0;
        // The offset pushes each centre by up to h per axis, the worst case outward.
        cx.push_back(x + h * (2.0 * uniform(counter, 0) - 1.0));
        cy.push_back(y + h * (2.0 * uniform(counter, 1) - 1.0));
        ++counter;
      }
    const size_t centre = cx.size() / 2;  // row 0, k = 0
    int n = 0;
    for (size_t j = 0; j < cx.size(); ++j)
      if (j != centre && shells_within(cx[j] - cx[centre], cy[j] - cy[centre], h, d)) ++n;
    most = std::max(most, n);
  }
  EXPECT_LE(most, kNeighbourSlots);
  EXPECT_GE(most, 6);  // the six touching neighbours are always in
}
