#include "fallens/predictors.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace fallens;

TEST(PairContact, HeadOnApproachMatchesClosedForm) {
  // Centres 3 apart along x, closing at 2 per unit time, sigma = 1: contact after (3 - 1)/2.
  EXPECT_DOUBLE_EQ(time_to_pair_contact(3.0, 0.0, -2.0, 0.0, 1.0), 1.0);
}

TEST(PairContact, ObliqueApproachMatchesQuadratic) {
  const double rx = 2.0, ry = 0.5, vx = -1.0, vy = 0.1, sigma = 1.0;
  const double t = time_to_pair_contact(rx, ry, vx, vy, sigma);
  const double x = rx + vx * t, y = ry + vy * t;
  EXPECT_NEAR(std::hypot(x, y), sigma, 1e-14);
  // The earlier root of v^2 t^2 + 2 b t + c = 0, computed the textbook way for comparison.
  const double a = vx * vx + vy * vy, b = rx * vx + ry * vy, c = rx * rx + ry * ry - 1.0;
  EXPECT_NEAR(t, (-b - std::sqrt(b * b - a * c)) / a, 1e-13);
}

TEST(PairContact, SeparatingOrMissingPairsNeverMeet) {
  EXPECT_EQ(time_to_pair_contact(3.0, 0.0, 1.0, 0.0, 1.0), kNever);   // receding
  EXPECT_EQ(time_to_pair_contact(3.0, 2.0, -1.0, 0.0, 1.0), kNever);  // passes at distance 2
}

TEST(PairContact, TouchingPairCollidesNowOnlyIfApproaching) {
  EXPECT_EQ(time_to_pair_contact(1.0, 0.0, -1.0, 0.0, 1.0), 0.0);
  EXPECT_EQ(time_to_pair_contact(1.0 - 1e-15, 0.0, -1.0, 0.0, 1.0), 0.0);  // overlap by round-off
  EXPECT_EQ(time_to_pair_contact(1.0 - 1e-15, 0.0, 1.0, 0.0, 1.0), kNever);
}

TEST(PairContact, NearlyTouchingPairIsAccurateToRoundOffOfSigma) {
  // Gap 1e-12 sigma closing at unit speed: r^2 - sigma^2 carries an absolute round-off of a few
  // ulp of sigma^2, so the contact time is exact to a few ulp of sigma / v, never worse.
  const double r = 1.0 + 1e-12;
  const double gap = r - 1.0;  // the gap actually represented (exact by Sterbenz)
  const double t = time_to_pair_contact(r, 0.0, -1.0, 0.0, 1.0);
  EXPECT_NEAR(t, gap, 4e-16);
  EXPECT_GT(t, 0.0);
}

TEST(Plane, LinearApproach) {
  EXPECT_DOUBLE_EQ(time_to_plane(0.5, 0.25), 2.0);
  EXPECT_EQ(time_to_plane(0.5, -0.25), kNever);
  EXPECT_EQ(time_to_plane(-1e-16, 1.0), 0.0);
  EXPECT_EQ(time_to_plane(0.5, 0.0), kNever);  // at rest, as the sideways search asks for vx = 0
  // A NaN speed (a broken state, which the watchdog names) must not read as touching now.
  EXPECT_EQ(time_to_plane(-1e-16, std::nan("")), kNever);
}

TEST(Floor, FreeFallFromRest) {
  // y = h - g t^2/2 reaches 0 at sqrt(2 h / g).
  const double g = 9.81, h = 0.2;
  EXPECT_NEAR(time_to_floor(h, 0.0, g, 0.0), std::sqrt(2 * h / g), 1e-15);
}

TEST(Floor, ThrownUpAndDownMatchClosedForm) {
  const double g = 9.81, h = 0.1;
  for (double vy : {-3.0, -1e-3, 0.0, 1e-3, 3.0}) {
    const double t = time_to_floor(h, vy, g, 0.0);
    EXPECT_NEAR(h + vy * t - 0.5 * g * t * t, 0.0, 1e-15) << vy;
    EXPECT_NEAR(t, (vy + std::sqrt(vy * vy + 2 * g * h)) / g, 1e-14) << vy;
  }
}

TEST(Floor, TouchingBallLeavesAndReturns) {
  EXPECT_EQ(time_to_floor(0.0, -1.0, 9.81, 0.0), 0.0);
  EXPECT_NEAR(time_to_floor(0.0, 1.0, 9.81, 0.0), 2.0 / 9.81, 1e-15);
  EXPECT_NEAR(time_to_floor(-1e-17, 1.0, 9.81, 0.0), 2.0 / 9.81, 1e-15);  // below by round-off
}

TEST(Floor, WithoutGravityIsLinear) {
  EXPECT_DOUBLE_EQ(time_to_floor(1.0, -0.5, 0.0, 0.0), 2.0);
  EXPECT_EQ(time_to_floor(1.0, 0.5, 0.0, 0.0), kNever);
}

TEST(Ceiling, RisesOrFallsShort) {
  const double g = 9.81;
  // Apex at v^2/(2g) = 0.051 for v = 1: a ceiling at 0.05 is reached, 0.06 is not.
  const double t = time_to_ceiling(0.0, 1.0, g, 0.05);
  EXPECT_NEAR(t - 0.5 * g * t * t, 0.05, 1e-15);
  EXPECT_LT(t, 1.0 / g);  // on the way up
  EXPECT_EQ(time_to_ceiling(0.0, 1.0, g, 0.06), kNever);
  EXPECT_EQ(time_to_ceiling(0.0, -1.0, g, 0.01), kNever);
}
