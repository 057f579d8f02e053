// Continuum model of paper section III (Eqs. 3, 6-9) and the fits of K mu_w.
#include "fallens/continuum_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace fallens {
namespace {

// The paper's simulation geometry: d = 1.5 mm, L = 20.2 d, S0 = 3.96, and K mu_w = 0.12.
constexpr double d = 1.5e-3, L = 20.2 * d, S0 = 3.96, h0 = S0 * L, K = 0.12, g = 9.81;
constexpr double rho0_g = 1.7e3 * g;  // linear density times g, any positive value will do

TEST(JanssenPressure, VanishesAtTheTop) {
  EXPECT_EQ(janssen_pressure(h0, h0, L, K, rho0_g), 0.0);
}

TEST(JanssenPressure, IsHydrostaticJustBelowTheTop) {
  // P(h0 - s) = rho0 g s (1 - s/(2 zeta) + ...); s/zeta = 1e-5 here.
  const double s = 1e-5 * vault_range(L, K);
  EXPECT_NEAR(janssen_pressure(h0 - s, h0, L, K, rho0_g) / (rho0_g * s), 1.0, 1e-5);
}

TEST(JanssenPressure, SaturatesDeepDown) {
  const double p_max = rho0_g * L / (2.0 * K);  // Eq. 3 at h0 - h >> zeta
  const double deep = h0 - 40.0 * vault_range(L, K);
  EXPECT_NEAR(janssen_pressure(deep, h0, L, K, rho0_g) / p_max, 1.0, 1e-12);
  // At one vault range below the top the pile carries 1 - 1/e of the saturation value.
  EXPECT_NEAR(janssen_pressure(h0 - vault_range(L, K), h0, L, K, rho0_g) / p_max,
              1.0 - std::exp(-1.0), 1e-12);
}

TEST(JanssenPressure, FrictionlessLimitIsHydrostatic) {
  EXPECT_TRUE(std::isinf(vault_range(L, 0.0)));
  EXPECT_NEAR(janssen_pressure(0.0, h0, L, 0.0, rho0_g), rho0_g * h0, 1e-12 * rho0_g * h0);
}

TEST(ReducedAcceleration, IsOneAtTheTopAndGamma0AtTheBottom) {
  const double zeta = vault_range(L, K);
  EXPECT_DOUBLE_EQ(reduced_acceleration(h0, h0, zeta), 1.0);
  // Eq. 7, first form: Gamma(0) = exp(-h0/zeta) = exp(-2 S0 K mu_w) with zeta = L/(2 K mu_w).
  EXPECT_NEAR(reduced_acceleration(0.0, h0, zeta), std::exp(-2.0 * S0 * K), 1e-14);
  // Eq. 6 grows with height: the bottom slice is the slowest.
  EXPECT_LT(reduced_acceleration(0.3 * h0, h0, zeta), reduced_acceleration(0.6 * h0, h0, zeta));
}

TEST(Gamma0, MatchesPrintedEq7AndPinsTheFactorTwo) {
  EXPECT_NEAR(gamma0(S0, K), 0.62176069189059902, 1e-15);  // exp(-0.4752)
  // The printed Eq. 7 equals Eq. 6 at h = 0 only with K mu_w halved in zeta (see the header).
  EXPECT_NEAR(reduced_acceleration(0.0, h0, vault_range(L, K / 2.0)), gamma0(S0, K), 1e-14);
}

TEST(TwoBlocks, ProductIsGamma0ForEveryCrackHeight) {
  const double zeta = vault_range(L, K);
  const double g0 = reduced_acceleration(0.0, h0, zeta);
  for (const double frac : {0.05, 0.25, 0.5, 0.7, 0.95}) {
    const double h_d = frac * h0;
    const auto [above, below] = two_block_accelerations(h_d, h0, zeta);
    // Each block falls like a compact pile of its own height (Eq. 6 at its bottom).
    EXPECT_NEAR(above, reduced_acceleration(0.0, h0 - h_d, zeta), 1e-14) << frac;
    EXPECT_NEAR(below, reduced_acceleration(0.0, h_d, zeta), 1e-14) << frac;
    const std::vector<double> blocks{above, below};
    EXPECT_NEAR(product_law_residual(blocks, g0), 0.0, 1e-14) << frac;  // Eq. 9
  }
}

TEST(TwoBlocks, ProductLawHoldsAfterRepeatedCracks) {
  // Crack at 0.2 h0, then the upper block cracks 0.3 h0 above its own bottom: three blocks.
  const double zeta = vault_range(L, K);
  const auto first = two_block_accelerations(0.2 * h0, h0, zeta);
  const auto second = two_block_accelerations(0.3 * h0, 0.8 * h0, zeta);
  const std::vector<double> blocks{first.below, second.below, second.above};
  EXPECT_NEAR(product_law_residual(blocks, reduced_acceleration(0.0, h0, zeta)), 0.0, 1e-14);
}

TEST(TwoBlocks, ResidualMeasuresTheViolation) {
  const std::vector<double> blocks{0.9, 0.8};
  EXPECT_NEAR(product_law_residual(blocks, 0.72), 0.0, 1e-15);
  EXPECT_NEAR(product_law_residual(blocks, 0.6), 0.2, 1e-15);
}

TEST(CrackStability, OnlyTheLowerHalfIsStable) {
  EXPECT_TRUE(crack_is_stable(0.3 * h0, h0));
  EXPECT_FALSE(crack_is_stable(0.7 * h0, h0));
  // The criterion is Gamma_B > Gamma_A of Eq. 8.
  const double zeta = vault_range(L, K);
  for (const double frac : {0.01, 0.2, 0.45, 0.55, 0.8, 0.99}) {
    const auto a = two_block_accelerations(frac * h0, h0, zeta);
    EXPECT_EQ(crack_is_stable(frac * h0, h0), a.below > a.above) << frac;
  }
}

// A synthetic top-of-pile trajectory sampled every millisecond, with deterministic pseudo-noise
// of amplitude 20 um (rms 14 um, about d/100): the golden angle makes sin(i phi) look random.
struct Trajectory {
  std::vector<double> t, h;
};
constexpr double noise_amplitude = 2e-5, gamma_true = 0.62176069189059902;  // gamma0(S0, K)
Trajectory fall(double v0, int first, int last) {
  Trajectory tr;
  for (int i = first; i <= last; ++i) {
    const double t = 1e-3 * i;
    tr.t.push_back(t);
    tr.h.push_back(h0 + v0 * t - 0.5 * gamma_true * g * t * t +
                   noise_amplitude * std::sin(2.399963229728653 * i));
  }
  return tr;
}

TEST(FitFall, RecoversGammaAndKMuW) {
  const Trajectory tr = fall(0.01, 0, 100);  // 0.1 s, a drop of 3 cm
  const FallFit f = fit_fall(tr.t, tr.h, g, S0, std::numeric_limits<double>::infinity());
  EXPECT_EQ(f.points, 101);
  EXPECT_NEAR(f.gamma, gamma_true, 1e-3);
  EXPECT_GT(f.gamma_stderr, 1e-5);
  EXPECT_LT(f.gamma_stderr, 1e-3);
  EXPECT_LT(std::abs(f.gamma - gamma_true), 4.0 * f.gamma_stderr);
  EXPECT_NEAR(f.K_mu_w, K, 5e-4);
  EXPECT_NEAR(f.K_mu_w_stderr, f.gamma_stderr / (f.gamma * S0), 1e-15);
  EXPECT_NEAR(f.h_top0, h0, 2e-5);
  EXPECT_NEAR(f.v0, 0.01, 1e-3);
  EXPECT_NEAR(f.rms_residual, noise_amplitude / std::sqrt(2.0), 0.15 * noise_amplitude);
}

TEST(FitFall, ExactTrajectoryIsFittedToRoundOff) {
  std::vector<double> t, h;
  for (int i = 0; i <= 50; ++i) {
    t.push_back(2e-3 * i);
    h.push_back(h0 - 0.5 * gamma_true * g * t.back() * t.back());
  }
  const FallFit f = fit_fall(t, h, g, S0, 1.0);
  EXPECT_NEAR(f.gamma, gamma_true, 1e-10);
  EXPECT_NEAR(f.K_mu_w, K, 1e-10);
  EXPECT_NEAR(f.v0, 0.0, 1e-10);
}

TEST(FitFall, IgnoresPointsOutsideZeroToTMax) {
  const Trajectory clean = fall(0.01, 0, 100);
  Trajectory dirty = fall(0.01, -10, 200);
  for (std::size_t i = 0; i < dirty.t.size(); ++i) {
    if (dirty.t[i] < 0.0) dirty.h[i] -= 1.0;     // before the piston left: a metre off
    if (dirty.t[i] > 0.1005) dirty.h[i] += 1.0;  // after the first crack: a metre off
  }
  const double t_max = 0.1005;  // first crack
  const FallFit ref = fit_fall(clean.t, clean.h, g, S0, t_max);
  const FallFit f = fit_fall(dirty.t, dirty.h, g, S0, t_max);
  EXPECT_EQ(f.points, 101);
  EXPECT_DOUBLE_EQ(f.gamma, ref.gamma);
  EXPECT_DOUBLE_EQ(f.gamma_stderr, ref.gamma_stderr);
  EXPECT_DOUBLE_EQ(f.K_mu_w, ref.K_mu_w);
  EXPECT_NEAR(f.gamma, gamma_true, 1e-3);
  // The same data without the cut are fitted far off, so the cut is what saved the fit above.
  const FallFit all = fit_fall(dirty.t, dirty.h, g, S0, std::numeric_limits<double>::infinity());
  EXPECT_EQ(all.points, 201);
  EXPECT_GT(std::abs(all.gamma - gamma_true), 0.1);  // 100 times the tolerance above
  EXPECT_GT(all.rms_residual, 0.1);                   // metres, against 14 um
}

// Standard errors by hand: h = 1 + 0.2 t - 0.3 t^2 + e on t = 0, 1, 2, 3 with g = 1, where
// e = d (-1, 3, -3, 1) is orthogonal to 1, t and t^2, so Gamma = 0.6 exactly and the residual
// sum is 20 d^2. With v0 fitted (p = 3, n - p = 1), [(A^T A)^-1] for Gamma is exactly 1:
// gamma_stderr = d sqrt(20) (n - 2 would give d sqrt(10)). With v0 = 0.2 known (p = 2) it is
// 4/49: gamma_stderr = sqrt(20 d^2 / 2 * 4 / 49) = d sqrt(40) / 7.
TEST(FitFall, StandardErrorsByHand) {
  const double d = 0.01, e[4] = {-d, 3 * d, -3 * d, d}, unit_g = 1.0;
  std::vector<double> t, h;
  for (int i = 0; i < 4; ++i) {
    t.push_back(i);
    h.push_back(1.0 + 0.2 * i - 0.3 * i * i + e[i]);
  }
  const double inf = std::numeric_limits<double>::infinity();
  const FallFit free_v0 = fit_fall(t, h, unit_g, S0, inf);
  EXPECT_EQ(free_v0.points, 4);
  EXPECT_NEAR(free_v0.gamma, 0.6, 1e-13);
  EXPECT_NEAR(free_v0.v0, 0.2, 1e-13);
  EXPECT_NEAR(free_v0.gamma_stderr, d * std::sqrt(20.0), 1e-13);
  EXPECT_NEAR(free_v0.K_mu_w_stderr, free_v0.gamma_stderr / (0.6 * S0), 1e-13);
  EXPECT_NEAR(free_v0.rms_residual, d * std::sqrt(5.0), 1e-13);
  const FallFit known_v0 = fit_fall(t, h, unit_g, S0, inf, 0.2);
  EXPECT_NEAR(known_v0.gamma, 0.6, 1e-13);
  EXPECT_NEAR(known_v0.gamma_stderr, d * std::sqrt(40.0) / 7.0, 1e-13);
  // t_max on a sample keeps it: [0, t_max] is closed. Without t = 3 three points are too few.
  t.push_back(4.0);
  h.push_back(-100.0);  // a crack's jump, after t_max
  const FallFit cut = fit_fall(t, h, unit_g, S0, 3.0);
  EXPECT_EQ(cut.points, 4);
  EXPECT_NEAR(cut.gamma, 0.6, 1e-13);
}

TEST(FitFall, FixedZeroInitialVelocity) {
  const Trajectory tr = fall(0.0, 0, 100);
  const FallFit f = fit_fall(tr.t, tr.h, g, S0, 0.2, 0.0);
  EXPECT_EQ(f.v0, 0.0);
  EXPECT_EQ(f.points, 101);
  EXPECT_NEAR(f.gamma, gamma_true, 5e-4);
  EXPECT_LT(std::abs(f.gamma - gamma_true), 4.0 * f.gamma_stderr);
  EXPECT_NEAR(f.K_mu_w, K, 2e-4);
}

// A measured, nonzero v0 is taken as given: the same Gamma as with v0 = 0 on data shifted by v0 t.
TEST(FitFall, KnownInitialVelocity) {
  const Trajectory tr = fall(0.03, 0, 100), still = fall(0.0, 0, 100);
  const FallFit f = fit_fall(tr.t, tr.h, g, S0, 0.2, 0.03);
  const FallFit ref = fit_fall(still.t, still.h, g, S0, 0.2, 0.0);
  EXPECT_EQ(f.v0, 0.03);
  EXPECT_NEAR(f.gamma, gamma_true, 5e-4);
  EXPECT_NEAR(f.gamma, ref.gamma, 1e-12);
  EXPECT_NEAR(f.gamma_stderr, ref.gamma_stderr, 1e-12);
  // Given the wrong v0 (0 instead of 0.03 m/s), the fit moves off by 0.057: a hundred times
  // the tolerance above.
  EXPECT_GT(std::abs(fit_fall(tr.t, tr.h, g, S0, 0.2, 0.0).gamma - gamma_true), 0.05);
}

TEST(FitFall, DegenerateInputs) {
  const Trajectory tr = fall(0.0, 0, 2);  // three points cannot give three values and errors
  const FallFit few = fit_fall(tr.t, tr.h, g, S0, 1.0);
  EXPECT_EQ(few.points, 3);
  EXPECT_TRUE(std::isnan(few.gamma));
  EXPECT_TRUE(std::isnan(few.K_mu_w));

  std::vector<double> t, h;  // a rising "fall": Gamma = -0.5 has no K mu_w
  for (int i = 0; i <= 20; ++i) {
    t.push_back(0.01 * i);
    h.push_back(h0 + 0.25 * g * t.back() * t.back());
  }
  const FallFit up = fit_fall(t, h, g, S0, 1.0);
  EXPECT_NEAR(up.gamma, -0.5, 1e-10);
  EXPECT_TRUE(std::isnan(up.K_mu_w));
  EXPECT_TRUE(std::isnan(up.K_mu_w_stderr));

  const std::vector<double> short_h(t.size() - 1, 0.0);
  EXPECT_THROW(fit_fall(t, short_h, g, S0, 1.0), std::invalid_argument);
}

TEST(FitAcrossAspectRatios, RecoversKMuWFromWeightedGamma0) {
  const std::vector<double> s0{1.0, 2.0, 3.0, 3.96, 5.0, 6.0};
  std::vector<double> g0, err;
  for (std::size_t i = 0; i < s0.size(); ++i) {
    g0.push_back(gamma0(s0[i], K) * (1.0 + 0.004 * std::sin(2.4 * double(i + 1))));
    err.push_back(0.005 * g0.back());  // 0.5 % on each Gamma0
  }
  const ExpFit f = fit_K_mu_w_across_aspect_ratios(s0, g0, err);
  EXPECT_EQ(f.points, 6);
  EXPECT_NEAR(f.K_mu_w, K, 1e-3);
  // Absolute errors: sigma(ln Gamma0) = 0.005 everywhere, so stderr = 0.005/sqrt(sum S0^2).
  EXPECT_NEAR(f.K_mu_w_stderr, 0.005 / std::sqrt(90.6816), 1e-15);
  EXPECT_LT(std::abs(f.K_mu_w - K), 3.0 * f.K_mu_w_stderr);
}

TEST(FitAcrossAspectRatios, ScatterBeyondTheErrorsWidensTheError) {
  // Two points off the line by far more than their 0.1 % errors: the same weights, so
  // k = (0.1 + 2 * 0.3) / 5 = 0.14, chi^2 = w ((0.14 - 0.1)^2 + (0.28 - 0.3)^2) = 0.002 w.
  const std::vector<double> s0{1.0, 2.0}, g0{std::exp(-0.1), std::exp(-0.3)};
  const std::vector<double> err{0.001 * g0[0], 0.001 * g0[1]};
  const ExpFit f = fit_K_mu_w_across_aspect_ratios(s0, g0, err);
  const double w = 1.0 / (0.001 * 0.001);
  EXPECT_NEAR(f.K_mu_w, 0.14, 1e-12);
  EXPECT_NEAR(f.K_mu_w_stderr, std::sqrt(0.002 * w / (5.0 * w)), 1e-9);  // sqrt(chi^2/1 / sum w S0^2)
}

TEST(FitAcrossAspectRatios, EqualWeightsOnExactDataAndSkippedPoints) {
  const std::vector<double> s0{1.0, 2.5, 3.96, 7.0, 2.0};
  std::vector<double> g0;
  for (const double s : s0) g0.push_back(gamma0(s, K));
  g0.back() = 0.0;  // no logarithm: left out
  const std::vector<double> zeros(s0.size(), 0.0);
  for (const ExpFit& f : {fit_K_mu_w_across_aspect_ratios(s0, g0, {}),
                          fit_K_mu_w_across_aspect_ratios(s0, g0, zeros)}) {
    EXPECT_EQ(f.points, 4);
    EXPECT_NEAR(f.K_mu_w, K, 1e-14);
    EXPECT_NEAR(f.K_mu_w_stderr, 0.0, 1e-14);
  }
}

TEST(FitAcrossAspectRatios, RejectsInconsistentInput) {
  const std::vector<double> s0{1.0, 2.0, 3.0}, g0{0.9, 0.8, 0.7};
  const std::vector<double> mixed{0.01, 0.0, 0.01}, two{0.01, 0.01};
  EXPECT_THROW(fit_K_mu_w_across_aspect_ratios(s0, g0, mixed), std::invalid_argument);
  EXPECT_THROW(fit_K_mu_w_across_aspect_ratios(s0, g0, two), std::invalid_argument);
  EXPECT_THROW(fit_K_mu_w_across_aspect_ratios(s0, two, {}), std::invalid_argument);
}

}  // namespace
}  // namespace fallens
