#include "fallens/ensemble_summary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "fallens/spectra.hpp"

namespace fallens {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

double mean_or_nan(std::span<const double> v) {
  return v.empty() ? nan : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

// Sample standard deviation, NaN for fewer than 2 values.
double sample_sd(std::span<const double> v) {
  if (v.size() < 2) return nan;
  const double m = mean_or_nan(v);
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / double(v.size() - 1));
}

// Welch estimators keyed by (segment length, dt): FFTW plans are made once per key and reused for
// every run that shares it. dt is compared exactly: runs of one scene carry bit-identical values.
class WelchCache {
 public:
  explicit WelchCache(double overlap) : overlap_(overlap) {}
  const WelchEstimator& get(size_t n, double dt) {
    auto it = cache_.find({n, dt});
    if (it == cache_.end())
      it = cache_.emplace(std::pair{n, dt}, WelchEstimator(n, dt, overlap_)).first;
    return it->second;
  }

 private:
  double overlap_;
  std::map<std::pair<size_t, double>, WelchEstimator> cache_;
};

struct Histogram {
  std::vector<int64_t> counts;
  std::vector<double> density;
};

Histogram histogram(std::span<const double> edges, std::span<const double> values) {
  const size_t bins = edges.size() - 1;
  Histogram h{std::vector<int64_t>(bins, 0), std::vector<double>(bins, 0.0)};
  int64_t total = 0;
  for (double x : values) {
    if (std::isnan(x)) continue;
    // upper_bound against the stored edges, so a value lands in the bin its printed edges
    // claim (k/bins in floating point), not in the one floor(x * bins) would pick.
    const auto above = std::upper_bound(edges.begin(), edges.end(), x) - edges.begin();
    const auto bin = std::clamp<std::ptrdiff_t>(above - 1, 0, std::ptrdiff_t(bins) - 1);
    ++h.counts[size_t(bin)];
    ++total;
  }
  if (total > 0)
    for (size_t k = 0; k < bins; ++k)
      h.density[k] = double(h.counts[k]) / (double(total) * (edges[k + 1] - edges[k]));
  return h;
}

// The per-point fall statistics gathered in index order.
struct FallSamples {
  std::vector<double> gamma, K_mu_w, S0;
  std::vector<double> window_shift;  // gamma_half - gamma
  std::vector<double> cumulative_cpu;  // CPU of the point's runs so far, at each gamma sample
};

void summarize_point(PointSummary& s, std::span<const RunRecord* const> runs,
                     const SummaryOptions& o, WelchCache& welch, double& S0_sd) {
  s.runs = int64_t(runs.size());
  FallSamples fall;
  std::vector<double> first_heights, stable_heights, lasting_heights;
  std::vector<Spectrum> spectra;
  double dt_of_spectra = 0.0;
  double cpu = 0.0;

  for (const RunRecord* rec : runs) {
    const RunResult& r = *rec->result;
    cpu += r.cpu_seconds;
    if (r.status != "ok") {
      ++s.failed_runs;
      continue;
    }
    ++s.ok_runs;

    if (std::isfinite(r.fall.gamma)) {
      fall.gamma.push_back(r.fall.gamma);
      fall.S0.push_back(r.fall.S0);
      fall.cumulative_cpu.push_back(cpu);
      if (std::isfinite(r.fall.gamma_half)) fall.window_shift.push_back(r.fall.gamma_half - r.fall.gamma);
    }
    if (std::isfinite(r.fall.K_mu_w)) fall.K_mu_w.push_back(r.fall.K_mu_w);

    const Crack* first = nullptr;
    for (const Crack& c : r.cracks) {
      ++s.cracks_total;
      if (!first || c.t_open < first->t_open) first = &c;
      // A crack without a height is neither below nor above h0/2: it is counted apart, so that
      // it sits in no fraction's denominator while it cannot be in the numerator.
      const bool has_height = !std::isnan(c.relative_height);
      s.cracks_without_height += !has_height;
      if (c.stable) {
        ++s.stable_cracks;
        s.stable_without_height += !has_height;
        stable_heights.push_back(c.relative_height);
        if (c.relative_height < 0.5) ++s.stable_below_half;
      }
      if (c.lasting) {
        ++s.lasting_cracks;
        s.lasting_without_height += !has_height;
        lasting_heights.push_back(c.relative_height);
        if (c.relative_height < 0.5) ++s.lasting_below_half;
      }
    }
    if (first) first_heights.push_back(first->relative_height);

    const std::vector<double>& p = r.pressure.total_series;
    if (p.size() >= o.welch_segment) {
      const double dt = r.pressure.series_dt;
      if (!(dt > 0.0) || !std::isfinite(dt))
        throw std::invalid_argument("summarize: run " + std::to_string(rec->index) +
                                    " has a pressure series but series_dt is not positive");
      if (spectra.empty()) {
        dt_of_spectra = dt;
      } else if (dt != dt_of_spectra) {
        throw std::invalid_argument(
            "summarize: point " + std::to_string(s.point) + ": run " + std::to_string(rec->index) +
            " samples pressure every " + std::to_string(dt) + " s, earlier runs every " +
            std::to_string(dt_of_spectra) + " s; their spectra cannot be averaged");
      }
      spectra.push_back(welch.get(o.welch_segment, dt).estimate(p));
    }
  }

  s.gamma_mean = mean_or_nan(fall.gamma);
  s.gamma_stderr = standard_error(fall.gamma);
  s.K_mu_w_mean = mean_or_nan(fall.K_mu_w);
  s.K_mu_w_stderr = standard_error(fall.K_mu_w);
  s.S0_mean = mean_or_nan(fall.S0);
  s.window_shift_mean = mean_or_nan(fall.window_shift);
  s.window_shift_stderr = standard_error(fall.window_shift);
  S0_sd = fall.S0.size() < 2 ? 0.0 : sample_sd(fall.S0);
  const int64_t stable_with_height = s.stable_cracks - s.stable_without_height;
  s.fraction_stable_below_half =
      stable_with_height > 0 ? double(s.stable_below_half) / double(stable_with_height) : nan;

  const int bins = o.histogram_bins;
  s.histogram_edges.resize(size_t(bins) + 1);
  for (int k = 0; k <= bins; ++k) s.histogram_edges[size_t(k)] = double(k) / double(bins);
  Histogram first_h = histogram(s.histogram_edges, first_heights);
  Histogram stable_h = histogram(s.histogram_edges, stable_heights);
  s.first_crack_counts = std::move(first_h.counts);
  s.first_crack_density = std::move(first_h.density);
  s.stable_crack_counts = std::move(stable_h.counts);
  s.stable_crack_density = std::move(stable_h.density);
  Histogram lasting_h = histogram(s.histogram_edges, lasting_heights);
  s.lasting_crack_counts = std::move(lasting_h.counts);
  s.lasting_crack_density = std::move(lasting_h.density);

  s.psd_runs = int64_t(spectra.size());
  s.psd_alpha = s.psd_alpha_stderr = s.psd_alpha_jackknife_stderr = nan;
  s.psd_fit_f_min = s.psd_fit_f_max = nan;
  s.psd_alpha_valid = false;
  if (!spectra.empty()) {
    MeanSpectrum m = mean_spectrum(spectra);
    s.psd_fit_f_min = o.slope_f_min_factor * m.frequency.at(1);
    s.psd_fit_f_max = o.slope_f_max_fraction * 0.5 / dt_of_spectra;
    const Spectrum mean{m.frequency, m.mean, m.count};
    const SlopeFit fit = fit_power_law_slope(mean, s.psd_fit_f_min, s.psd_fit_f_max);
    s.psd_alpha = fit.alpha;
    s.psd_alpha_stderr = fit.alpha_stderr;
    s.psd_alpha_valid = fit.valid;
    s.psd_alpha_jackknife_stderr =
        jackknife_slope_stderr(spectra, s.psd_fit_f_min, s.psd_fit_f_max);
    s.psd_frequency = std::move(m.frequency);
    s.psd_mean = std::move(m.mean);
    s.psd_stderr = std::move(m.stderr_);
  }

  // Recomputed from each prefix rather than updated incrementally, so the last entry is exactly
  // gamma_stderr; quadratic in the runs of a point, which for event-driven runs of seconds to
  // hours each is never the cost that matters.
  const std::span<const double> g(fall.gamma);
  for (size_t k = 2; k <= g.size(); ++k) {
    s.gamma_stderr_history.push_back(standard_error(g.first(k)));
    s.cumulative_cpu_seconds.push_back(fall.cumulative_cpu[k - 1]);
  }
}

void validate(const SummaryOptions& o) {
  // WelchEstimator checks the segment and overlap itself, but only once some run has a long
  // enough series; options this wrong should fail whatever the runs hold.
  if (o.welch_segment < 2)
    throw std::invalid_argument("summarize: welch_segment must be at least 2");
  if (!(o.welch_overlap >= 0.0 && o.welch_overlap < 1.0))
    throw std::invalid_argument("summarize: welch_overlap must be in [0, 1)");
  if (o.histogram_bins < 1) throw std::invalid_argument("summarize: histogram_bins must be >= 1");
  if (!(o.slope_f_min_factor >= 0.0) || !(o.slope_f_max_fraction > 0.0))
    throw std::invalid_argument("summarize: the slope fit band must be positive");
}

bool usable_for_aspect_fit(const PointSummary& p) {
  return std::isfinite(p.gamma_mean) && p.gamma_mean > 0.0 && std::isfinite(p.S0_mean);
}

// The aspect-ratio fit over the points `members` (indices into e.points), as documented at
// EnsembleSummary::aspect_fit.
AspectGroupFit fit_aspect_ratios(const EnsembleSummary& e, std::span<const double> S0_sd,
                                 std::span<const size_t> members) {
  std::vector<double> S0, gamma, err, sd;
  for (const size_t i : members) {
    const PointSummary& p = e.points[i];
    if (usable_for_aspect_fit(p)) {
      S0.push_back(p.S0_mean);
      gamma.push_back(p.gamma_mean);
      err.push_back(p.gamma_stderr);
      sd.push_back(S0_sd[i]);
    }
  }
  AspectGroupFit out;
  out.fit = {nan, nan, int(S0.size())};
  if (S0.size() < 2) return out;
  for (size_t i = 0; i < S0.size(); ++i)
    for (size_t j = i + 1; j < S0.size(); ++j)
      if (std::abs(S0[i] - S0[j]) <= sd[i] + sd[j]) return out;

  // Weighted by the points that have an error. A point without one (a single run: NaN) has no
  // weight a least-squares fit could give it: equal weights for all would give it, and a point
  // of 16 seeds, the same say, and switch the whole fit to the scatter-based error because of
  // one run. So it is left out, and counted. With fewer than 2 points that have an error there
  // is nothing to weight by, and the fit takes every point with equal weights.
  std::vector<double> wS0, wgamma, werr;
  for (size_t i = 0; i < S0.size(); ++i)
    if (std::isfinite(err[i]) && err[i] > 0.0) {
      wS0.push_back(S0[i]);
      wgamma.push_back(gamma[i]);
      werr.push_back(err[i]);
    }
  out.weighted = wS0.size() >= 2;
  out.fit = out.weighted ? fit_K_mu_w_across_aspect_ratios(wS0, wgamma, werr)
                         : fit_K_mu_w_across_aspect_ratios(S0, gamma, {});
  out.valid = std::isfinite(out.fit.K_mu_w);
  out.points_without_error = out.weighted ? int64_t(S0.size() - wS0.size()) : 0;
  return out;
}

void fit_aspect_ratios(EnsembleSummary& e, std::span<const double> S0_sd) {
  const std::vector<AspectGroup> groups = aspect_groups(e.points);
  if (groups.empty()) {
    std::vector<size_t> all(e.points.size());
    std::iota(all.begin(), all.end(), size_t{0});
    e.aspect_fit = fit_aspect_ratios(e, S0_sd, all);
    return;
  }
  // The points differ in more than S0: one law through them all would mix piles that need not
  // share K mu_w (found by review: aspect_ratio x lattice_spacing_d pooled 0.0452 where the two
  // spacings gave 0.0249 and 0.0478).
  e.aspect_fit = AspectGroupFit{};
  e.aspect_fit.fit = {nan, nan, int(std::count_if(e.points.begin(), e.points.end(), usable_for_aspect_fit))};
  for (const AspectGroup& group : groups) {
    if (group.members.size() < 2) continue;  // a zip's groups are single points
    AspectGroupFit fit = fit_aspect_ratios(e, S0_sd, group.members);
    fit.group = group.group;
    for (const size_t i : group.members) fit.point_ids.push_back(e.points[i].point);
    e.aspect_group_fits.push_back(std::move(fit));
  }
}

}  // namespace

double standard_error(std::span<const double> values) {
  return values.size() < 2 ? nan : sample_sd(values) / std::sqrt(double(values.size()));
}

int64_t target_cut(std::span<const TargetRun> runs_in_seed_order, double target) {
  std::vector<double> values;
  double needed = static_cast<double>(kTargetPilotRuns);
  for (size_t k = 0; k < runs_in_seed_order.size(); ++k) {
    const TargetRun& r = runs_in_seed_order[k];
    if (!r.finished) return -1;
    if (!std::isfinite(r.value)) continue;
    values.push_back(r.value);
    if (values.size() == kTargetPilotRuns) {
      const double ratio = sample_sd(values) / target;
      needed = std::max(needed, std::ceil(ratio * ratio));
    }
    if (values.size() >= kTargetPilotRuns && static_cast<double>(values.size()) >= needed)
      return static_cast<int64_t>(k) + 1;
  }
  return -1;
}

std::optional<std::string> aspect_group_of(const std::string& label) {
  constexpr std::string_view kAspect = "aspect_ratio=";
  if (!label.starts_with(kAspect)) return std::nullopt;
  const size_t comma = label.find(", ");
  return comma == std::string::npos ? std::string() : label.substr(comma + 2);
}

std::vector<AspectGroup> aspect_groups(std::span<const PointSummary> points) {
  std::vector<AspectGroup> groups;  // in order of first appearance
  std::map<std::string, size_t> at;
  for (size_t i = 0; i < points.size(); ++i) {
    const std::optional<std::string> group = aspect_group_of(points[i].label);
    if (!group) return {};
    const auto [it, fresh] = at.try_emplace(*group, groups.size());
    if (fresh) groups.push_back({*group, {}});
    groups[it->second].members.push_back(i);
  }
  if (groups.size() < 2) return {};
  return groups;
}

EnsembleSummary summarize(std::span<const RunRecord> runs, std::span<const PointInfo> points,
                          const SummaryOptions& options,
                          std::span<const double> left_out_cpu_seconds) {
  validate(options);

  std::vector<const PointInfo*> infos;
  for (const PointInfo& p : points) infos.push_back(&p);
  std::sort(infos.begin(), infos.end(),
            [](const PointInfo* a, const PointInfo* b) { return a->point < b->point; });
  std::map<int64_t, std::vector<const RunRecord*>> by_point;
  for (size_t i = 0; i < infos.size(); ++i) {
    if (i > 0 && infos[i]->point == infos[i - 1]->point)
      throw std::invalid_argument("summarize: point " + std::to_string(infos[i]->point) +
                                  " is listed twice");
    by_point[infos[i]->point];  // every listed point gets a slot, so unknown points stand out
  }

  std::vector<const RunRecord*> ordered;
  for (const RunRecord& r : runs) ordered.push_back(&r);
  std::sort(ordered.begin(), ordered.end(),
            [](const RunRecord* a, const RunRecord* b) { return a->index < b->index; });

  EnsembleSummary e;
  for (size_t i = 0; i < ordered.size(); ++i) {
    const RunRecord& r = *ordered[i];
    if (i > 0 && r.index == ordered[i - 1]->index)
      throw std::invalid_argument("summarize: run " + std::to_string(r.index) + " is given twice");
    if (!r.result)
      throw std::invalid_argument("summarize: run " + std::to_string(r.index) + " has no result");
    const auto it = by_point.find(r.point);
    if (it == by_point.end())
      throw std::invalid_argument("summarize: run " + std::to_string(r.index) +
                                  " belongs to unknown point " + std::to_string(r.point));
    it->second.push_back(&r);
    ++e.runs;
    if (r.result->status != "ok") ++e.failed_runs;
    e.kept_cpu_seconds += r.result->cpu_seconds;
  }
  // The runs left out were paid for too: what the ensemble cost is more than its statistics'.
  e.left_out_runs = int64_t(left_out_cpu_seconds.size());
  e.cpu_seconds = std::accumulate(left_out_cpu_seconds.begin(), left_out_cpu_seconds.end(),
                                  e.kept_cpu_seconds);

  WelchCache welch(options.welch_overlap);
  std::vector<double> S0_sd(infos.size());
  e.points.resize(infos.size());
  for (size_t i = 0; i < infos.size(); ++i) {
    e.points[i].point = infos[i]->point;
    e.points[i].label = infos[i]->label;
    summarize_point(e.points[i], by_point.at(infos[i]->point), options, welch, S0_sd[i]);
  }
  fit_aspect_ratios(e, S0_sd);
  return e;
}

}  // namespace fallens
