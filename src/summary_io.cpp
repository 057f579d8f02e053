#include "fallens/summary_io.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace fallens {
namespace {

constexpr const char* kTableColumns =
    "point,runs,ok,failed,gamma_mean,gamma_stderr,K_mu_w_mean,K_mu_w_stderr,S0_mean,"
    "cracks_total,fraction_stable_below_half,psd_alpha";
constexpr size_t kTableWidth = 12;

std::string point_group_name(int64_t point) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%04" PRId64, point);
  return buf;
}

void write_point(h5::Group& g, const PointSummary& p) {
  g.set_attr("point", p.point);
  g.set_attr("label", p.label);
  g.set_attr("runs", p.runs);
  g.set_attr("ok_runs", p.ok_runs);
  g.set_attr("failed_runs", p.failed_runs);
  g.set_attr("gamma_mean", p.gamma_mean);
  g.set_attr("gamma_stderr", p.gamma_stderr);
  g.set_attr("K_mu_w_mean", p.K_mu_w_mean);
  g.set_attr("K_mu_w_stderr", p.K_mu_w_stderr);
  g.set_attr("S0_mean", p.S0_mean);
  g.set_attr("window_shift_mean", p.window_shift_mean);
  g.set_attr("window_shift_stderr", p.window_shift_stderr);
  g.set_attr("cracks_total", p.cracks_total);
  g.set_attr("stable_cracks", p.stable_cracks);
  g.set_attr("stable_below_half", p.stable_below_half);
  g.set_attr("fraction_stable_below_half", p.fraction_stable_below_half);
  g.set_attr("lasting_cracks", p.lasting_cracks);
  g.set_attr("lasting_below_half", p.lasting_below_half);
  g.set_attr("cracks_without_height", p.cracks_without_height);
  g.set_attr("stable_without_height", p.stable_without_height);
  g.set_attr("lasting_without_height", p.lasting_without_height);
  g.set_attr("psd_runs", p.psd_runs);
  g.set_attr("psd_alpha", p.psd_alpha);
  g.set_attr("psd_alpha_stderr", p.psd_alpha_stderr);
  g.set_attr("psd_alpha_jackknife_stderr", p.psd_alpha_jackknife_stderr);
  g.set_attr("psd_alpha_valid", int64_t{p.psd_alpha_valid ? 1 : 0});
  g.set_attr("psd_fit_f_min", p.psd_fit_f_min);
  g.set_attr("psd_fit_f_max", p.psd_fit_f_max);
  g.write("histogram_edges", p.histogram_edges);
  g.write("first_crack_counts", p.first_crack_counts);
  g.write("stable_crack_counts", p.stable_crack_counts);
  g.write("first_crack_density", p.first_crack_density);
  g.write("stable_crack_density", p.stable_crack_density);
  g.write("lasting_crack_counts", p.lasting_crack_counts);
  g.write("lasting_crack_density", p.lasting_crack_density);
  g.write("psd_frequency", p.psd_frequency);
  g.write("psd_mean", p.psd_mean);
  g.write("psd_stderr", p.psd_stderr);
  g.write("cumulative_cpu_seconds", p.cumulative_cpu_seconds);
  g.write("gamma_stderr_history", p.gamma_stderr_history);
}

PointSummary read_point(const h5::Group& g) {
  PointSummary p;
  p.point = g.attr_int("point");
  p.label = g.attr_string("label");
  p.runs = g.attr_int("runs");
  p.ok_runs = g.attr_int("ok_runs");
  p.failed_runs = g.attr_int("failed_runs");
  p.gamma_mean = g.attr_double("gamma_mean");
  p.gamma_stderr = g.attr_double("gamma_stderr");
  p.K_mu_w_mean = g.attr_double("K_mu_w_mean");
  p.K_mu_w_stderr = g.attr_double("K_mu_w_stderr");
  p.S0_mean = g.attr_double("S0_mean");
  // Files of 0.4 and earlier have no window shift.
  p.window_shift_mean = g.attr_double_or_nan("window_shift_mean");
  p.window_shift_stderr = g.attr_double_or_nan("window_shift_stderr");
  p.cracks_total = g.attr_int("cracks_total");
  p.stable_cracks = g.attr_int("stable_cracks");
  p.stable_below_half = g.attr_int("stable_below_half");
  p.fraction_stable_below_half = g.attr_double("fraction_stable_below_half");
  p.lasting_cracks = g.attr_int("lasting_cracks");
  p.lasting_below_half = g.attr_int("lasting_below_half");
  p.cracks_without_height = g.attr_int("cracks_without_height");
  p.stable_without_height = g.attr_int("stable_without_height");
  p.lasting_without_height = g.attr_int("lasting_without_height");
  p.psd_runs = g.attr_int("psd_runs");
  p.psd_alpha = g.attr_double("psd_alpha");
  p.psd_alpha_stderr = g.attr_double("psd_alpha_stderr");
  // Files written before the jackknife error was added have none.
  p.psd_alpha_jackknife_stderr = g.attr_double_or_nan("psd_alpha_jackknife_stderr");
  p.psd_alpha_valid = g.attr_int("psd_alpha_valid") != 0;
  p.psd_fit_f_min = g.attr_double("psd_fit_f_min");
  p.psd_fit_f_max = g.attr_double("psd_fit_f_max");
  p.histogram_edges = g.read_doubles("histogram_edges");
  p.first_crack_counts = g.read_int64s("first_crack_counts");
  p.stable_crack_counts = g.read_int64s("stable_crack_counts");
  p.first_crack_density = g.read_doubles("first_crack_density");
  p.stable_crack_density = g.read_doubles("stable_crack_density");
  p.lasting_crack_counts = g.read_int64s("lasting_crack_counts");
  p.lasting_crack_density = g.read_doubles("lasting_crack_density");
  p.psd_frequency = g.read_doubles("psd_frequency");
  p.psd_mean = g.read_doubles("psd_mean");
  p.psd_stderr = g.read_doubles("psd_stderr");
  p.cumulative_cpu_seconds = g.read_doubles("cumulative_cpu_seconds");
  p.gamma_stderr_history = g.read_doubles("gamma_stderr_history");
  return p;
}

// "0.8612 +- 0.0021" (with `digits` decimals), or "--" when the value is missing; an error that
// is missing (one run) is left out rather than printed as NaN.
std::string value_with_error(double v, double err, int digits = 4) {
  if (!std::isfinite(v)) return "--";
  char buf[64];
  if (std::isfinite(err))
    std::snprintf(buf, sizeof buf, "%.*f +- %.*f", digits, v, digits, err);
  else
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// A point's label, or its id if it has none.
std::string label_of(const PointSummary& p) { return p.label.empty() ? std::to_string(p.point) : p.label; }

// One aspect-ratio fit's attributes, PREFIX + valid, K_mu_w, K_mu_w_stderr, points, weighted,
// points_without_error: the whole fit's on /summary with "aspect_fit_", a group's without.
void write_aspect_fit(h5::Group& g, const std::string& prefix, const AspectGroupFit& a) {
  g.set_attr(prefix + "valid", int64_t{a.valid ? 1 : 0});
  g.set_attr(prefix + "K_mu_w", a.fit.K_mu_w);
  g.set_attr(prefix + "K_mu_w_stderr", a.fit.K_mu_w_stderr);
  g.set_attr(prefix + "points", a.fit.points);
  g.set_attr(prefix + "weighted", int64_t{a.weighted ? 1 : 0});
  g.set_attr(prefix + "points_without_error", a.points_without_error);
}

AspectGroupFit read_aspect_fit(const h5::Group& g, const std::string& prefix) {
  AspectGroupFit a;
  a.valid = g.attr_int(prefix + "valid") != 0;
  a.fit.K_mu_w = g.attr_double(prefix + "K_mu_w");
  a.fit.K_mu_w_stderr = g.attr_double(prefix + "K_mu_w_stderr");
  a.fit.points = static_cast<int>(g.attr_int(prefix + "points"));
  a.weighted = g.attr_int(prefix + "weighted") != 0;
  a.points_without_error = g.attr_int(prefix + "points_without_error");
  return a;
}

}  // namespace

void write_summary(h5::Group& summary_group, const EnsembleSummary& s) {
  h5::Group& g = summary_group;
  g.set_attr("runs", s.runs);
  g.set_attr("failed_runs", s.failed_runs);
  g.set_attr("point_count", s.points.size());
  g.set_attr("left_out_runs", s.left_out_runs);
  g.set_attr("cpu_seconds", s.cpu_seconds);
  g.set_attr("kept_cpu_seconds", s.kept_cpu_seconds);
  write_aspect_fit(g, "aspect_fit_", s.aspect_fit);
  g.set_attr("aspect_group_count", static_cast<int64_t>(s.aspect_group_fits.size()));
  for (size_t k = 0; k < s.aspect_group_fits.size(); ++k) {
    h5::Group ag = g.create_group("aspect_groups/" + point_group_name(static_cast<int64_t>(k)));
    ag.set_attr("group", s.aspect_group_fits[k].group);
    ag.write("point_ids", s.aspect_group_fits[k].point_ids);
    write_aspect_fit(ag, "", s.aspect_group_fits[k]);
  }

  std::vector<double> table;
  table.reserve(s.points.size() * kTableWidth);
  for (const PointSummary& p : s.points) {
    h5::Group pg = g.create_group("points/" + point_group_name(p.point));
    write_point(pg, p);
    for (double x : {double(p.point), double(p.runs), double(p.ok_runs), double(p.failed_runs),
                     p.gamma_mean, p.gamma_stderr, p.K_mu_w_mean, p.K_mu_w_stderr, p.S0_mean,
                     double(p.cracks_total), p.fraction_stable_below_half, p.psd_alpha})
      table.push_back(x);
  }
  g.write_matrix("table", table, s.points.size(), kTableWidth);
  g.set_dataset_attr("table", "columns", kTableColumns);
}

EnsembleSummary read_summary(const h5::Group& summary_group) {
  const h5::Group& g = summary_group;
  EnsembleSummary s;
  s.runs = g.attr_int("runs");
  s.failed_runs = g.attr_int("failed_runs");
  s.left_out_runs = g.attr_int("left_out_runs");
  s.cpu_seconds = g.attr_double("cpu_seconds");
  s.kept_cpu_seconds = g.attr_double("kept_cpu_seconds");
  s.aspect_fit = read_aspect_fit(g, "aspect_fit_");
  // Files written before 0.5.3 have no aspect groups.
  const int64_t groups = g.has_attr("aspect_group_count") ? g.attr_int("aspect_group_count") : 0;
  for (int64_t k = 0; k < groups; ++k) {
    const h5::Group ag = g.open_group("aspect_groups/" + point_group_name(k));
    AspectGroupFit a = read_aspect_fit(ag, "");
    a.group = ag.attr_string("group");
    // The groups' point ids came in 0.5.4; a reader of a 0.5.3 file knows the groups only by name.
    if (ag.has("point_ids")) a.point_ids = ag.read_int64s("point_ids");
    s.aspect_group_fits.push_back(std::move(a));
  }
  // An ensemble without points writes no points/ group: create_group makes it with the first.
  if (g.has("points")) {
    const h5::Group points = g.open_group("points");
    for (const std::string& name : points.children())
      s.points.push_back(read_point(points.open_group(name)));
  }
  // Names sort as text, which is numeric order only while ids have at most 4 digits.
  std::sort(s.points.begin(), s.points.end(),
            [](const PointSummary& a, const PointSummary& b) { return a.point < b.point; });
  const int64_t expected = g.attr_int("point_count");
  if (int64_t(s.points.size()) != expected)
    throw h5::Error("h5: '" + g.path() + "' in '" + g.file_path() + "' holds " +
                    std::to_string(s.points.size()) + " point groups, point_count says " +
                    std::to_string(expected));
  return s;
}

std::string format_summary(const EnsembleSummary& s) {
  // Labels are shown whole up to kMaxLabel characters (a row within 100 columns). Past it
  // the rows name points by id and a legend gives the labels: cut to a width, the three
  // wall-roughness points with mu_w = 1 all read "contacts.mu_w=1.0, walls=...".
  constexpr size_t kMaxLabel = 28;
  size_t label_width = 5;
  for (const PointSummary& p : s.points) label_width = std::max(label_width, label_of(p).size());
  const bool by_id = label_width > kMaxLabel;
  const auto row_name = [by_id](const PointSummary& p) { return by_id ? "point " + std::to_string(p.point) : label_of(p); };
  if (by_id) {
    label_width = 5;
    for (const PointSummary& p : s.points) label_width = std::max(label_width, row_name(p).size());
  }

  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-*s %7s  %-16s  %-16s  %-11s  %s\n", int(label_width), "point",
                "ok/runs", "Gamma", "K mu_w", "stable<h0/2", "alpha");
  out += line;
  for (const PointSummary& p : s.points) {
    const std::string label = row_name(p);
    const std::string runs = std::to_string(p.ok_runs) + "/" + std::to_string(p.runs);
    // Out of the stable cracks with a height: those without one are listed below the table.
    const int64_t placed = p.stable_cracks - p.stable_without_height;
    const std::string stable = placed > 0 ? std::to_string(p.stable_below_half) + "/" +
                                                std::to_string(placed)
                                          : std::string("--");
    // The jackknife error over runs when there is one; the se(alpha) lines below say which.
    const double alpha_err = std::isfinite(p.psd_alpha_jackknife_stderr)
                                 ? p.psd_alpha_jackknife_stderr
                                 : p.psd_alpha_stderr;
    const std::string alpha = p.psd_alpha_valid ? value_with_error(p.psd_alpha, alpha_err, 2)
                                                : std::string("--");
    std::snprintf(
        line, sizeof line, "%-*s %7s  %-16s  %-16s  %-11s  %s\n", int(label_width), label.c_str(),
        runs.c_str(), value_with_error(p.gamma_mean, p.gamma_stderr).c_str(),
        value_with_error(p.K_mu_w_mean, p.K_mu_w_stderr).c_str(), stable.c_str(), alpha.c_str());
    out += line;
  }
  if (by_id)
    for (const PointSummary& p : s.points) out += "  " + row_name(p) + ": " + label_of(p) + "\n";
  for (const PointSummary& p : s.points) {
    if (p.cracks_without_height == 0) continue;
    std::snprintf(line, sizeof line,
                  "  %s: cracks without a height %" PRId64 " (stable %" PRId64 ", lasting %" PRId64
                  ") left out\n",
                  row_name(p).c_str(), p.cracks_without_height,
                  p.stable_without_height, p.lasting_without_height);
    out += line;
  }
  if (s.aspect_fit.valid) {
    std::snprintf(line, sizeof line,
                  "aspect-ratio fit Gamma0 = exp(-S0 K mu_w): K mu_w = %s over %d points, %s\n",
                  value_with_error(s.aspect_fit.fit.K_mu_w, s.aspect_fit.fit.K_mu_w_stderr).c_str(),
                  s.aspect_fit.fit.points, s.aspect_fit.weighted ? "weighted" : "equal weights");
    out += line;
    if (s.aspect_fit.points_without_error > 0) {
      std::snprintf(line, sizeof line,
                    "  left out of it: %" PRId64 " points without a standard error of Gamma (e.g. one run)\n",
                    s.aspect_fit.points_without_error);
      out += line;
    }
  } else if (s.aspect_group_fits.empty()) {
    // Points that differ in more than S0 are never fitted together; with none left in a group
    // of two (a zip), nothing is fitted.
    const bool mixed = !aspect_groups(s.points).empty();
    if (mixed)
      out += "aspect-ratio fit: none (the points differ in more than S0, and no two in S0 alone)\n";
    else {
      std::snprintf(line, sizeof line,
                    "aspect-ratio fit: none (needs >= 2 points with Gamma, none sharing an S0; %d usable)\n",
                    s.aspect_fit.fit.points);
      out += line;
    }
  } else {
    out += "aspect-ratio fit Gamma0 = exp(-S0 K mu_w) per group of points that differ in S0 alone:\n";
    for (const AspectGroupFit& a : s.aspect_group_fits) {
      std::string how;
      if (a.valid)
        how = "K mu_w = " + value_with_error(a.fit.K_mu_w, a.fit.K_mu_w_stderr) + " over " +
              std::to_string(a.fit.points) + " points, " + (a.weighted ? "weighted" : "equal weights") +
              (a.points_without_error > 0 ? " (" + std::to_string(a.points_without_error) + " without an error left out)" : "");
      else
        how = "none (" + std::to_string(a.fit.points) + " usable)";
      out += "  " + a.group + ": " + how + "\n";
    }
  }
  // Error against run time: the standard error of Gamma after the first and the last run.
  for (const PointSummary& p : s.points) {
    const auto& se = p.gamma_stderr_history;
    if (se.empty()) continue;
    std::snprintf(line, sizeof line, "  se(Gamma) %-*s %.2g after %.3g CPU s -> %.2g after %.3g CPU s\n",
                  int(label_width), row_name(p).c_str(),
                  se.front(), p.cumulative_cpu_seconds.front(), se.back(), p.cumulative_cpu_seconds.back());
    out += line;
  }
  // The fit window's share of Gamma (Eq. 7 takes Gamma constant; the ED pile's is not): the
  // mean shift when each run is fitted over the first half of its window.
  for (const PointSummary& p : s.points) {
    if (!std::isfinite(p.window_shift_mean)) continue;
    std::snprintf(line, sizeof line, "  window    %-*s Gamma changes by %s with half the fit window\n",
                  int(label_width), row_name(p).c_str(),
                  value_with_error(p.window_shift_mean, p.window_shift_stderr, 3).c_str());
    out += line;
  }
  // Both errors of alpha: the jackknife over runs (seed-to-seed scatter and correlated bins in)
  // and the fit's alone, which is low; a row above shows the first when there is one.
  for (const PointSummary& p : s.points) {
    if (!p.psd_alpha_valid) continue;
    const std::string shown = row_name(p);
    if (std::isfinite(p.psd_alpha_jackknife_stderr))
      std::snprintf(line, sizeof line,
                    "  se(alpha) %-*s %#.2g jackknife over %" PRId64 " runs (fit alone %#.2g)\n",
                    int(label_width), shown.c_str(), p.psd_alpha_jackknife_stderr, p.psd_runs,
                    p.psd_alpha_stderr);
    else
      std::snprintf(line, sizeof line, "  se(alpha) %-*s %#.2g fit alone (no jackknife)\n",
                    int(label_width), shown.c_str(), p.psd_alpha_stderr);
    out += line;
  }
  // Lasting cracks (open >= 0.4 sqrt(d/g)) over all points: the cracks a camera would see.
  int64_t cracks = 0, lasting = 0, lasting_low = 0, lasting_unplaced = 0;
  for (const PointSummary& p : s.points) {
    cracks += p.cracks_total;
    lasting += p.lasting_cracks;
    lasting_low += p.lasting_below_half;
    lasting_unplaced += p.lasting_without_height;
  }
  std::string unplaced;
  if (lasting_unplaced > 0) unplaced = ", " + std::to_string(lasting_unplaced) + " without a height";
  std::snprintf(line, sizeof line,
                "runs: %" PRId64 " (%" PRId64 " failed), CPU %.1f s; cracks %" PRId64 ", lasting %" PRId64
                " (%" PRId64 " below h0/2%s)\n",
                s.runs, s.failed_runs, s.kept_cpu_seconds, cracks, lasting, lasting_low, unplaced.c_str());
  out += line;
  if (s.left_out_runs > 0) {
    std::snprintf(line, sizeof line,
                  "runs left out beyond their point's target: %" PRId64 " (%.1f CPU s); CPU spent "
                  "in all %.1f s\n",
                  s.left_out_runs, s.cpu_seconds - s.kept_cpu_seconds, s.cpu_seconds);
    out += line;
  }
  return out;
}

}  // namespace fallens
