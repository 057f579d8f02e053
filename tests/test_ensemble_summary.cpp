// Ensemble statistics on synthetic RunResults, and the /summary group round trip.
#include "fallens/ensemble_summary.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <numeric>
#include <tuple>
#include <random>
#include <stdexcept>
#include <sstream>
#include <string>
#include <vector>

#include "fallens/spectra.hpp"
#include "fallens/summary_io.hpp"

namespace fallens {
namespace {

namespace fs = std::filesystem;
constexpr double pi = std::numbers::pi;

RunResult fall_run(double gamma, double S0, double cpu = 1.0) {
  RunResult r;
  r.fall.gamma = gamma;
  r.fall.S0 = S0;
  r.fall.K_mu_w = -std::log(gamma) / S0;
  r.fall.h0 = 0.1;
  r.fall.points = 50;
  r.cpu_seconds = cpu;
  return r;
}

Crack crack(double relative_height, bool stable, double t_open = 0.01) {
  Crack c;
  c.relative_height = relative_height;
  c.height = relative_height * 0.1;
  c.stable = stable;
  c.t_open = t_open;
  return c;
}

std::vector<double> sinusoid(size_t n, double dt, double amplitude, double f) {
  std::vector<double> x(n);
  for (size_t j = 0; j < n; ++j)
    x[j] = 40.0 + amplitude * std::sin(2.0 * pi * f * dt * double(j) + 0.3);
  return x;
}

// Runs 0, 1, ... of one point, in the order given.
std::vector<RunRecord> records(const std::vector<RunResult>& results, int64_t point = 0) {
  std::vector<RunRecord> v;
  for (size_t i = 0; i < results.size(); ++i) v.push_back({int64_t(i), point, &results[i]});
  return v;
}

const std::vector<PointInfo> one_point{{0, "geometry.layers=80"}};

// Equal, with NaN equal to NaN.
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }
bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(),
                                            [](double x, double y) { return same(x, y); });
}

void expect_same_fit(const AspectGroupFit& x, const AspectGroupFit& y) {
  EXPECT_EQ(x.group, y.group);
  EXPECT_EQ(x.valid, y.valid);
  EXPECT_TRUE(same(x.fit.K_mu_w, y.fit.K_mu_w));
  EXPECT_TRUE(same(x.fit.K_mu_w_stderr, y.fit.K_mu_w_stderr));
  EXPECT_EQ(x.fit.points, y.fit.points);
  EXPECT_EQ(x.weighted, y.weighted);
  EXPECT_EQ(x.points_without_error, y.points_without_error);
  EXPECT_EQ(x.point_ids, y.point_ids);
}

void expect_same_summary(const EnsembleSummary& a, const EnsembleSummary& b) {
  EXPECT_EQ(a.runs, b.runs);
  EXPECT_EQ(a.failed_runs, b.failed_runs);
  EXPECT_TRUE(same(a.cpu_seconds, b.cpu_seconds));
  EXPECT_TRUE(same(a.kept_cpu_seconds, b.kept_cpu_seconds));
  EXPECT_EQ(a.left_out_runs, b.left_out_runs);
  expect_same_fit(a.aspect_fit, b.aspect_fit);
  ASSERT_EQ(a.aspect_group_fits.size(), b.aspect_group_fits.size());
  for (size_t k = 0; k < a.aspect_group_fits.size(); ++k) expect_same_fit(a.aspect_group_fits[k], b.aspect_group_fits[k]);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) {
    const PointSummary &p = a.points[i], &q = b.points[i];
    SCOPED_TRACE("point " + std::to_string(p.point));
    EXPECT_EQ(p.point, q.point);
    EXPECT_EQ(p.label, q.label);
    EXPECT_EQ(p.runs, q.runs);
    EXPECT_EQ(p.ok_runs, q.ok_runs);
    EXPECT_EQ(p.failed_runs, q.failed_runs);
    for (auto [x, y] : {std::pair{p.gamma_mean, q.gamma_mean}, {p.gamma_stderr, q.gamma_stderr},
                        {p.K_mu_w_mean, q.K_mu_w_mean}, {p.K_mu_w_stderr, q.K_mu_w_stderr},
                        {p.S0_mean, q.S0_mean},
                        {p.window_shift_mean, q.window_shift_mean}, {p.window_shift_stderr, q.window_shift_stderr},
                        {p.fraction_stable_below_half, q.fraction_stable_below_half},
                        {p.psd_alpha, q.psd_alpha}, {p.psd_alpha_stderr, q.psd_alpha_stderr},
                        {p.psd_alpha_jackknife_stderr, q.psd_alpha_jackknife_stderr},
                        {p.psd_fit_f_min, q.psd_fit_f_min}, {p.psd_fit_f_max, q.psd_fit_f_max}})
      EXPECT_TRUE(same(x, y)) << x << " vs " << y;
    EXPECT_EQ(p.cracks_total, q.cracks_total);
    EXPECT_EQ(p.stable_cracks, q.stable_cracks);
    EXPECT_EQ(p.stable_below_half, q.stable_below_half);
    EXPECT_EQ(p.lasting_cracks, q.lasting_cracks);
    EXPECT_EQ(p.lasting_below_half, q.lasting_below_half);
    EXPECT_EQ(p.cracks_without_height, q.cracks_without_height);
    EXPECT_EQ(p.stable_without_height, q.stable_without_height);
    EXPECT_EQ(p.lasting_without_height, q.lasting_without_height);
    EXPECT_EQ(p.lasting_crack_counts, q.lasting_crack_counts);
    EXPECT_EQ(p.psd_runs, q.psd_runs);
    EXPECT_EQ(p.psd_alpha_valid, q.psd_alpha_valid);
    EXPECT_EQ(p.first_crack_counts, q.first_crack_counts);
    EXPECT_EQ(p.stable_crack_counts, q.stable_crack_counts);
    for (auto [x, y] : {std::pair{&p.histogram_edges, &q.histogram_edges},
                        {&p.first_crack_density, &q.first_crack_density},
                        {&p.stable_crack_density, &q.stable_crack_density},
                        {&p.lasting_crack_density, &q.lasting_crack_density},
                        {&p.psd_frequency, &q.psd_frequency}, {&p.psd_mean, &q.psd_mean},
                        {&p.psd_stderr, &q.psd_stderr},
                        {&p.cumulative_cpu_seconds, &q.cumulative_cpu_seconds},
                        {&p.gamma_stderr_history, &q.gamma_stderr_history}})
      EXPECT_TRUE(same(*x, *y));
  }
}

TEST(StandardError, SampleSdOverRootN) {
  const std::vector<double> v{1.0, 2.0, 3.0, 4.0};  // sd = sqrt(5/3)
  EXPECT_NEAR(standard_error(v), std::sqrt(5.0 / 3.0) / 2.0, 1e-15);
  EXPECT_TRUE(std::isnan(standard_error(std::vector<double>{1.0})));
  EXPECT_TRUE(std::isnan(standard_error({})));
}

// Where a point stops under target_standard_error depends on its runs in seed order only:
// Stein's two-stage rule, the count fixed by the first 8 values' spread.
TEST(TargetCut, ThePilotsSpreadFixesHowManyRunsAPointKeeps) {
  const double nan = std::nan("");
  ASSERT_EQ(kTargetPilotRuns, 8u);
  // 1.0 and 1.1 in turn: the pilot's sd is sqrt(0.02 / 7) = 0.05345.
  std::vector<TargetRun> runs;
  for (int k = 0; k < 20; ++k) runs.push_back({true, k % 2 == 0 ? 1.0 : 1.1});
  EXPECT_EQ(target_cut(runs, 0.02), 8);    // (0.05345 / 0.02)^2 = 7.1: the pilot suffices
  EXPECT_EQ(target_cut(runs, 0.015), 13);  // 12.7 -> 13 values
  EXPECT_EQ(target_cut(runs, 0.01), -1);   // 28.6 -> 29 values, more than the 20 there are
  // Values after the pilot do not move the count: a wild 13th keeps the cut.
  runs[12].value = 50.0;
  EXPECT_EQ(target_cut(runs, 0.015), 13);
  // An earlier run still running holds the decision back, whatever the later ones say.
  runs[10].finished = false;
  EXPECT_EQ(target_cut(runs, 0.015), -1);
  runs[10].finished = true;
  // A failed run (NaN) counts as finished but not as a value: the cut moves one run on.
  runs[3].value = nan;
  EXPECT_EQ(target_cut(runs, 0.02), 9);
  // Fewer than 8 values never stop a point, however close they are.
  runs = {{true, 1.0}, {true, 1.0}, {true, 1.0}, {true, nan}};
  EXPECT_EQ(target_cut(runs, 1.0), -1);
  EXPECT_EQ(target_cut({}, 1.0), -1);
}

TEST(Summarize, MeansAndStandardErrorsMatchHandComputation) {
  const std::vector<RunResult> runs{fall_run(0.80, 2.0), fall_run(0.90, 2.0),
                                    fall_run(0.85, 2.0)};
  const EnsembleSummary e = summarize(records(runs), one_point);
  ASSERT_EQ(e.points.size(), 1u);
  const PointSummary& p = e.points[0];
  EXPECT_EQ(p.label, "geometry.layers=80");
  EXPECT_EQ(p.runs, 3);
  EXPECT_EQ(p.ok_runs, 3);
  EXPECT_NEAR(p.gamma_mean, 0.85, 1e-15);
  EXPECT_NEAR(p.gamma_stderr, 0.05 / std::sqrt(3.0), 1e-15);  // sd of 0.80, 0.85, 0.90 is 0.05
  const double k[3] = {-std::log(0.80) / 2, -std::log(0.90) / 2, -std::log(0.85) / 2};
  const double km = (k[0] + k[1] + k[2]) / 3;
  const double ksd = std::sqrt(((k[0] - km) * (k[0] - km) + (k[1] - km) * (k[1] - km) +
                                (k[2] - km) * (k[2] - km)) / 2);
  EXPECT_NEAR(p.K_mu_w_mean, km, 1e-15);
  EXPECT_NEAR(p.K_mu_w_stderr, ksd / std::sqrt(3.0), 1e-15);
  EXPECT_DOUBLE_EQ(p.S0_mean, 2.0);
  EXPECT_EQ(e.runs, 3);
  EXPECT_DOUBLE_EQ(e.cpu_seconds, 3.0);
}

// The fit window's share: the mean and standard error over runs of gamma_half - gamma, from the
// runs with both (a file of 0.4 has no gamma_half).
TEST(Summarize, FitWindowShiftIsTheMeanOverRunsWithBothFits) {
  std::vector<RunResult> runs{fall_run(0.80, 2.0), fall_run(0.90, 2.0), fall_run(0.85, 2.0)};
  runs[0].fall.gamma_half = 0.86;
  runs[1].fall.gamma_half = 0.98;
  const EnsembleSummary both = summarize(records(runs), one_point);
  EXPECT_NEAR(both.points[0].window_shift_mean, 0.07, 1e-15);  // (0.06 + 0.08) / 2
  EXPECT_NEAR(both.points[0].window_shift_stderr, 0.01, 1e-15);  // sd 0.01 sqrt(2), over sqrt(2)
  EXPECT_NE(format_summary(both).find(
                "\n  window    geometry.layers=80 Gamma changes by 0.070 +- 0.010 with half the fit window\n"),
            std::string::npos);
  for (RunResult& r : runs) r.fall.gamma_half = std::nan("");
  const EnsembleSummary none = summarize(records(runs), one_point);
  EXPECT_TRUE(std::isnan(none.points[0].window_shift_mean));
  EXPECT_EQ(format_summary(none).find("  window "), std::string::npos);
}

TEST(Summarize, RunsWithoutAFitAreLeftOutOfTheMeans) {
  std::vector<RunResult> runs{fall_run(0.8, 2.0), fall_run(0.9, 2.0), fall_run(1.2, 2.0)};
  runs[1].fall.gamma = runs[1].fall.K_mu_w = std::nan("");  // too few points before a crack
  runs[2].fall.K_mu_w = std::nan("");                         // as fit_fall gives for Gamma > 1
  const PointSummary p = summarize(records(runs), one_point).points[0];
  EXPECT_EQ(p.ok_runs, 3);
  EXPECT_NEAR(p.gamma_mean, 1.0, 1e-15);
  EXPECT_NEAR(p.K_mu_w_mean, -std::log(0.8) / 2, 1e-15);
  EXPECT_TRUE(std::isnan(p.K_mu_w_stderr));  // a single value
}

TEST(Summarize, FailedRunsAreCountedAndContributeNothingElse) {
  std::vector<RunResult> runs{fall_run(0.8, 2.0, 2.0), fall_run(0.1, 9.0, 5.0),
                              fall_run(0.9, 2.0, 3.0)};
  runs[1].status = "exception";
  runs[1].cracks = {crack(0.2, true), crack(0.7, false)};
  runs[1].pressure.series_dt = 1e-3;
  runs[1].pressure.total_series.assign(1024, 1.0);
  const EnsembleSummary e = summarize(records(runs), one_point);
  const PointSummary& p = e.points[0];
  EXPECT_EQ(p.runs, 3);
  EXPECT_EQ(p.ok_runs, 2);
  EXPECT_EQ(p.failed_runs, 1);
  EXPECT_NEAR(p.gamma_mean, 0.85, 1e-15);
  EXPECT_DOUBLE_EQ(p.S0_mean, 2.0);
  EXPECT_EQ(p.cracks_total, 0);
  EXPECT_EQ(p.psd_runs, 0);
  EXPECT_TRUE(p.psd_frequency.empty());
  EXPECT_TRUE(std::isnan(p.fraction_stable_below_half));
  EXPECT_EQ(e.runs, 3);
  EXPECT_EQ(e.failed_runs, 1);
  EXPECT_DOUBLE_EQ(e.cpu_seconds, 10.0);  // the failed run's time was spent too
  // ... and the error-versus-cost curve pays for it as well: 2 + 5 + 3.
  ASSERT_EQ(p.cumulative_cpu_seconds.size(), 1u);
  EXPECT_DOUBLE_EQ(p.cumulative_cpu_seconds[0], 10.0);
}

// Runs that target_standard_error left out of the file were computed all the same: their CPU
// is in cpu_seconds (what was spent), not in kept_cpu_seconds or any statistic.
TEST(Summarize, CpuOfRunsLeftOutBeyondATargetIsSpentToo) {
  const std::vector<RunResult> runs{fall_run(0.8, 2.0, 2.0), fall_run(0.9, 2.0, 3.0)};
  const std::vector<double> left_out{4.5, 0.5};
  const EnsembleSummary e = summarize(records(runs), one_point, {}, left_out);
  EXPECT_EQ(e.runs, 2);
  EXPECT_EQ(e.left_out_runs, 2);
  EXPECT_DOUBLE_EQ(e.kept_cpu_seconds, 5.0);
  EXPECT_DOUBLE_EQ(e.cpu_seconds, 10.0);
  EXPECT_EQ(e.points[0].runs, 2);
  EXPECT_EQ(e.points[0].cumulative_cpu_seconds, std::vector<double>{5.0});
  const std::string text = format_summary(e);
  EXPECT_NE(text.find("runs: 2 (0 failed), CPU 5.0 s; "), std::string::npos) << text;
  EXPECT_NE(text.find("\nruns left out beyond their point's target: 2 (5.0 CPU s); CPU spent in "
                      "all 10.0 s\n"),
            std::string::npos) << text;
  // Without runs left out the two agree, and the text has no such line.
  const EnsembleSummary all = summarize(records(runs), one_point);
  EXPECT_EQ(all.left_out_runs, 0);
  EXPECT_EQ(all.cpu_seconds, all.kept_cpu_seconds);
  EXPECT_EQ(format_summary(all).find("left out beyond"), std::string::npos);
}

TEST(Summarize, CrackHeightsLandInTheirBinsAndDensitiesIntegrateToOne) {
  std::vector<RunResult> runs(3, fall_run(0.8, 2.0));
  // The first crack of run 0 is the earliest one, not the first listed.
  runs[0].cracks = {crack(0.55, false, 0.03), crack(0.05, true, 0.01), crack(0.15, true, 0.02)};
  runs[1].cracks = {crack(0.3, true, 0.02), crack(0.95, false, 0.04)};  // 0.3 is an edge: bin 3
  runs[2].cracks = {crack(1.0, true, 0.05), crack(-0.02, true, 0.06)};  // 1 in the last bin, < 0
                                                                        // in the first
  const PointSummary p = summarize(records(runs), one_point).points[0];

  ASSERT_EQ(p.histogram_edges.size(), 11u);
  EXPECT_DOUBLE_EQ(p.histogram_edges.front(), 0.0);
  EXPECT_DOUBLE_EQ(p.histogram_edges[3], 0.3);
  EXPECT_DOUBLE_EQ(p.histogram_edges.back(), 1.0);
  EXPECT_EQ(p.first_crack_counts, (std::vector<int64_t>{1, 0, 0, 1, 0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(p.stable_crack_counts, (std::vector<int64_t>{2, 1, 0, 1, 0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(p.cracks_total, 7);
  EXPECT_EQ(p.stable_cracks, 5);

  for (const auto* d : {&p.first_crack_density, &p.stable_crack_density}) {
    double integral = 0.0;
    for (size_t k = 0; k < d->size(); ++k)
      integral += (*d)[k] * (p.histogram_edges[k + 1] - p.histogram_edges[k]);
    EXPECT_NEAR(integral, 1.0, 1e-12);
  }
  EXPECT_NEAR(p.stable_crack_density[0], 2.0 / (5 * 0.1), 1e-12);
  EXPECT_NEAR(p.first_crack_density[3], 1.0 / (3 * 0.1), 1e-12);
}

// Lasting cracks have a histogram of their own, whatever their stability.
TEST(Summarize, LastingCracksAreCountedAndBinnedApart) {
  std::vector<RunResult> runs(2, fall_run(0.8, 2.0));
  runs[0].cracks = {crack(0.12, false), crack(0.34, true), crack(0.7, false)};
  runs[1].cracks = {crack(0.18, true), crack(0.9, false), crack(0.5, false)};
  runs[0].cracks[0].lasting = runs[0].cracks[2].lasting = runs[1].cracks[0].lasting = true;
  runs[1].cracks[2].lasting = true;  // exactly h0/2 is not below
  SummaryOptions o;
  o.histogram_bins = 5;
  const PointSummary p = summarize(records(runs), one_point, o).points[0];
  EXPECT_EQ(p.lasting_cracks, 4);
  EXPECT_EQ(p.lasting_below_half, 2);
  EXPECT_EQ(p.lasting_crack_counts, (std::vector<int64_t>{2, 0, 1, 1, 0}));
  EXPECT_NEAR(p.lasting_crack_density[0], 2.0 / (4 * 0.2), 1e-12);
  EXPECT_EQ(p.stable_crack_counts, (std::vector<int64_t>{1, 1, 0, 0, 0}));
}

TEST(Summarize, NoCracksGiveZeroDensities) {
  const std::vector<RunResult> runs(2, fall_run(0.8, 2.0));
  SummaryOptions o;
  o.histogram_bins = 4;
  const PointSummary p = summarize(records(runs), one_point, o).points[0];
  EXPECT_EQ(p.histogram_edges, (std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(p.first_crack_density, std::vector<double>(4, 0.0));
  EXPECT_EQ(p.stable_crack_counts, std::vector<int64_t>(4, 0));
}

TEST(Summarize, FractionOfStableCracksBelowHalfHeight) {
  std::vector<RunResult> runs(2, fall_run(0.8, 2.0));
  runs[0].cracks = {crack(0.1, true), crack(0.2, false), crack(0.7, true)};
  runs[1].cracks = {crack(0.3, true), crack(0.5, true)};  // exactly h0/2 is not below
  const PointSummary p = summarize(records(runs), one_point).points[0];
  EXPECT_EQ(p.stable_cracks, 4);
  EXPECT_EQ(p.stable_below_half, 2);
  EXPECT_DOUBLE_EQ(p.fraction_stable_below_half, 0.5);
}

// A crack without a height (NaN) is neither below nor above h0/2: it is counted apart and is
// in no fraction's denominator and no histogram.
TEST(Summarize, CracksWithoutAHeightAreInNoFractionOrHistogram) {
  const double nan = std::nan("");
  std::vector<RunResult> runs(2, fall_run(0.8, 2.0));
  runs[0].cracks = {crack(0.1, true, 0.02), crack(nan, true, 0.03), crack(0.7, true, 0.04)};
  runs[1].cracks = {crack(nan, false, 0.01), crack(0.3, true, 0.02), crack(0.6, false, 0.03)};
  runs[0].cracks[1].lasting = runs[1].cracks[1].lasting = runs[1].cracks[2].lasting = true;
  SummaryOptions o;
  o.histogram_bins = 5;
  const EnsembleSummary e = summarize(records(runs), one_point, o);
  const PointSummary& p = e.points[0];
  EXPECT_EQ(p.cracks_total, 6);
  EXPECT_EQ(p.cracks_without_height, 2);
  EXPECT_EQ(p.stable_cracks, 4);
  EXPECT_EQ(p.stable_without_height, 1);
  EXPECT_EQ(p.stable_below_half, 2);                      // 0.1 and 0.3
  EXPECT_DOUBLE_EQ(p.fraction_stable_below_half, 2.0 / 3.0);  // of the 3 with a height
  EXPECT_EQ(p.lasting_cracks, 3);
  EXPECT_EQ(p.lasting_without_height, 1);
  EXPECT_EQ(p.lasting_below_half, 1);
  EXPECT_EQ(p.stable_crack_counts, (std::vector<int64_t>{1, 1, 0, 1, 0}));
  EXPECT_NEAR(p.stable_crack_density[0], 1.0 / (3 * 0.2), 1e-12);
  EXPECT_EQ(p.lasting_crack_counts, (std::vector<int64_t>{0, 1, 0, 1, 0}));
  EXPECT_EQ(p.first_crack_counts, (std::vector<int64_t>{1, 0, 0, 0, 0}));  // run 1's has none
  EXPECT_NEAR(p.first_crack_density[0], 1.0 / 0.2, 1e-12);

  const std::string text = format_summary(e);
  EXPECT_NE(text.find(" 2/3 "), std::string::npos) << text;
  EXPECT_NE(text.find("\n  geometry.layers=80: cracks without a height 2 (stable 1, lasting 1) "
                      "left out\n"),
            std::string::npos) << text;
  EXPECT_NE(text.find("; cracks 6, lasting 3 (1 below h0/2, 1 without a height)\n"),
            std::string::npos) << text;

  // No stable crack with a height: the fraction is undefined, not 0.
  runs[0].cracks = {crack(nan, true)};
  runs[1].cracks.clear();
  EXPECT_TRUE(std::isnan(summarize(records(runs), one_point).points[0].fraction_stable_below_half));
}

TEST(Summarize, SinusoidalPressurePeaksAtItsFrequencyAndRunsAverage) {
  const size_t n = 256;
  const double dt = 1e-3, f0 = 32.0 / (double(n) * dt);  // bin 32, 125 Hz
  std::vector<RunResult> runs(3, fall_run(0.8, 2.0));
  for (RunResult& r : runs) r.pressure.series_dt = dt;
  runs[0].pressure.total_series = sinusoid(2048, dt, 3.0, f0);
  runs[1].pressure.total_series = sinusoid(2048, dt, 1.0, f0);
  runs[2].pressure.total_series = sinusoid(n - 1, dt, 5.0, f0);  // too short: no spectrum
  const PointSummary p = summarize(records(runs), one_point).points[0];

  EXPECT_EQ(p.psd_runs, 2);
  ASSERT_EQ(p.psd_frequency.size(), n / 2 + 1);
  const auto peak = std::max_element(p.psd_mean.begin(), p.psd_mean.end()) - p.psd_mean.begin();
  EXPECT_EQ(peak, 32);
  EXPECT_NEAR(p.psd_frequency[size_t(peak)], 125.0, 1e-9);

  const WelchEstimator w(n, dt);
  const double P0 = w.estimate(runs[0].pressure.total_series).power[32];
  const double P1 = w.estimate(runs[1].pressure.total_series).power[32];
  EXPECT_NEAR(p.psd_mean[32], (P0 + P1) / 2, 1e-12 * P0);
  EXPECT_NEAR(p.psd_stderr[32], std::abs(P0 - P1) / 2, 1e-9 * P0);  // sd |a-b|/sqrt2, over sqrt2
  // The mean spectrum carries the mean variance, (3^2/2 + 1^2/2)/2 = 2.5 (N/m)^2.
  const double integral =
      std::accumulate(p.psd_mean.begin(), p.psd_mean.end(), 0.0) * p.psd_frequency[1];
  EXPECT_NEAR(integral, 2.5, 0.01 * 2.5);
  EXPECT_DOUBLE_EQ(p.psd_fit_f_min, 2.0 * p.psd_frequency[1]);
  EXPECT_DOUBLE_EQ(p.psd_fit_f_max, 0.25 * 500.0);
}

// A single run's spectrum is the mean, and its error is unknown (NaN), not 0.
TEST(Summarize, OneRunsSpectrumHasNoStandardError) {
  std::vector<RunResult> runs{fall_run(0.8, 2.0)};
  runs[0].pressure.series_dt = 1e-3;
  runs[0].pressure.total_series = sinusoid(1024, 1e-3, 2.0, 125.0);
  const PointSummary p = summarize(records(runs), one_point).points[0];
  EXPECT_EQ(p.psd_runs, 1);
  EXPECT_EQ(p.psd_mean, WelchEstimator(256, 1e-3).estimate(runs[0].pressure.total_series).power);
  ASSERT_EQ(p.psd_stderr.size(), 129u);
  EXPECT_TRUE(std::all_of(p.psd_stderr.begin(), p.psd_stderr.end(),
                          [](double e) { return std::isnan(e); }));
  EXPECT_TRUE(std::isnan(p.psd_alpha_jackknife_stderr));  // nothing to leave out
}

TEST(Summarize, BrownNoiseGivesSlopeNearTwo) {
  // A random walk has P ~ f^-2; the fitted band stays clear of the lowest bins, where removing
  // the segment mean and the Hann window bend the spectrum.
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> step(0.0, 1.0);
  std::vector<RunResult> runs(4, fall_run(0.8, 2.0));
  for (RunResult& r : runs) {
    r.pressure.series_dt = 1e-4;
    double x = 0.0;
    for (int j = 0; j < 8192; ++j) r.pressure.total_series.push_back(x += step(rng));
  }
  const PointSummary p = summarize(records(runs), one_point).points[0];
  ASSERT_TRUE(p.psd_alpha_valid);
  EXPECT_NEAR(p.psd_alpha, 2.0, 0.2);
  EXPECT_GT(p.psd_alpha_stderr, 0.0);
  EXPECT_LT(p.psd_alpha_stderr, 0.1);

  // The jackknife over the four runs, from their spectra as the summary makes them.
  const WelchEstimator w(256, 1e-4);
  std::vector<Spectrum> spectra;
  std::vector<double> alphas;  // each run's own slope
  for (const RunResult& r : runs) {
    spectra.push_back(w.estimate(r.pressure.total_series));
    alphas.push_back(fit_power_law_slope(spectra.back(), p.psd_fit_f_min, p.psd_fit_f_max).alpha);
  }
  EXPECT_EQ(p.psd_alpha_jackknife_stderr,
            jackknife_slope_stderr(spectra, p.psd_fit_f_min, p.psd_fit_f_max));
  // Its size: the slope of the mean spectrum is nearly the mean of the runs' slopes, whose
  // standard error is sd/sqrt(4) = 0.027 here (slopes 2.09, 2.07, 2.07, 1.97); the jackknife
  // gives 0.028. 25 % allows for the slope of a mean not being the mean of slopes (each run's
  // ln P scatters by about 0.13 a bin). The fit's own error is 0.021, from the scatter of the
  // mean spectrum about the line alone.
  EXPECT_GT(p.psd_alpha_jackknife_stderr, 0.0);
  EXPECT_NEAR(p.psd_alpha_jackknife_stderr / standard_error(alphas), 1.0, 0.25)
      << p.psd_alpha_jackknife_stderr << " vs " << standard_error(alphas);
}

TEST(Summarize, PointsWithDifferentSampleIntervalsShareEstimatorsPerInterval) {
  std::vector<RunResult> runs(4, fall_run(0.8, 2.0));
  const double dts[4] = {1e-3, 2e-3, 1e-3, 2e-3};
  for (int i = 0; i < 4; ++i) {
    runs[size_t(i)].pressure.series_dt = dts[i];
    runs[size_t(i)].pressure.total_series = sinusoid(1024, dts[i], 1.0, 32.0 / (256 * dts[i]));
  }
  const std::vector<RunRecord> rec{{0, 0, &runs[0]}, {1, 1, &runs[1]}, {2, 0, &runs[2]},
                                   {3, 1, &runs[3]}};
  const std::vector<PointInfo> pts{{0, "dt=1ms"}, {1, "dt=2ms"}};
  const EnsembleSummary e = summarize(rec, pts);
  EXPECT_EQ(e.points[0].psd_runs, 2);
  EXPECT_EQ(e.points[1].psd_runs, 2);
  EXPECT_NEAR(e.points[0].psd_frequency[32], 125.0, 1e-9);
  EXPECT_NEAR(e.points[1].psd_frequency[32], 62.5, 1e-9);
}

TEST(Summarize, MixedSampleIntervalsWithinAPointAreRejected) {
  std::vector<RunResult> runs(2, fall_run(0.8, 2.0));
  runs[0].pressure.series_dt = 1e-3;
  runs[1].pressure.series_dt = 2e-3;
  for (RunResult& r : runs) r.pressure.total_series.assign(512, 1.0);
  EXPECT_THROW(summarize(records(runs), one_point), std::invalid_argument);
}

TEST(Summarize, ErrorHistoryEndsAtTheFullSampleError) {
  std::vector<RunResult> runs;
  const double gammas[6] = {0.80, 0.86, 0.83, 0.0, 0.88, 0.81};
  for (int i = 0; i < 6; ++i) runs.push_back(fall_run(gammas[i], 2.0, 1.0 + i));
  runs[3].status = "timeout";  // costs 4 s, gives nothing
  const PointSummary p = summarize(records(runs), one_point).points[0];

  ASSERT_EQ(p.gamma_stderr_history.size(), 4u);  // after 2, 3, 4, 5 usable runs
  ASSERT_EQ(p.cumulative_cpu_seconds.size(), 4u);
  EXPECT_EQ(p.gamma_stderr_history.back(), p.gamma_stderr);
  EXPECT_NEAR(p.gamma_stderr_history[0], 0.03, 1e-15);  // 0.80, 0.86: |a - b| / 2
  const std::vector<double> cpu{1 + 2.0, 1 + 2 + 3.0, 1 + 2 + 3 + 4 + 5.0,
                                1 + 2 + 3 + 4 + 5 + 6.0};
  EXPECT_EQ(p.cumulative_cpu_seconds, cpu);
  EXPECT_TRUE(std::is_sorted(p.cumulative_cpu_seconds.begin(), p.cumulative_cpu_seconds.end()));

  const std::vector<RunResult> single{fall_run(0.8, 2.0)};
  EXPECT_TRUE(summarize(records(single), one_point).points[0].gamma_stderr_history.empty());
}

// Gamma0 = exp(-0.12 S0) at four aspect ratios, three runs each with a small scatter.
struct AspectEnsemble {
  std::vector<RunResult> results;
  std::vector<RunRecord> records;
  std::vector<PointInfo> points;
};
AspectEnsemble aspect_ensemble(const std::vector<double>& S0s) {
  AspectEnsemble a;
  const double scatter[3] = {1e-4, -1.5e-4, 0.5e-4};
  for (double S0 : S0s)
    for (double s : scatter) a.results.push_back(fall_run(std::exp(-0.12 * S0) * (1 + s), S0));
  for (size_t i = 0; i < a.results.size(); ++i)
    a.records.push_back({int64_t(i), int64_t(i / 3), &a.results[i]});
  for (size_t k = 0; k < S0s.size(); ++k)
    a.points.push_back({int64_t(k), "S0=" + std::to_string(S0s[k])});
  return a;
}

TEST(Summarize, AspectRatioFitRecoversKMuW) {
  const AspectEnsemble a = aspect_ensemble({1.0, 2.0, 3.5, 5.0});
  const EnsembleSummary e = summarize(a.records, a.points);
  ASSERT_TRUE(e.aspect_fit.valid);
  EXPECT_EQ(e.aspect_fit.fit.points, 4);
  EXPECT_NEAR(e.aspect_fit.fit.K_mu_w, 0.12, 1e-4);
  EXPECT_GT(e.aspect_fit.fit.K_mu_w_stderr, 0.0);
  EXPECT_LT(e.aspect_fit.fit.K_mu_w_stderr, 1e-4);
  for (const PointSummary& p : e.points)
    EXPECT_NEAR(p.K_mu_w_mean, 0.12, 2e-4) << p.label;
}

// An aspect ratio swept beside wall friction: one law through all points would mix piles of
// different K mu_w, so the fit is made per group of points that differ in S0 alone.
struct GroupedAspects {
  std::vector<RunResult> results;
  std::vector<RunRecord> records;
  std::vector<PointInfo> points;
};
GroupedAspects grouped_aspects(const std::vector<std::string>& labels_after_aspect) {
  GroupedAspects g;
  const double scatter[3] = {1e-4, -1.5e-4, 0.5e-4};
  for (size_t k = 0; k < labels_after_aspect.size(); ++k)
    for (const double S0 : {1.0, 2.0, 3.5}) {
      const double K = 0.1 * double(k + 1);  // the first group 0.1, the second 0.2
      const auto point = static_cast<int64_t>(g.points.size());
      for (const double s : scatter) g.results.push_back(fall_run(std::exp(-K * S0) * (1 + s), S0));
      std::ostringstream label;
      label << "aspect_ratio=" << S0 << (labels_after_aspect[k].empty() ? "" : ", " + labels_after_aspect[k]);
      g.points.push_back({point, label.str()});
    }
  for (size_t i = 0; i < g.results.size(); ++i) g.records.push_back({int64_t(i), int64_t(i / 3), &g.results[i]});
  return g;
}

TEST(Summarize, AspectRatioFitPerGroupOfTheOtherValues) {
  const GroupedAspects g = grouped_aspects({"contacts.mu_w=0.5", "contacts.mu_w=1"});
  const EnsembleSummary e = summarize(g.records, g.points);
  EXPECT_FALSE(e.aspect_fit.valid);  // S0 repeats across the groups
  ASSERT_EQ(e.aspect_group_fits.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const AspectGroupFit& a = e.aspect_group_fits[k];
    EXPECT_EQ(a.group, k == 0 ? "contacts.mu_w=0.5" : "contacts.mu_w=1");
    ASSERT_TRUE(a.valid) << a.group;
    EXPECT_TRUE(a.weighted);
    EXPECT_EQ(a.fit.points, 3);
    EXPECT_NEAR(a.fit.K_mu_w, 0.1 * double(k + 1), 1e-4) << a.group;
    EXPECT_EQ(a.point_ids, (k == 0 ? std::vector<int64_t>{0, 1, 2} : std::vector<int64_t>{3, 4, 5}));
  }
  const std::string text = format_summary(e);
  EXPECT_NE(text.find("\naspect-ratio fit Gamma0 = exp(-S0 K mu_w) per group of points that differ in S0 alone:\n"
                      "  contacts.mu_w=0.5: K mu_w = 0.1000 +- "),
            std::string::npos) << text;
  EXPECT_NE(text.find(" over 3 points, weighted\n  contacts.mu_w=1: K mu_w = 0.2000 +- "), std::string::npos) << text;
  EXPECT_EQ(text.find("aspect-ratio fit: none"), std::string::npos) << text;
  // The aspect ratio alone is one group: the whole fit, no groups.
  const GroupedAspects alone = grouped_aspects({""});
  const EnsembleSummary one = summarize(alone.records, alone.points);
  EXPECT_TRUE(one.aspect_fit.valid);
  EXPECT_NEAR(one.aspect_fit.fit.K_mu_w, 0.1, 1e-4);
  EXPECT_TRUE(one.aspect_group_fits.empty());
  // Labels without the aspect ratio first (S0 varied through the layers, say) form no groups.
  const AspectEnsemble plain = aspect_ensemble({1.0, 2.0});
  EXPECT_TRUE(summarize(plain.records, plain.points).aspect_group_fits.empty());
}

// A group names its points by id, which need not be their place in the list (a shard's points,
// or a plot that colours each point by its group from /summary alone).
TEST(Summarize, AspectGroupsNameTheirPointsById) {
  GroupedAspects g = grouped_aspects({"contacts.mu_w=0.5", "contacts.mu_w=1"});
  for (PointInfo& p : g.points) p.point = 10 * p.point + 7;
  for (RunRecord& r : g.records) r.point = 10 * r.point + 7;
  std::reverse(g.points.begin(), g.points.end());
  const EnsembleSummary e = summarize(g.records, g.points);
  ASSERT_EQ(e.aspect_group_fits.size(), 2u);
  EXPECT_EQ(e.aspect_group_fits[0].point_ids, (std::vector<int64_t>{7, 17, 27}));
  EXPECT_EQ(e.aspect_group_fits[1].point_ids, (std::vector<int64_t>{37, 47, 57}));
}

// Labelled points "aspect_ratio=S0, rest", three runs each, Gamma = exp(-K S0).
GroupedAspects labelled_points(const std::vector<std::tuple<double, std::string, double>>& S0_rest_K) {
  GroupedAspects g;
  const double scatter[3] = {1e-4, -1.5e-4, 0.5e-4};
  for (const auto& [S0, rest, K] : S0_rest_K) {
    const auto point = static_cast<int64_t>(g.points.size());
    for (const double sc : scatter) g.results.push_back(fall_run(std::exp(-K * S0) * (1 + sc), S0));
    std::ostringstream label;
    label << "aspect_ratio=" << S0 << ", " << rest;
    g.points.push_back({point, label.str()});
  }
  for (size_t i = 0; i < g.results.size(); ++i) g.records.push_back({int64_t(i), int64_t(i / 3), &g.results[i]});
  return g;
}

// Points that differ in more than S0 are never pooled, even where their S0 differ (found by
// review: two lattice spacings pooled into one K mu_w between theirs); a group of one point has
// no fit, and with no group of two (a zip) nothing is fitted.
TEST(Summarize, PointsThatDifferInMoreThanS0AreNeverPooled) {
  const GroupedAspects spacings = labelled_points({{1.0, "s=1.01", 0.025}, {2.0, "s=1.01", 0.025},
                                                   {1.1, "s=1.05", 0.048}, {2.1, "s=1.05", 0.048}, {3.0, "s=1.1", 0.06}});
  const EnsembleSummary e = summarize(spacings.records, spacings.points);
  EXPECT_FALSE(e.aspect_fit.valid);
  EXPECT_EQ(e.aspect_fit.fit.points, 5);  // usable points
  ASSERT_EQ(e.aspect_group_fits.size(), 2u);  // s=1.1 has one point
  EXPECT_NEAR(e.aspect_group_fits[0].fit.K_mu_w, 0.025, 1e-4);
  EXPECT_NEAR(e.aspect_group_fits[1].fit.K_mu_w, 0.048, 1e-4);
  EXPECT_EQ(e.aspect_group_fits[0].point_ids, (std::vector<int64_t>{0, 1}));
  EXPECT_EQ(e.aspect_group_fits[1].point_ids, (std::vector<int64_t>{2, 3}));  // not s=1.1's point 4
  const GroupedAspects zipped = labelled_points({{1.0, "mu_w=0.5", 0.03}, {2.0, "mu_w=1", 0.06}});
  const EnsembleSummary z = summarize(zipped.records, zipped.points);
  EXPECT_FALSE(z.aspect_fit.valid);
  EXPECT_TRUE(z.aspect_group_fits.empty());
  EXPECT_NE(format_summary(z).find("\naspect-ratio fit: none (the points differ in more than S0, and no two in S0 alone)\n"),
            std::string::npos) << format_summary(z);
}

// The grouping both the fit and the table use: groups in order of first appearance, members
// ascending; none when the rest of the labels takes one value or a label lacks the aspect ratio.
TEST(AspectGroups, GroupPointsByTheRestOfTheirLabels) {
  const auto points = [](const std::vector<std::string>& labels) {
    std::vector<PointSummary> p(labels.size());
    for (size_t i = 0; i < labels.size(); ++i) p[i].label = labels[i];
    return p;
  };
  const std::vector<AspectGroup> g = aspect_groups(points(
      {"aspect_ratio=1, mu_w=1", "aspect_ratio=1, mu_w=0.5", "aspect_ratio=2, mu_w=1", "aspect_ratio=3, mu_w=2",
       "aspect_ratio=2, mu_w=0.5"}));
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].group, "mu_w=1");
  EXPECT_EQ(g[0].members, (std::vector<size_t>{0, 2}));
  EXPECT_EQ(g[1].group, "mu_w=0.5");
  EXPECT_EQ(g[1].members, (std::vector<size_t>{1, 4}));
  EXPECT_EQ(g[2].group, "mu_w=2");
  EXPECT_EQ(g[2].members, (std::vector<size_t>{3}));
  EXPECT_TRUE(aspect_groups(points({"aspect_ratio=1, mu_w=1", "aspect_ratio=2, mu_w=1"})).empty());
  EXPECT_TRUE(aspect_groups(points({"aspect_ratio=1", "aspect_ratio=2"})).empty());
  EXPECT_TRUE(aspect_groups(points({"aspect_ratio=1, mu_w=1", "layers=40, mu_w=0.5"})).empty());
  EXPECT_TRUE(aspect_groups(points({})).empty());
}

// With the points grouped, the invalid whole fit counts the usable points, a single run's
// too; the build before counted those a pooled fit would have weighted (2 here, not 3).
TEST(Summarize, GroupedPointsCountEveryUsablePoint) {
  GroupedAspects g = labelled_points({{1.0, "s=a", 0.03}, {2.0, "s=a", 0.03}, {3.0, "s=b", 0.05}});
  g.records.resize(7);  // point 2 keeps one run: no standard error, still usable
  const EnsembleSummary e = summarize(g.records, g.points);
  EXPECT_FALSE(e.aspect_fit.valid);
  EXPECT_EQ(e.aspect_fit.fit.points, 3);
  ASSERT_EQ(e.aspect_group_fits.size(), 1u);  // s=b has one point
  EXPECT_EQ(e.aspect_group_fits[0].fit.points, 2);
}

// A point with a single run has no standard error: it is left out of the weighted fit, which
// the other points make as if it were not there, instead of turning the fit to equal weights.
TEST(Summarize, AspectRatioFitLeavesOutPointsWithoutAnError) {
  AspectEnsemble a = aspect_ensemble({1.0, 2.0, 3.5});
  a.results.push_back(fall_run(std::exp(-0.12 * 5.0) * 1.05, 5.0));  // one run, 5 % off the law
  a.records.clear();  // the vector grew: its records are re-pointed
  for (size_t i = 0; i < a.results.size(); ++i)
    a.records.push_back({int64_t(i), int64_t(i / 3), &a.results[i]});
  a.points.push_back({3, "S0=5, one run"});
  const EnsembleSummary e = summarize(a.records, a.points);
  ASSERT_TRUE(e.aspect_fit.valid);
  EXPECT_TRUE(e.aspect_fit.weighted);
  EXPECT_EQ(e.aspect_fit.fit.points, 3);
  EXPECT_EQ(e.aspect_fit.points_without_error, 1);
  ASSERT_TRUE(std::isnan(e.points[3].gamma_stderr));
  // By hand, over points 0-2: w = (Gamma / se)^2 (se of ln Gamma), K = -sum w S0 ln Gamma /
  // sum w S0^2, its error 1/sqrt(sum w S0^2) widened by sqrt(chi^2 / 2) if that exceeds 1.
  double sww = 0.0, swy = 0.0;
  for (int i = 0; i < 3; ++i) {
    const PointSummary& p = e.points[size_t(i)];
    const double w = (p.gamma_mean / p.gamma_stderr) * (p.gamma_mean / p.gamma_stderr);
    sww += w * p.S0_mean * p.S0_mean;
    swy += w * p.S0_mean * std::log(p.gamma_mean);
  }
  const double k = -swy / sww;
  double chi2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    const PointSummary& p = e.points[size_t(i)];
    const double w = (p.gamma_mean / p.gamma_stderr) * (p.gamma_mean / p.gamma_stderr);
    const double r = std::log(p.gamma_mean) + p.S0_mean * k;
    chi2 += w * r * r;
  }
  EXPECT_NEAR(e.aspect_fit.fit.K_mu_w, k, 1e-15);
  EXPECT_NEAR(e.aspect_fit.fit.K_mu_w_stderr, std::sqrt(std::max(1.0, chi2 / 2) / sww), 1e-15);
  EXPECT_NEAR(e.aspect_fit.fit.K_mu_w, 0.12, 1e-5);  // the 5 % outlier would pull it to 0.114

  // Only one point with an error: nothing to weight by, every point with equal weights.
  std::vector<RunResult> single{fall_run(std::exp(-0.12), 1.0), fall_run(std::exp(-0.24) * 1.02, 2.0),
                                fall_run(std::exp(-0.36) * 1.01, 3.0),
                                fall_run(std::exp(-0.36) * 0.99, 3.0)};
  const std::vector<RunRecord> rec{{0, 0, &single[0]}, {1, 1, &single[1]}, {2, 2, &single[2]},
                                   {3, 2, &single[3]}};
  const std::vector<PointInfo> pts{{0, "S0=1"}, {1, "S0=2"}, {2, "S0=3"}};
  const EnsembleSummary u = summarize(rec, pts);
  ASSERT_TRUE(u.aspect_fit.valid);
  EXPECT_FALSE(u.aspect_fit.weighted);
  EXPECT_EQ(u.aspect_fit.fit.points, 3);
  EXPECT_EQ(u.aspect_fit.points_without_error, 0);
  // Equal weights: K = -sum S0 ln Gamma / sum S0^2 over the three means (point 1 is 2 % off
  // the law, so this is not what point 2 alone would give).
  double sy = 0.0;
  for (int i = 0; i < 3; ++i) sy += double(i + 1) * std::log(u.points[size_t(i)].gamma_mean);
  EXPECT_NEAR(u.aspect_fit.fit.K_mu_w, -sy / 14.0, 1e-15);
  EXPECT_GT(std::abs(u.aspect_fit.fit.K_mu_w - 0.12), 1e-3);
}

TEST(Summarize, AspectRatioFitNeedsDistinctAspectRatios) {
  const AspectEnsemble one = aspect_ensemble({2.0});
  EXPECT_FALSE(summarize(one.records, one.points).aspect_fit.valid);
  // Two points at one aspect ratio (say, two frictions) are not an aspect-ratio sweep.
  const AspectEnsemble repeated = aspect_ensemble({2.0, 2.0, 3.0});
  const EnsembleSummary e = summarize(repeated.records, repeated.points);
  EXPECT_FALSE(e.aspect_fit.valid);
  EXPECT_TRUE(std::isnan(e.aspect_fit.fit.K_mu_w));
  EXPECT_EQ(e.aspect_fit.fit.points, 3);
}

TEST(Summarize, ResultDoesNotDependOnTheOrderRunsArePassedIn) {
  AspectEnsemble a = aspect_ensemble({1.0, 2.0, 3.5, 5.0});
  for (size_t i = 0; i < a.results.size(); ++i) {
    RunResult& r = a.results[i];
    r.cpu_seconds = 0.5 + 0.1 * double(i);
    r.cracks = {crack(0.05 * double(i % 7), i % 2 == 0, 0.01 * double(i % 3))};
    r.pressure.series_dt = 1e-3;
    r.pressure.total_series = sinusoid(600 + 50 * i, 1e-3, 1.0 + double(i), 60.0);
  }
  a.results[4].status = "exception";
  const EnsembleSummary forward = summarize(a.records, a.points);

  std::vector<RunRecord> shuffled = a.records;
  std::mt19937_64 rng(7);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  std::vector<PointInfo> points_reversed(a.points.rbegin(), a.points.rend());
  expect_same_summary(summarize(shuffled, points_reversed), forward);
}

TEST(Summarize, RejectsInconsistentInput) {
  const std::vector<RunResult> runs(2, fall_run(0.8, 2.0));
  const std::vector<RunRecord> twice{{0, 0, &runs[0]}, {0, 0, &runs[1]}};
  EXPECT_THROW(summarize(twice, one_point), std::invalid_argument);
  const std::vector<RunRecord> stray{{0, 5, &runs[0]}};
  EXPECT_THROW(summarize(stray, one_point), std::invalid_argument);
  const std::vector<RunRecord> null{{0, 0, nullptr}};
  EXPECT_THROW(summarize(null, one_point), std::invalid_argument);
  const std::vector<PointInfo> dup{{0, "a"}, {0, "b"}};
  EXPECT_THROW(summarize(records(runs), dup), std::invalid_argument);
}

TEST(Summarize, PointsWithoutRunsAreReported) {
  const std::vector<RunResult> runs{fall_run(0.8, 2.0)};
  const std::vector<PointInfo> pts{{3, "late"}, {0, "early"}};
  const EnsembleSummary e = summarize(records(runs), pts);
  ASSERT_EQ(e.points.size(), 2u);
  EXPECT_EQ(e.points[0].label, "early");
  EXPECT_EQ(e.points[1].point, 3);
  EXPECT_EQ(e.points[1].runs, 0);
  EXPECT_TRUE(std::isnan(e.points[1].gamma_mean));
}

class SummaryFile : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "fallens-summary-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// A summary with every kind of content: NaNs, empty vectors, spectra, histograms.
EnsembleSummary rich_summary(std::vector<RunResult>& storage, AspectEnsemble& a) {
  a = aspect_ensemble({1.0, 2.0, 3.5});
  for (size_t i = 0; i < a.results.size(); ++i) {
    a.results[i].cracks = {crack(0.1 * double(i % 9), i % 3 != 0, 0.01)};
    a.results[i].cracks[0].lasting = i % 2 == 0;  // heights 0, 0.2, 0.4, 0.6, 0.8
    a.results[i].fall.gamma_half = a.results[i].fall.gamma + 0.01 * double(1 + i % 4);
    if (i < 3) {
      a.results[i].pressure.series_dt = 1e-3;
      // Distinct frequencies: spectra of different shape, a jackknife error of alpha above 0.
      a.results[i].pressure.total_series = sinusoid(1024, 1e-3, 1.0, 90.0 + 7.0 * double(i));
    }
  }
  storage.assign(1, fall_run(std::exp(-0.12 * 5.0), 5.0));
  storage[0].pressure.series_dt = 1e-3;  // one spectrum: NaN psd_stderr
  storage[0].pressure.total_series = sinusoid(512, 1e-3, 1.0, 90.0);
  storage[0].cracks = {crack(std::nan(""), true)};  // a crack without a height
  a.records.push_back({int64_t(a.results.size()), 7, &storage[0]});  // one run: NaN stderr
  a.points.push_back({7, "a point with a long label that the terminal table names by its id"});
  a.points.push_back({12345, "empty"});  // five digits, no runs
  const std::vector<double> left_out_cpu{1.5};  // a run a target left out
  return summarize(a.records, a.points, {}, left_out_cpu);
}

TEST_F(SummaryFile, WriteReadRoundTrip) {
  std::vector<RunResult> storage;
  AspectEnsemble a;
  const EnsembleSummary s = rich_summary(storage, a);
  ASSERT_EQ(s.points.size(), 5u);
  ASSERT_GT(s.points[0].psd_runs, 0);
  // The NaN errors of a single run's spectrum go through HDF5 as NaN (same() below).
  ASSERT_EQ(s.points[3].psd_runs, 1);
  ASSERT_FALSE(s.points[3].psd_stderr.empty());
  ASSERT_TRUE(std::isnan(s.points[3].psd_stderr[1]));
  ASSERT_GT(s.points[0].psd_alpha_jackknife_stderr, 0.0);  // a value, and the NaN of one run
  ASSERT_TRUE(std::isnan(s.points[3].psd_alpha_jackknife_stderr));
  ASSERT_GT(s.points[0].window_shift_stderr, 0.0);  // a value, and the NaN of a run without one
  ASSERT_TRUE(std::isnan(s.points[3].window_shift_mean));
  {
    h5::File f = h5::File::create(path("s.h5"));
    h5::Group g = f.root().create_group("summary");
    write_summary(g, s);
  }
  const h5::File f = h5::File::open_read(path("s.h5"));
  const h5::Group g = f.root().open_group("summary");
  expect_same_summary(read_summary(g), s);

  EXPECT_TRUE(g.has("points/0000"));
  EXPECT_TRUE(g.has("points/12345"));
  const h5::Group::Matrix t = g.read_matrix("table");
  ASSERT_EQ(t.rows, 5u);
  ASSERT_EQ(t.cols, 12u);
  EXPECT_EQ(t.data[3 * 12 + 0], 7.0);                    // point
  EXPECT_EQ(t.data[0 * 12 + 4], s.points[0].gamma_mean);  // gamma_mean
  EXPECT_TRUE(std::isnan(t.data[4 * 12 + 4]));            // no runs

  // The column names sit on the table dataset itself.
  const hid_t d = H5Dopen2(g.raw_id(), "table", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const hid_t attr = H5Aopen(d, "columns", H5P_DEFAULT);
  ASSERT_GE(attr, 0);
  const hid_t type = H5Aget_type(attr);
  char* text = nullptr;
  ASSERT_GE(H5Aread(attr, type, &text), 0);
  EXPECT_STREQ(text,
               "point,runs,ok,failed,gamma_mean,gamma_stderr,K_mu_w_mean,K_mu_w_stderr,S0_mean,"
               "cracks_total,fraction_stable_below_half,psd_alpha");
  H5free_memory(text);
  H5Tclose(type);
  H5Aclose(attr);
  H5Dclose(d);
}

// A summary written before psd_alpha_jackknife_stderr existed lacks the attribute: it reads,
// with NaN there and everything else as written.
// A summary written before the jackknife error, or the fit-window shift (0.4 and earlier), was
// added lacks them: they read as NaN.
TEST_F(SummaryFile, ASummaryWithoutTheLaterFiguresReadsWithNaN) {
  std::vector<RunResult> storage;
  AspectEnsemble a;
  const EnsembleSummary s = rich_summary(storage, a);
  {
    h5::File f = h5::File::create(path("old.h5"));
    h5::Group g = f.root().create_group("summary");
    write_summary(g, s);
  }
  {
    h5::File f = h5::File::open_rw(path("old.h5"));
    const h5::Group points = f.root().open_group("summary/points");
    ASSERT_EQ(points.children().size(), s.points.size());
    for (const std::string& name : points.children()) {
      const h5::Group g = points.open_group(name);
      ASSERT_TRUE(g.has_attr("psd_alpha_jackknife_stderr")) << name;
      ASSERT_GE(H5Adelete(g.raw_id(), "psd_alpha_jackknife_stderr"), 0) << name;
      ASSERT_GE(H5Adelete(g.raw_id(), "window_shift_mean"), 0) << name;
      ASSERT_GE(H5Adelete(g.raw_id(), "window_shift_stderr"), 0) << name;
    }
  }
  const h5::File f = h5::File::open_read(path("old.h5"));
  const EnsembleSummary back = read_summary(f.root().open_group("summary"));
  EnsembleSummary expected = s;
  for (PointSummary& p : expected.points)
    p.psd_alpha_jackknife_stderr = p.window_shift_mean = p.window_shift_stderr = std::nan("");
  expect_same_summary(back, expected);
  // The report falls back on the fit's error, and says so.
  const PointSummary& p0 = back.points[0];
  ASSERT_TRUE(p0.psd_alpha_valid);
  char line[128];
  std::snprintf(line, sizeof line, "\n  se(alpha) %-11s %#.2g fit alone (no jackknife)\n", "point 0",
                p0.psd_alpha_stderr);  // rows by id: the rich summary has a label of over 28 characters
  EXPECT_NE(format_summary(back).find(line), std::string::npos) << format_summary(back);
}

TEST_F(SummaryFile, AspectGroupFitsRoundTrip) {
  const GroupedAspects g = grouped_aspects({"contacts.mu_w=0.5", "contacts.mu_w=1"});
  const EnsembleSummary s = summarize(g.records, g.points);
  ASSERT_EQ(s.aspect_group_fits.size(), 2u);
  {
    h5::File f = h5::File::create(path("groups.h5"));
    h5::Group sg = f.root().create_group("summary");
    write_summary(sg, s);
  }
  const h5::File f = h5::File::open_read(path("groups.h5"));
  expect_same_summary(read_summary(f.root().open_group("summary")), s);
}

TEST_F(SummaryFile, EmptyEnsembleRoundTrips) {
  const EnsembleSummary s = summarize({}, {});
  {
    h5::File f = h5::File::create(path("e.h5"));
    h5::Group g = f.root().create_group("summary");
    write_summary(g, s);
  }
  const h5::File f = h5::File::open_read(path("e.h5"));
  expect_same_summary(read_summary(f.root().open_group("summary")), s);
}

TEST(FormatSummary, OneRowPerPointThenFitAndTotals) {
  std::vector<RunResult> storage;
  AspectEnsemble a;
  const EnsembleSummary s = rich_summary(storage, a);
  const std::string text = format_summary(s);
  const auto lines = std::count(text.begin(), text.end(), '\n');
  const auto with_history = std::count_if(s.points.begin(), s.points.end(), [](const PointSummary& p) {
    return !p.gamma_stderr_history.empty();
  });
  EXPECT_GT(with_history, 0);
  const auto with_alpha = std::count_if(s.points.begin(), s.points.end(),
                                        [](const PointSummary& p) { return p.psd_alpha_valid; });
  EXPECT_EQ(with_alpha, 2);  // point 0 (3 runs with a spectrum) and point 7 (one)
  const auto with_window = std::count_if(s.points.begin(), s.points.end(), [](const PointSummary& p) {
    return std::isfinite(p.window_shift_mean);
  });
  EXPECT_EQ(with_window, 3);  // the three aspect ratios
  // header, points, one line for the point with a crack without a height, fit, the point the
  // weighted fit left out, one error-against-CPU-time line per point with a history, one line
  // of the fit window's share per point with one, of the errors of alpha per point with an
  // alpha, totals and the CPU of the run a target left out; a label longer than 28 characters
  // names every row by id, and a legend line per point gives the labels
  EXPECT_EQ(lines, 1 + 5 + 5 + 1 + 1 + 1 + with_history + with_window + with_alpha + 1 + 1);
  // alpha's row shows the jackknife error; its own line both, or the fit's alone for one run.
  const PointSummary &p0 = s.points[0], &p7 = s.points[3];
  char alpha[128];
  std::snprintf(alpha, sizeof alpha, "%.2f +- %.2f\n", p0.psd_alpha, p0.psd_alpha_jackknife_stderr);
  EXPECT_NE(text.find(alpha), std::string::npos) << text;
  std::snprintf(alpha, sizeof alpha, "\n  se(alpha) %-11s %#.2g jackknife over 3 runs (fit alone %#.2g)\n",
                "point 0", p0.psd_alpha_jackknife_stderr, p0.psd_alpha_stderr);
  EXPECT_NE(text.find(alpha), std::string::npos) << text;
  std::snprintf(alpha, sizeof alpha, "\n  se(alpha) %-11s %#.2g fit alone (no jackknife)\n",
                "point 7", p7.psd_alpha_stderr);
  EXPECT_NE(text.find(alpha), std::string::npos) << text;
  EXPECT_NE(text.find("K mu_w = 0.1200 +- 0.0000 over 3 points, weighted\n  left out of it: 1 "
                      "points without a standard error of Gamma (e.g. one run)\n"),
            std::string::npos) << text;
  EXPECT_NE(text.find("\n  point 7: cracks without a height 1 (stable 1, "
                      "lasting 0) left out\n"),
            std::string::npos) << text;
  char error_line[64];
  std::snprintf(error_line, sizeof error_line, "-> %.2g after", s.points[0].gamma_stderr_history.back());
  EXPECT_NE(text.find(error_line), std::string::npos);
  EXPECT_NE(text.find("S0=1.000000"), std::string::npos);
  EXPECT_NE(text.find("3/3"), std::string::npos);
  char gamma[32];
  std::snprintf(gamma, sizeof gamma, "%.4f +- %.4f", s.points[0].gamma_mean,
                s.points[0].gamma_stderr);
  EXPECT_NE(text.find(gamma), std::string::npos);
  EXPECT_NE(text.find("\n  point 7: a point with a long label that the terminal table names by its id\n  point 12345: empty\n"),
            std::string::npos) << text;
  EXPECT_EQ(text.find("..."), std::string::npos) << text;
  EXPECT_NE(text.find("K mu_w = 0.1200"), std::string::npos);
  EXPECT_NE(text.find("runs: 10 (0 failed), CPU 10.0 s; cracks 10, lasting 5 (3 below h0/2)\n"),
            std::string::npos) << text;
  EXPECT_NE(text.find("\nruns left out beyond their point's target: 1 (1.5 CPU s); CPU spent in "
                      "all 11.5 s\n"),
            std::string::npos) << text;
  size_t start = 0, widest = 0;
  for (size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1)
    widest = std::max(widest, end - start);
  EXPECT_LE(widest, 100u);
}

// Labels are shown whole, however alike, up to 28 characters; past it the rows name points by id
// and a legend gives each label (cut to 28 characters, the wall-roughness points read alike).
TEST(FormatSummary, LabelsAreShownWholeOrByIdWithALegend) {
  const std::vector<RunResult> runs{fall_run(0.8, 2.0), fall_run(0.9, 2.0)};
  const std::vector<RunRecord> rec{{0, 0, &runs[0]}, {1, 1, &runs[1]}};
  const std::string a = "mu_w=1.0, walls=random-0.25", b = "mu_w=1.0, walls=random-0.5";
  const std::vector<PointInfo> short_labels{{0, a}, {1, b}};
  const std::string whole = format_summary(summarize(rec, short_labels));
  EXPECT_NE(whole.find("\n" + a + "  "), std::string::npos) << whole;
  EXPECT_NE(whole.find("\n" + b + "   "), std::string::npos) << whole;
  const std::string long_label = "contacts.mu_w=1.0, walls=random-0.25";
  const std::vector<PointInfo> one_long{{0, long_label}, {1, b}};
  const std::string by_id = format_summary(summarize(rec, one_long));
  EXPECT_NE(by_id.find("\npoint 0 "), std::string::npos) << by_id;
  EXPECT_NE(by_id.find("\npoint 1 "), std::string::npos) << by_id;
  EXPECT_NE(by_id.find("\n  point 0: " + long_label + "\n  point 1: " + b + "\n"), std::string::npos) << by_id;
  EXPECT_EQ(by_id.find("..."), std::string::npos) << by_id;
}

// Points at one S0 (another value swept beside the aspect ratio) give no fit, and the table says
// why: it said "needs >= 2 points ... distinct S0; 6 usable" (found by review).
TEST(FormatSummary, NoAspectFitSaysPointsShareAnS0) {
  const std::vector<RunResult> runs{fall_run(0.8, 2.0), fall_run(0.9, 2.0)};
  const std::vector<RunRecord> rec{{0, 0, &runs[0]}, {1, 1, &runs[1]}};
  const std::vector<PointInfo> pts{{0, "mu_w=1"}, {1, "mu_w=0.5"}};
  const EnsembleSummary e = summarize(rec, pts);
  EXPECT_FALSE(e.aspect_fit.valid);
  EXPECT_NE(format_summary(e).find("\naspect-ratio fit: none (needs >= 2 points with Gamma, none sharing an S0; 2 usable)\n"),
            std::string::npos) << format_summary(e);
}

}  // namespace
}  // namespace fallens

