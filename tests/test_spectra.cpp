// Welch power spectra (FFTW), power-law slopes and ensemble means.
#include "fallens/spectra.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace fallens {
namespace {

constexpr double pi = std::numbers::pi;

double integrated_power(const Spectrum& s) {  // sum_k P_k df, df = 1/(n dt)
  return std::accumulate(s.power.begin(), s.power.end(), 0.0) * s.frequency[1];
}

std::vector<double> white_noise(std::size_t n, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, sigma);
  std::vector<double> x(n);
  for (double& v : x) v = normal(rng);
  return x;
}

void expect_same_spectrum(const Spectrum& a, const Spectrum& b) {
  ASSERT_EQ(a.power.size(), b.power.size());
  EXPECT_EQ(a.segments, b.segments);
  EXPECT_EQ(a.frequency, b.frequency);
  for (std::size_t k = 0; k < a.power.size(); ++k)
    EXPECT_NEAR(a.power[k], b.power[k], 1e-12 * std::abs(b.power[k])) << "bin " << k;
}

TEST(Welch, SinusoidOnABinPeaksThereAndCarriesItsVariance) {
  const std::size_t n = 256;
  const double dt = 1e-3, A = 2.5, f0 = 32.0 / (n * dt);  // bin 32, 125 Hz
  std::vector<double> x(4096);
  for (std::size_t j = 0; j < x.size(); ++j)
    x[j] = 3.0 + A * std::sin(2.0 * pi * f0 * dt * double(j) + 0.4);  // offset is removed
  const Spectrum s = WelchEstimator(n, dt).estimate(x);

  EXPECT_EQ(s.segments, 31);  // (4096 - 256)/128 + 1 at 50 % overlap
  ASSERT_EQ(s.power.size(), n / 2 + 1);
  const auto peak = std::max_element(s.power.begin(), s.power.end()) - s.power.begin();
  EXPECT_EQ(peak, 32);
  EXPECT_NEAR(s.frequency[peak], 125.0, 1e-9);
  EXPECT_NEAR(integrated_power(s), A * A / 2.0, 0.01 * A * A / 2.0);
  // The Hann window's DFT is (-1/4, 1/2, -1/4): the neighbours hold a quarter of the peak power.
  EXPECT_NEAR(s.power[31] / s.power[32], 0.25, 1e-9);
  EXPECT_NEAR(s.power[33] / s.power[32], 0.25, 1e-9);
}

TEST(Welch, SingleSegmentMatchesDirectDftAndParseval) {
  // One segment, no overlap: every bin against a textbook DFT of the windowed, mean-removed data.
  const std::size_t n = 64;
  const double dt = 0.01;
  const std::vector<double> x = white_noise(n, 1.3, 99);
  const Spectrum s = WelchEstimator(n, dt, 0.0).estimate(x);
  ASSERT_EQ(s.segments, 1);

  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / n;
  std::vector<double> y(n);
  double w2 = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double w = 0.5 * (1.0 - std::cos(2.0 * pi * double(j) / n));  // periodic Hann
    y[j] = (x[j] - mean) * w;
    w2 += w * w;
  }
  for (std::size_t k = 0; k <= n / 2; ++k) {
    std::complex<double> X = 0.0;
    for (std::size_t j = 0; j < n; ++j) X += y[j] * std::polar(1.0, -2.0 * pi * double(j * k) / n);
    const double one_sided = (k == 0 || k == n / 2) ? 1.0 : 2.0;
    EXPECT_NEAR(s.power[k], one_sided * dt * std::norm(X) / w2, 1e-12) << "bin " << k;
    EXPECT_NEAR(s.frequency[k], double(k) / (n * dt), 1e-12);
  }
  const double windowed_variance =
      std::inner_product(y.begin(), y.end(), y.begin(), 0.0) / w2;
  EXPECT_NEAR(integrated_power(s), windowed_variance, 1e-12 * windowed_variance);
}

TEST(Welch, WhiteNoiseIsFlatAtTwoSigmaSquaredDt) {
  const std::size_t n = 256;
  const double dt = 2e-3, sigma = 0.7;
  const Spectrum s = WelchEstimator(n, dt).estimate(white_noise(1 << 16, sigma, 12345));
  const double expected = 2.0 * sigma * sigma * dt;
  // Average over the interior bins, and over each half on its own so a tilt would show.
  auto mean_over = [&](std::size_t a, std::size_t b) {
    return std::accumulate(s.power.begin() + a, s.power.begin() + b, 0.0) / double(b - a);
  };
  EXPECT_NEAR(mean_over(1, n / 2) / expected, 1.0, 0.10);
  EXPECT_NEAR(mean_over(1, n / 4) / expected, 1.0, 0.10);
  EXPECT_NEAR(mean_over(n / 4, n / 2) / expected, 1.0, 0.10);
  EXPECT_NEAR(integrated_power(s), sigma * sigma, 0.05 * sigma * sigma);
}

TEST(Welch, KnownPowerLawGivesItsExponent) {
  // x = sum_j a_j sin(2 pi f_j t + phi_j) on the series' own bins f_j = j/(N dt) with
  // a_j^2/2 = f_j^-alpha df, so the one-sided PSD is f^-alpha (32 sinusoids per Welch bin).
  const std::size_t N = 8192, n = 256;
  const double dt = 1e-3, df = 1.0 / (N * dt);
  std::vector<double> sin_table(N), cos_table(N);
  for (std::size_t m = 0; m < N; ++m) {
    sin_table[m] = std::sin(2.0 * pi * double(m) / N);
    cos_table[m] = std::cos(2.0 * pi * double(m) / N);
  }
  for (const double alpha : {1.0, 2.0}) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * pi);
    std::vector<double> x(N, 0.0);
    for (std::size_t j = 1; j < N / 2; ++j) {
      const double a = std::sqrt(2.0 * std::pow(j * df, -alpha) * df), phi = phase(rng);
      const double c = a * std::cos(phi), s = a * std::sin(phi);
      for (std::size_t m = 0; m < N; ++m) {
        const std::size_t i = (j * m) % N;  // sin(theta + phi) from the tables
        x[m] += c * sin_table[i] + s * cos_table[i];
      }
    }
    const Spectrum spec = WelchEstimator(n, dt).estimate(x);
    const double f_min = 4.0 / (n * dt), f_max = 0.4 / dt;  // bins 4..102
    const SlopeFit fit = fit_power_law_slope(spec, f_min, f_max);
    ASSERT_TRUE(fit.valid);
    EXPECT_EQ(fit.points, 99);
    EXPECT_NEAR(fit.alpha, alpha, 0.1) << "alpha " << alpha;
    EXPECT_LT(fit.alpha_stderr, 0.05);
    double level = 0.0;  // physical units: P_k against f_k^-alpha itself
    for (int k = 4; k <= 102; ++k) level += spec.power[k] * std::pow(spec.frequency[k], alpha) / 99;
    EXPECT_NEAR(level, 1.0, 0.10) << "alpha " << alpha;
  }
}

TEST(Welch, ReusedPlanMatchesFreshEstimators) {
  const std::size_t n = 128;
  const double dt = 5e-4;
  const std::vector<double> a = white_noise(2000, 1.0, 1);
  std::vector<double> b = white_noise(3000, 0.2, 2);
  for (std::size_t j = 0; j < b.size(); ++j) b[j] += std::sin(2.0 * pi * 330.0 * dt * double(j));

  WelchEstimator reused(n, dt);
  const Spectrum ra = reused.estimate(a);
  const Spectrum rb = reused.estimate(b);
  const Spectrum ra_again = reused.estimate(a);
  expect_same_spectrum(ra, WelchEstimator(n, dt).estimate(a));
  expect_same_spectrum(rb, WelchEstimator(n, dt).estimate(b));
  expect_same_spectrum(ra_again, ra);
  EXPECT_EQ(ra.segments, 30);  // (2000 - 128)/64 + 1
  EXPECT_EQ(rb.segments, 45);

  WelchEstimator moved(std::move(reused));
  expect_same_spectrum(moved.estimate(b), rb);
  EXPECT_EQ(moved.segment_length(), n);
  EXPECT_EQ(moved.step(), 64u);
}

TEST(Welch, SeriesShorterThanASegmentGivesNoSpectrum) {
  const WelchEstimator e(64, 1e-3);
  const std::vector<double> x(63, 1.0);
  const Spectrum s = e.estimate(x);
  EXPECT_EQ(s.segments, 0);
  EXPECT_TRUE(s.power.empty());
  EXPECT_TRUE(s.frequency.empty());
  EXPECT_EQ(e.estimate({}).segments, 0);
  const std::vector<double> exact(64, 1.0);
  EXPECT_EQ(e.estimate(exact).segments, 1);
}

TEST(Welch, RejectsBadParameters) {
  EXPECT_THROW(WelchEstimator(1, 1e-3), std::invalid_argument);
  EXPECT_THROW(WelchEstimator(64, 0.0), std::invalid_argument);
  EXPECT_THROW(WelchEstimator(64, 1e-3, 1.0), std::invalid_argument);
  EXPECT_THROW(WelchEstimator(64, 1e-3, -0.1), std::invalid_argument);
  EXPECT_EQ(WelchEstimator(64, 1e-3, 0.75).step(), 16u);
}

TEST(PowerLawSlope, ExactPowerLawAndExcludedBins) {
  Spectrum s;
  for (int k = 0; k <= 40; ++k) {
    s.frequency.push_back(0.5 * k);
    s.power.push_back(k == 0 ? 1.0 : 5.0 * std::pow(0.5 * k, -1.7));
  }
  s.power[10] = 0.0;  // no logarithm: excluded
  s.power[11] = -1.0;
  const SlopeFit fit = fit_power_law_slope(s, 0.0, 15.0);  // bins 0..30, minus f = 0, 10, 11
  ASSERT_TRUE(fit.valid);
  EXPECT_EQ(fit.points, 28);
  EXPECT_NEAR(fit.alpha, 1.7, 1e-12);
  EXPECT_NEAR(fit.alpha_stderr, 0.0, 1e-10);

  const SlopeFit few = fit_power_law_slope(s, 1.0, 2.0);  // bins 2, 3, 4
  EXPECT_FALSE(few.valid);
  EXPECT_EQ(few.points, 3);
  EXPECT_TRUE(std::isnan(few.alpha));
}

// The slope's standard error by hand: residuals r = (+d, -d, -d, +d) about P = f^-2 on
// f = 1, 2, 4, 8 Hz are orthogonal to 1 and to the centred ln f, so alpha = 2 exactly, the
// residual sum is 4 d^2 and sum (ln f - mean)^2 = 5 ln^2 2: with n - 2 = 2 degrees of freedom,
// alpha_stderr = sqrt(4 d^2 / 2 / (5 ln^2 2)) = d sqrt(2/5) / ln 2 (n - 1 would give 0.0745).
TEST(PowerLawSlope, StandardErrorByHand) {
  const double d = 0.1, r[4] = {d, -d, -d, d};
  Spectrum s;
  for (int k = 0; k < 4; ++k) {
    const double f = std::ldexp(1.0, k);
    s.frequency.push_back(f);
    s.power.push_back(std::exp(r[k]) / (f * f));
  }
  const SlopeFit fit = fit_power_law_slope(s, 0.0, 10.0);
  ASSERT_TRUE(fit.valid);
  EXPECT_EQ(fit.points, 4);
  EXPECT_NEAR(fit.alpha, 2.0, 1e-14);
  EXPECT_NEAR(fit.alpha_stderr, d * std::sqrt(0.4) / std::log(2.0), 1e-14);
  EXPECT_NEAR(fit.alpha_stderr, 0.0912440, 1e-7);
}

Spectrum toy(std::vector<double> f, std::vector<double> p) { return {std::move(f), std::move(p), 1}; }

TEST(MeanSpectrum, MeanAndStandardErrorPerBin) {
  const std::vector<Spectrum> two{toy({0, 1, 2, 3}, {1, 2, 3, 4}), toy({0, 1, 2, 3}, {3, 2, 7, 0})};
  const MeanSpectrum m = mean_spectrum(two);
  EXPECT_EQ(m.count, 2);
  EXPECT_EQ(m.frequency, two[0].frequency);
  // For two values the standard error of the mean is |a - b|/2.
  const std::vector<double> mean{2, 2, 5, 2}, err{1, 0, 2, 2};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_NEAR(m.mean[k], mean[k], 1e-15) << k;
    EXPECT_NEAR(m.stderr_[k], err[k], 1e-15) << k;
  }

  const MeanSpectrum one = mean_spectrum(std::span(two).first(1));
  EXPECT_EQ(one.count, 1);
  EXPECT_EQ(one.mean, two[0].power);
  // One spectrum says nothing about the spread: NaN in every bin, as standard_error() of one
  // value, not 0.
  ASSERT_EQ(one.stderr_.size(), 4u);
  for (double e : one.stderr_) EXPECT_TRUE(std::isnan(e)) << e;
  EXPECT_EQ(mean_spectrum({}).count, 0);
}

TEST(MeanSpectrum, SpectraFromSeparateEstimatorsShareTheirAxis) {
  const std::vector<Spectrum> runs{WelchEstimator(32, 1e-3).estimate(white_noise(500, 1.0, 3)),
                                   WelchEstimator(32, 1e-3).estimate(white_noise(700, 1.0, 4))};
  const MeanSpectrum m = mean_spectrum(runs);
  EXPECT_EQ(m.count, 2);
  EXPECT_NEAR(m.mean[5], 0.5 * (runs[0].power[5] + runs[1].power[5]), 1e-15);
}

std::string mismatch_message(const std::vector<Spectrum>& spectra) {
  try {
    mean_spectrum(spectra);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(MeanSpectrum, MismatchedAxesAreNamed) {
  EXPECT_EQ(mismatch_message({toy({0, 1, 2}, {1, 1, 1}), toy({0, 1}, {1, 1})}),
            "mean_spectrum: spectrum 1 has 2 frequency bins, spectrum 0 has 3");
  EXPECT_EQ(mismatch_message({toy({0, 1, 2}, {1, 1, 1}), toy({0, 1, 2.5}, {1, 1, 1})}),
            "mean_spectrum: spectrum 1 frequency bin 2 is 2.5 Hz, spectrum 0 has 2 Hz");
  EXPECT_EQ(mismatch_message({toy({0, 1}, {1, 1}), toy({0, 1}, {1})}),
            "mean_spectrum: spectrum 1 has 1 power values for 2 frequency bins");
}

// The jackknife over runs of the slope of their mean spectrum (jackknife_slope_stderr). The
// spectra are on bins f_k = k Hz, k = 0..128, fitted over [2, 32] Hz (31 bins; the summary's
// band for a 256-sample segment: twice the lowest bin to a quarter of Nyquist).
constexpr double kBandLow = 2.0, kBandHigh = 32.0;

// P(f) = amplitude (f / pivot)^-alpha, times 1 + wiggle sin(phase k) (0 at f = 0).
Spectrum power_law(double amplitude, double alpha, double pivot = 1.0, double wiggle = 0.0,
                   double phase = 0.0) {
  Spectrum s;
  s.segments = 1;
  for (int k = 0; k <= 128; ++k) {
    const double f = k;
    s.frequency.push_back(f);
    s.power.push_back(k == 0 ? 0.0
                             : amplitude * std::pow(f / pivot, -alpha) *
                                   (1.0 + wiggle * std::sin(phase * k)));
  }
  return s;
}

// Sample sd over sqrt(n), the standard error of a plain mean.
double sd_over_root_n(const std::vector<double>& v) {
  const double n = double(v.size()), m = std::accumulate(v.begin(), v.end(), 0.0) / n;
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / (n - 1) / n);
}

TEST(JackknifeSlope, EqualSlopesWithAnyAmplitudesHaveNoError) {
  // The mean of power laws with one slope is that power law: every leave-one-out fit gives 1.7.
  std::vector<Spectrum> runs;
  for (double a : {0.3, 1.0, 2.5, 7.0, 0.05, 40.0}) runs.push_back(power_law(a, 1.7));
  const double se = jackknife_slope_stderr(runs, kBandLow, kBandHigh);
  EXPECT_GE(se, 0.0);
  EXPECT_LE(se, 1e-12);
}

TEST(JackknifeSlope, SpreadOfSlopesGivesTheirStandardError) {
  // Ten runs, alpha_j = 2 + 0.05 z_j, equal amplitudes. To first order in the spread
  // d_j = alpha_j - mean alpha the mean spectrum's slope is the mean of the alpha_j, whose
  // jackknife error is exactly sd(alpha)/sqrt(n). The next order: with x = ln(f / pivot),
  // ln(mean P) = -mean(alpha) x + s^2 x^2 / 2 + O(d^3 x^3), s^2 = mean(d^2), whose fitted slope
  // is mean(alpha) - c s^2 with c = xbar + m3/(2 m2) (xbar, m2, m3: mean and central moments
  // of x over the fitted bins). Leaving run j out moves s^2 by about (s^2 - d_j^2)/(n - 1), so
  // the jackknife error is sd(alpha)/sqrt(n) times 1 - c sum d^3 / sum d^2 + ...: off by
  // about c sd(alpha) g1, g1 the alphas' skewness. Here xbar = 2.63 with the pivot at 1 Hz
  // (P = f^-alpha) and m3/(2 m2) = -0.36, so c = 2.27 and c sd = 0.11; g1 of normal draws of
  // ten is within +-1.3 nineteen times in twenty, so a tolerance of 15 % (simulated over 2000
  // draws: 95 % within 14 %). With the pivot at exp(xbar) = 13.9 Hz, c = -0.36 and c sd = 0.018:
  // 3 % (simulated: 99 % within 3.2 %). These z have g1 = 0.17: 1.6 % and 0.3 % off.
  const std::vector<double> z{-1.3, 0.4, 0.9, -0.2, 1.6, -0.8, 0.1, -1.1, 0.7, -0.3};
  std::vector<double> alphas;
  for (double v : z) alphas.push_back(2.0 + 0.05 * v);
  const double expected = sd_over_root_n(alphas);
  EXPECT_NEAR(expected, 0.05 * 0.9250 / std::sqrt(10.0), 1e-5);
  for (const auto& [pivot, tolerance] : {std::pair{1.0, 0.15}, {13.886, 0.03}}) {
    std::vector<Spectrum> runs;
    for (double a : alphas) runs.push_back(power_law(1.0, a, pivot));
    const double se = jackknife_slope_stderr(runs, kBandLow, kBandHigh);
    EXPECT_NEAR(se / expected, 1.0, tolerance) << "pivot " << pivot << " Hz: " << se << " vs "
                                               << expected;
    // The mean spectrum's own fit error sees only its curvature, far less than the spread.
    std::vector<double> sum(runs[0].power.size(), 0.0);
    for (const Spectrum& r : runs)
      for (std::size_t k = 0; k < sum.size(); ++k) sum[k] += r.power[k] / 10.0;
    EXPECT_LT(fit_power_law_slope(toy(runs[0].frequency, sum), kBandLow, kBandHigh).alpha_stderr,
              0.1 * expected);
  }
}

TEST(JackknifeSlope, ThreeRunsByHand) {
  // Spectra that are not power laws (wiggles), so that each leave-one-out fit differs.
  const std::vector<Spectrum> runs{power_law(1.0, 1.4, 1.0, 0.3, 0.7),
                                   power_law(2.0, 1.6, 1.0, 0.2, 1.9),
                                   power_law(0.5, 1.5, 1.0, 0.4, 2.6)};
  double loo[3];
  for (int j = 0; j < 3; ++j) {
    const Spectrum &a = runs[size_t((j + 1) % 3)], &b = runs[size_t((j + 2) % 3)];
    std::vector<double> mean(a.power.size());
    for (std::size_t k = 0; k < mean.size(); ++k) mean[k] = (a.power[k] + b.power[k]) / 2.0;
    const SlopeFit fit = fit_power_law_slope(toy(a.frequency, mean), kBandLow, kBandHigh);
    ASSERT_TRUE(fit.valid);
    loo[j] = fit.alpha;
  }
  const double m = (loo[0] + loo[1] + loo[2]) / 3.0;
  const double expected = std::sqrt(2.0 / 3.0 * ((loo[0] - m) * (loo[0] - m) +
                                                 (loo[1] - m) * (loo[1] - m) +
                                                 (loo[2] - m) * (loo[2] - m)));
  EXPECT_GT(expected, 0.01);  // the three fits do differ
  EXPECT_NEAR(jackknife_slope_stderr(runs, kBandLow, kBandHigh), expected, 1e-12);
}

TEST(JackknifeSlope, NaNWithoutTwoRunsOrFourBins) {
  const std::vector<Spectrum> runs{power_law(1.0, 1.5), power_law(2.0, 1.7),
                                   power_law(3.0, 1.6)};
  EXPECT_TRUE(std::isnan(jackknife_slope_stderr({}, kBandLow, kBandHigh)));
  EXPECT_TRUE(std::isnan(jackknife_slope_stderr(std::span(runs).first(1), kBandLow, kBandHigh)));
  EXPECT_TRUE(std::isfinite(jackknife_slope_stderr(runs, kBandLow, kBandHigh)));
  EXPECT_TRUE(std::isnan(jackknife_slope_stderr(runs, 2.0, 4.0)));  // bins 2, 3, 4
  EXPECT_TRUE(std::isfinite(jackknife_slope_stderr(runs, 2.0, 5.0)));
  // The mean of both has the whole band, but run 1 alone (run 0 left out) has 3 positive bins.
  std::vector<Spectrum> sparse{runs[0], runs[1]};
  for (std::size_t k = 5; k < sparse[1].power.size(); ++k) sparse[1].power[k] = 0.0;
  const MeanSpectrum both = mean_spectrum(sparse);
  ASSERT_TRUE(fit_power_law_slope(toy(both.frequency, both.mean), kBandLow, kBandHigh).valid);
  ASSERT_FALSE(fit_power_law_slope(sparse[1], kBandLow, kBandHigh).valid);
  EXPECT_TRUE(std::isnan(jackknife_slope_stderr(sparse, kBandLow, kBandHigh)));
}

TEST(JackknifeSlope, MismatchedAxesAreNamed) {
  const std::vector<Spectrum> runs{toy({0, 1, 2}, {1, 1, 1}), toy({0, 1}, {1, 1})};
  try {
    jackknife_slope_stderr(runs, 0.0, 10.0);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "jackknife_slope_stderr: spectrum 1 has 2 frequency bins, spectrum 0 "
                           "has 3");
  }
}

}  // namespace
}  // namespace fallens
