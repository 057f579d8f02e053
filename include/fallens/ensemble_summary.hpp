// Ensemble statistics over finished runs (DESIGN.md section 3): per parameter point, the mean
// fall acceleration Gamma and K mu_w with their standard errors, crack-height histograms and the
// fraction of stable cracks below h0/2 (paper III B), the ensemble-averaged Welch spectrum of the
// total wall pressure with its power-law slope, and how the error of Gamma shrinks with the CPU
// time spent; across points, K mu_w from Gamma0 = exp(-S0 K mu_w) (paper Eq. 7).
//
// Pure functions of plain RunResults: no MPI, no HDF5 (summary_io.hpp writes the result).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fallens/continuum_model.hpp"
#include "fallens/run_result.hpp"

namespace fallens {

// One finished run. `index` is the run's index in the ensemble (unique), `point` the parameter
// point it belongs to; result must stay valid during summarize().
struct RunRecord {
  int64_t index;
  int64_t point;
  const RunResult* result;
};

struct PointInfo {
  int64_t point;
  std::string label;  // what makes the point, e.g. "geometry.layers=80"
};

struct SummaryOptions {
  size_t welch_segment = 256;         // samples per Welch segment
  double welch_overlap = 0.5;         // fraction of a segment shared by neighbours
  int histogram_bins = 10;            // on [0, 1] of height / h0
  double slope_f_min_factor = 2.0;    // slope fit from this times the lowest nonzero bin ...
  double slope_f_max_fraction = 0.25; // ... up to this fraction of the Nyquist frequency
};

// Statistics of one point. "ok runs" are those with status "ok"; every other run is counted in
// failed_runs and contributes nothing else, except its CPU seconds to cumulative_cpu_seconds.
struct PointSummary {
  int64_t point = 0;
  std::string label;
  int64_t runs = 0, ok_runs = 0, failed_runs = 0;

  // Means over the ok runs whose fall fit gave a finite value (each quantity separately: a fit
  // with Gamma <= 0 has a finite gamma but NaN K_mu_w); S0_mean over the runs with finite gamma,
  // the same runs as gamma_mean. stderr = standard_error() across runs (not the per-run fit
  // errors). NaN without such runs (stderr: with fewer than 2).
  double gamma_mean = 0.0, gamma_stderr = 0.0;
  double K_mu_w_mean = 0.0, K_mu_w_stderr = 0.0;
  double S0_mean = 0.0;
  // The fit window's share (FallSummary::gamma_half): the mean over the same runs of
  // gamma_half - gamma, and its standard error; a shift far beyond gamma_stderr says that Gamma
  // is not constant over the fall and that gamma_mean is set by protocol.t_end. Runs without a
  // gamma_half (files of 0.4 and earlier) are left out; NaN without any.
  double window_shift_mean = 0.0, window_shift_stderr = 0.0;

  // Cracks of ok runs. stable_below_half counts stable cracks with relative_height < 1/2; the
  // paper predicts all stable cracks there. A crack whose relative_height is NaN (a file that
  // does not hold it) cannot be placed: it counts in cracks_total and stable_cracks, and in
  // cracks_without_height and stable_without_height, but in no histogram and no fraction.
  // fraction = stable_below_half / (stable_cracks - stable_without_height), NaN when no stable
  // crack has a height.
  int64_t cracks_total = 0, stable_cracks = 0, stable_below_half = 0;
  double fraction_stable_below_half = 0.0;
  int64_t cracks_without_height = 0, stable_without_height = 0;
  // Lasting cracks (Crack::lasting, open 0.4 sqrt(d/g) or more), and those below h0/2: the
  // cracks a camera would see, not the gaps that rattle open for an analysis or two.
  // lasting_below_half is out of lasting_cracks - lasting_without_height.
  int64_t lasting_cracks = 0, lasting_below_half = 0, lasting_without_height = 0;

  // Histograms of relative_height on histogram_bins equal bins over [0, 1]: bin k holds
  // edges[k] <= x < edges[k+1], the last bin also x = 1. Heights outside [0, 1] (the pile has
  // dilated, or the gap centre sits below the lowest row, by the time a crack is seen) count in
  // the edge bins so every crack with a height is counted; NaN heights are not counted, in the
  // counts or in the densities' totals. "First" is the crack of each run with the smallest
  // t_open (the first in the list on a tie; a run whose first crack has no height adds none);
  // "stable" is every stable crack, "lasting" every lasting crack. density = counts / (total
  // counted * bin width), so it integrates to 1; all zeros when nothing was counted.
  std::vector<double> histogram_edges;
  std::vector<int64_t> first_crack_counts, stable_crack_counts, lasting_crack_counts;
  std::vector<double> first_crack_density, stable_crack_density, lasting_crack_density;

  // Welch PSD of pressure.total_series (the force on both walls, N), N^2/Hz, of every ok run
  // with at least welch_segment samples (psd_runs of them), averaged bin by bin; psd_stderr is
  // the standard error of that mean (NaN for a single run, as standard_error()). All empty when
  // psd_runs = 0. psd_alpha is the slope of the mean spectrum, P ~ f^-alpha, fitted over
  // [psd_fit_f_min, psd_fit_f_max] (Hz, from the options); NaN and psd_alpha_valid = false with
  // fewer than 4 usable bins there.
  // Two errors of alpha: psd_alpha_stderr is the fit's, from the mean spectrum's scatter about
  // the power law; it leaves out the seed-to-seed scatter of alpha and is itself low because
  // adjacent Welch bins are correlated. psd_alpha_jackknife_stderr is the leave-one-run-out
  // jackknife over the psd_runs spectra (jackknife_slope_stderr, spectra.hpp), which includes
  // both: the error to quote. NaN for fewer than 2 spectra or when a leave-one-out fit is
  // invalid, and when read from a file written before it existed.
  std::vector<double> psd_frequency, psd_mean, psd_stderr;
  int64_t psd_runs = 0;
  double psd_alpha = 0.0, psd_alpha_stderr = 0.0, psd_alpha_jackknife_stderr = 0.0;
  bool psd_alpha_valid = false;
  double psd_fit_f_min = 0.0, psd_fit_f_max = 0.0;

  // Error against cost: entry j is taken when the (j+2)-th run with a finite gamma (index order)
  // is done. gamma_stderr_history[j] is the standard error of gamma over those j+2 runs, and
  // cumulative_cpu_seconds[j] the CPU seconds of every run of the point up to and including that
  // one, failed runs too, since their time was spent as well (runs a target left out come after
  // the point's last kept run and are in none). The last entry is gamma_stderr.
  std::vector<double> cumulative_cpu_seconds, gamma_stderr_history;
};

// The aspect-ratio fit over one group of points (see EnsembleSummary::aspect_group_fits).
struct AspectGroupFit {
  std::string group;  // what the group's points share, e.g. "contacts.mu_w=0.5"
  std::vector<int64_t> point_ids;  // the group's points, ascending (those fitted and the rest)
  ExpFit fit{};
  bool valid = false, weighted = false;
  int64_t points_without_error = 0;
};

struct EnsembleSummary {
  std::vector<PointSummary> points;  // ascending point id
  // K mu_w by fit_K_mu_w_across_aspect_ratios() of (S0_mean, gamma_mean) over the usable
  // points, those with finite gamma_mean > 0 and finite S0_mean (group ""). Valid only with at
  // least 2 usable points whose S0 values are pairwise distinct: two points whose S0 differ by no
  // more than the sum of their run-to-run standard deviations of S0 are the same aspect ratio
  // varied in something else (friction, say), and one law through them would mix piles that need
  // not share K mu_w. When at least 2 usable points have a gamma_stderr > 0, the fit is weighted
  // over those, and the usable points without one (a single run: NaN) are left out of it and
  // counted in points_without_error; with fewer, there is nothing to weight by and the fit takes
  // every usable point with equal weights. fit.points is the number of points fitted. When
  // invalid, fit is {NaN, NaN, number of usable points}, unweighted.
  AspectGroupFit aspect_fit{};
  // When the points differ in more than S0 (aspect_groups() is not empty), aspect_fit is
  // invalid, and this holds the same fit for each group of at least two points that differ in
  // S0 alone, in the order the groups first appear. Empty otherwise; also when every group is a
  // single point (a zip of the aspect ratio with others).
  std::vector<AspectGroupFit> aspect_group_fits;
  int64_t runs = 0, failed_runs = 0;
  // Runs that were computed but are not among the runs summarised: target_standard_error left
  // them out (they ran beyond the count their point's pilot fixed, in flight when it fell, or in
  // a shard). They count here and in cpu_seconds, nowhere else.
  int64_t left_out_runs = 0;
  double cpu_seconds = 0.0;       // the CPU spent: every run, failed and left-out ones included
  double kept_cpu_seconds = 0.0;  // that of the runs summarised alone (failed ones included)
};

// Runs are taken in ascending index whatever order they are passed in, so the result depends on
// the set of runs only. left_out_cpu_seconds holds the CPU seconds of each run that was
// computed but left out of `runs` (left_out_runs, cpu_seconds). Throws std::invalid_argument
// for a null result, a repeated run index or point id, a run whose point is not in `points`, a
// run with a pressure series of at least welch_segment samples but no positive series_dt, runs
// of one point with different series_dt (their spectra have no common frequency axis), and
// invalid Welch options. Points without runs appear with runs = 0 and NaN statistics.
EnsembleSummary summarize(std::span<const RunRecord> runs, std::span<const PointInfo> points,
                          const SummaryOptions& options = {},
                          std::span<const double> left_out_cpu_seconds = {});

// A point label's part after its aspect ratio, "aspect_ratio=VALUE, REST" -> "REST" ("" for
// "aspect_ratio=VALUE" alone), or nothing for a label that does not start with it. The plan
// puts the aspect ratio first, and its value is a number, with no comma.
std::optional<std::string> aspect_group_of(const std::string& label);

// Points that share what aspect_group_of() leaves of their labels: they differ in S0 alone.
struct AspectGroup {
  std::string group;
  std::vector<size_t> members;  // indices into the points, ascending
};
// The groups of `points` when they differ in more than S0: every label starts with the aspect
// ratio (the plan's first dimension) and the rest takes at least two values. The groups come in
// the order they first appear. Empty when the points differ in S0 alone, or are not labelled so.
std::vector<AspectGroup> aspect_groups(std::span<const PointSummary> points);

// Sample standard deviation (n - 1) over sqrt(n); NaN for fewer than 2 values.
double standard_error(std::span<const double> values);

// target_standard_error, decided on a sweep point's runs in seed order, so that where a point
// stops depends on its runs' results alone and never on which finished first. Stein's
// two-stage rule: the first kTargetPilotRuns finite values (the pilot) fix the count
// n = max(pilot, ceil((s0 / target)^2)) from their sample sd s0, and the point keeps its first
// n finite values: the smallest k such that the first k runs have all finished and hold n
// finite values. A failed run has a NaN value and counts as finished. Returns k, or -1 while
// the pilot or the n values are not all in (and so for a point that never has them: it keeps
// all its runs). Stopping instead at the first prefix whose own standard error meets the target
// (the rule before version 0.3) stops most often where the spread happens to be low: simulated
// with normal values, it reported standard errors low by a third, and one standard error
// covered the true mean 55 % of the time instead of 68 %.
inline constexpr size_t kTargetPilotRuns = 8;
struct TargetRun {
  bool finished = false;
  double value = 0.0;
};
int64_t target_cut(std::span<const TargetRun> runs_in_seed_order, double target);

}  // namespace fallens
