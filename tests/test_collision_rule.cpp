#include "fallens/collision_rule.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace fallens;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
const ContactBody kWall{0.0, 0.0, 0.0, 0.0, kInf};

double inertia(const ContactBody& b) { return kInertiaFactor * b.mass * b.radius * b.radius; }

double energy(const ContactBody& b) {
  return 0.5 * b.mass * (b.vx * b.vx + b.vy * b.vy) + 0.5 * inertia(b) * b.w * b.w;
}

// Applies Eq. (1) to both bodies.
void apply(const Impulse& dp, ContactBody& b1, ContactBody& b2) {
  b1.vx += dp.px / b1.mass;
  b1.vy += dp.py / b1.mass;
  b1.w += spin_change(dp, b1.radius, inertia(b1));
  if (std::isfinite(b2.mass)) {
    b2.vx -= dp.px / b2.mass;
    b2.vy -= dp.py / b2.mass;
    b2.w += spin_change(dp, b2.radius, inertia(b2));
  }
}

// The contact velocity v_c = v_1 - v_2 - (a_1 w_1 + a_2 w_2) (z x n) along n and along t = z x n.
double normal_contact_velocity(double nx, double ny, const ContactBody& b1, const ContactBody& b2) {
  return (b1.vx - b2.vx) * nx + (b1.vy - b2.vy) * ny;
}

double tangential_contact_velocity(double nx, double ny, const ContactBody& b1, const ContactBody& b2) {
  const double spin = b1.radius * b1.w + b2.radius * b2.w;
  const double tx = -ny, ty = nx;
  return (b1.vx - b2.vx - spin * tx) * tx + (b1.vy - b2.vy - spin * ty) * ty;
}

struct Draw {
  double nx, ny;
  ContactBody b1, b2;
  ContactCoefficients c;
};

// A random collision: any coefficients, masses m in [0.1, 10.1], radii in [0.2, 1], velocities
// and spins, and a random normal, turned round where the bodies would separate so that every
// draw is an approaching contact. `wall` makes body 2 a wall.
Draw random_collision(std::mt19937_64& rng, bool wall) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  const auto body = [&] {
    const double vx = u(rng), vy = u(rng), w = 10.0 * u(rng);
    const double radius = 0.2 + 0.8 * unit(rng);
    return ContactBody{vx, vy, w, radius, 0.1 + 10.0 * unit(rng)};
  };
  Draw d;
  d.c = {unit(rng), 3.0 * unit(rng), u(rng)};
  const double ang = M_PI * u(rng);
  d.nx = std::cos(ang);
  d.ny = std::sin(ang);
  d.b1 = body();
  d.b2 = wall ? kWall : body();
  if (normal_contact_velocity(d.nx, d.ny, d.b1, d.b2) > 0.0) {
    d.nx = -d.nx;
    d.ny = -d.ny;
  }
  return d;
}
}  // namespace

TEST(CollisionRule, HeadOnPairLeavesWithEpsTimesApproachSpeed) {
  ContactBody b1{-1.0, 0.0, 0.0, 0.5, 1.0}, b2{0.5, 0.0, 0.0, 0.5, 1.0};
  const ContactCoefficients c{0.7, 0.5, 0.2};
  const Impulse dp = collision_impulse(1.0, 0.0, b1, b2, c);
  // m_12 (1 + eps) |v_n| = 0.5 * 1.7 * 1.5.
  EXPECT_NEAR(dp.px, 0.5 * 1.7 * 1.5, 1e-15);
  EXPECT_EQ(dp.py, 0.0);
  apply(dp, b1, b2);
  EXPECT_NEAR(b1.vx - b2.vx, 0.7 * 1.5, 1e-15);
  EXPECT_EQ(b1.w, 0.0);
  EXPECT_EQ(b2.w, 0.0);
}

TEST(CollisionRule, ObliquePairSticksWithHandComputedImpulse) {
  // n = x, v_c = (-1, 0.2): v_n = -1, v_t = 0.2. beta = min(0.3, -1 + 0.5*1.5*3.5/0.2) = 0.3.
  ContactBody b1{-1.0, 0.2, 0.0, 1.0, 1.0}, b2{0.0, 0.0, 0.0, 1.0, 1.0};
  const ContactCoefficients c{0.5, 0.5, 0.3};
  const Impulse dp = collision_impulse(1.0, 0.0, b1, b2, c);
  EXPECT_NEAR(dp.beta, 0.3, 1e-15);
  EXPECT_NEAR(dp.px, 0.75, 1e-15);                          // m_12 (1+eps) |v_n| = 0.5*1.5*1
  EXPECT_NEAR(dp.py, -2.0 / 7.0 * 0.5 * 1.3 * 0.2, 1e-15);  // -2/7 m_12 (1+beta) v_t
  apply(dp, b1, b2);
  // Sticking: the tangential contact velocity is reversed and scaled by beta_0.
  EXPECT_NEAR(tangential_contact_velocity(1.0, 0.0, b1, b2), -0.3 * 0.2, 1e-15);
}

TEST(CollisionRule, ObliquePairSlidesAtTheCoulombLimit) {
  ContactBody b1{-1.0, 0.2, 0.0, 1.0, 1.0}, b2{0.0, 0.0, 0.0, 1.0, 1.0};
  const ContactCoefficients c{0.5, 0.01, 0.3};
  const Impulse dp = collision_impulse(1.0, 0.0, b1, b2, c);
  EXPECT_NEAR(dp.beta, -1.0 + 0.01 * 1.5 * 3.5 / 0.2, 1e-15);  // -0.7375
  EXPECT_NEAR(dp.px, 0.75, 1e-15);
  EXPECT_NEAR(dp.py, -0.01 * 0.75, 1e-15);  // |Delta P_t| = mu |Delta P_n|
}

TEST(CollisionRule, WallStickingAndSlidingWithInfiniteMass) {
  // Left wall: n = +x from the contact to the centre; m_12 = m_1 = 1. v_c = (-1, 0.2) (no spin):
  // v_n = -1, v_t = 0.2.
  const ContactBody b{-1.0, 0.2, 0.0, 1.0, 1.0};
  const Impulse stick = collision_impulse(1.0, 0.0, b, kWall, {0.5, 0.5, 0.3});
  EXPECT_NEAR(stick.px, 1.5, 1e-15);
  EXPECT_NEAR(stick.py, -2.0 / 7.0 * 1.3 * 0.2, 1e-15);
  // mu = 0.01: beta = min(0.3, -1 + 0.01 * 1.5 * 3.5 * 1 / 0.2) = -0.7375, the Coulomb limit, and
  // Delta P_t = -2/7 * 0.2625 * 0.2 = -0.015 = -mu Delta P_n.
  const Impulse slide = collision_impulse(1.0, 0.0, b, kWall, {0.5, 0.01, 0.3});
  EXPECT_NEAR(slide.beta, -0.7375, 1e-15);
  EXPECT_NEAR(slide.px, 1.5, 1e-15);
  EXPECT_NEAR(slide.py, -0.01 * 1.5, 1e-15);
  ContactBody after = b, wall = kWall;
  apply(stick, after, wall);
  EXPECT_NEAR(after.vx, 0.5, 1e-15);  // eps times the approach speed
  EXPECT_NEAR(tangential_contact_velocity(1.0, 0.0, after, kWall), -0.3 * 0.2, 1e-15);
}

TEST(CollisionRule, HeadOnWallCollisionHasNoTangentialImpulse) {
  // m = 2 at v = (-1, 0) without spin into the left wall (n = +x): v_t = 0, so beta = beta_0
  // and Delta P = m (1 + eps) |v_n| n = 2 * 1.6 * 1 = 3.2 along x, nothing along the wall.
  ContactBody b{-1.0, 0.0, 0.0, 0.5, 2.0}, wall = kWall;
  const Impulse dp = collision_impulse(1.0, 0.0, b, wall, {0.6, 0.5, 0.3});
  EXPECT_EQ(dp.beta, 0.3);
  EXPECT_NEAR(dp.px, 3.2, 1e-15);
  EXPECT_NEAR(dp.normal, 3.2, 1e-15);
  EXPECT_EQ(dp.py, 0.0);
  apply(dp, b, wall);
  EXPECT_NEAR(b.vx, 0.6, 1e-15);  // eps times the approach speed
  EXPECT_EQ(b.vy, 0.0);
  EXPECT_EQ(b.w, 0.0);
}

TEST(CollisionRule, PairConservesAngularMomentumAndReversesTheContactVelocity) {
  // About a fixed origin, L = sum m (r x v) + I w is conserved: body 2 at r_2, body 1 at
  // r_1 = r_2 + (a_1 + a_2) n, each receiving its Delta P at the contact point (Eq. 1), so the
  // orbital change (r_1 - r_2) x Delta P must cancel the library's spin changes (Eq. 1b, 1d).
  // Linear momentum needs no check here: the rule returns one Delta P that the partners receive
  // with opposite signs. The contact velocity leaves as -eps v_n and -beta v_t with the beta the
  // rule reports (the definition behind Eq. 2), within the Coulomb cone.
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 100000; ++k) {
    const Draw d = random_collision(rng, false);
    ContactBody b1 = d.b1, b2 = d.b2;
    const double x2 = 5.0 * u(rng), y2 = 5.0 * u(rng);
    const double x1 = x2 + (b1.radius + b2.radius) * d.nx, y1 = y2 + (b1.radius + b2.radius) * d.ny;
    const auto angular_momentum = [&](double& scale) {
      const double terms[4] = {b1.mass * (x1 * b1.vy - y1 * b1.vx), b2.mass * (x2 * b2.vy - y2 * b2.vx),
                               inertia(b1) * b1.w, inertia(b2) * b2.w};
      scale = std::fabs(terms[0]) + std::fabs(terms[1]) + std::fabs(terms[2]) + std::fabs(terms[3]);
      return terms[0] + terms[1] + terms[2] + terms[3];
    };
    double scale0, scale1;
    const double l0 = angular_momentum(scale0);
    const double vn0 = normal_contact_velocity(d.nx, d.ny, b1, b2);
    const double vt0 = tangential_contact_velocity(d.nx, d.ny, b1, b2);
    const Impulse dp = collision_impulse(d.nx, d.ny, b1, b2, d.c);
    apply(dp, b1, b2);
    const double l1 = angular_momentum(scale1);
    ASSERT_NEAR(l1, l0, 1e-13 * std::max(scale0, scale1)) << "collision " << k;
    const double v_scale = 1e-13 * (1.0 + std::fabs(vn0) + std::fabs(vt0));
    ASSERT_NEAR(normal_contact_velocity(d.nx, d.ny, b1, b2), -d.c.eps * vn0, v_scale) << "collision " << k;
    ASSERT_NEAR(tangential_contact_velocity(d.nx, d.ny, b1, b2), -dp.beta * vt0, v_scale) << "collision " << k;
    ASSERT_GE(dp.beta, -1.0) << "collision " << k;
    ASSERT_LE(dp.beta, d.c.beta0) << "collision " << k;
    const double pt = std::fabs(-d.ny * dp.px + d.nx * dp.py);
    ASSERT_LE(pt, d.c.mu * dp.normal * (1.0 + 1e-12) + 1e-15) << "collision " << k;
  }
}

TEST(CollisionRule, EnergyNeverRisesOverRandomCollisions) {
  std::mt19937_64 rng(12345);
  int checked = 0;
  for (int k = 0; k < 100000; ++k) {
    const Draw d = random_collision(rng, k % 4 == 0);
    ContactBody b1 = d.b1, b2 = d.b2;
    checked += normal_contact_velocity(d.nx, d.ny, b1, b2) < 0.0;  // the draw collides
    const double e0 = energy(b1) + (std::isfinite(b2.mass) ? energy(b2) : 0.0);
    apply(collision_impulse(d.nx, d.ny, b1, b2, d.c), b1, b2);
    const double e1 = energy(b1) + (std::isfinite(b2.mass) ? energy(b2) : 0.0);
    ASSERT_LE(e1, e0 * (1.0 + 1e-13)) << "collision " << k;
  }
  EXPECT_EQ(checked, 100000);
}

TEST(CollisionRule, SmoothContactsLeaveSpinUntouched) {
  // mu = 0 or beta_0 = -1 makes beta = -1, so Delta P = Delta P_n n and n x Delta P = 0. With
  // n = x only the n_x Delta P_y term of Eq. (1b) is tested; n = (0.6, 0.8) tests n_y Delta P_x
  // too. There v_1 - v_2 = (-1.2, -0.8), v_n = -0.72 - 0.64 = -1.36 (v_t = 0.48 - 1 = -0.52
  // with the spins), Delta P = 0.5 * 1.9 * 1.36 n = 1.292 n = (0.7752, 1.0336).
  struct Case {
    double nx, ny;
    ContactBody b1, b2;
    double px, py;
  };
  const Case cases[] = {
      {1.0, 0.0, {-1.0, 0.7, 3.0, 0.5, 1.0}, {0.2, -0.1, -1.0, 0.5, 1.0}, 0.5 * 1.9 * 1.2, 0.0},
      {0.6, 0.8, {-1.0, -0.5, 3.0, 0.5, 1.0}, {0.2, 0.3, -1.0, 0.5, 1.0}, 0.7752, 1.0336},
  };
  for (const Case& k : cases) {
    for (const ContactCoefficients c : {ContactCoefficients{0.9, 0.0, 0.5}, ContactCoefficients{0.9, 2.0, -1.0}}) {
      ContactBody b1 = k.b1, b2 = k.b2;
      const Impulse dp = collision_impulse(k.nx, k.ny, b1, b2, c);
      EXPECT_EQ(dp.beta, -1.0);
      EXPECT_NEAR(dp.px, k.px, 1e-15);
      EXPECT_NEAR(dp.py, k.py, 1e-15);
      apply(dp, b1, b2);
      EXPECT_EQ(b1.w, 3.0);
      EXPECT_EQ(b2.w, -1.0);
    }
  }
  // Exactly untouched for any normal, not only where n_x p_y and n_y p_x happen to round alike
  // (from the impulse's components, 1e-16 spins came out for a third of the normals).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int touched = 0;
  for (int k = 0; k < 10000; ++k) {
    const double angle = 3.2 * u(rng), nx = std::cos(angle), ny = std::sin(angle);
    ContactBody b1{u(rng), u(rng), 5.0 * u(rng), 0.5, 1.0}, b2{u(rng), u(rng), 5.0 * u(rng), 0.5, 2.0};
    const double w1 = b1.w, w2 = b2.w;
    apply(collision_impulse(nx, ny, b1, b2, {0.9, 1.0, -1.0}), b1, b2);
    touched += b1.w != w1 || b2.w != w2;
  }
  EXPECT_EQ(touched, 0);
}

TEST(CollisionRule, ZeroTangentialVelocityUsesBeta0WithoutDividing) {
  const ContactBody b1{-1.0, 0.0, 0.0, 0.5, 1.0}, b2{0.0, 0.0, 0.0, 0.5, 1.0};
  const Impulse dp = collision_impulse(1.0, 0.0, b1, b2, {0.9, 0.5, 0.4});
  EXPECT_EQ(dp.beta, 0.4);
  EXPECT_TRUE(std::isfinite(dp.px));
}

TEST(CollisionRule, SmoothRuleEqualsFullRuleWithoutFriction) {
  const ContactBody b1{-1.0, 0.3, 0.0, 0.5, 1.0}, b2{0.4, -0.2, 0.0, 0.5, 1.0};
  const double nx = 0.8, ny = 0.6;
  const Impulse full = collision_impulse(nx, ny, b1, b2, {0.6, 0.0, 0.2});
  const Impulse smooth = smooth_collision_impulse(nx, ny, b1, b2, 0.6);
  EXPECT_NEAR(full.px, smooth.px, 1e-15);
  EXPECT_NEAR(full.py, smooth.py, 1e-15);
}
