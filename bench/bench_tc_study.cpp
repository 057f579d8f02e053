// fallens-tc-study: error against run time for the TC model (not a test). Runs the paper's
// scene (Fig. 3b; relaxation 0.05 s, fall 0.1 s) for each t_c and seed and prints, per t_c:
// wall time, collisions, TC fraction, energy residual, Gamma_0 and first-crack height with
// their standard error over seeds and their deviation from the smallest t_c that completes.
// `--csv FILE` also writes one row per run for tools/plot_tc_study.py.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "fallens/run.hpp"
#include "fallens/scene_yaml.hpp"

using namespace fallens;

namespace {

struct Stat {
  double mean = NAN, stderr_ = NAN;
  int n = 0;
};

Stat stat(const std::vector<double>& v) {
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  Stat s;
  s.n = static_cast<int>(f.size());
  if (f.empty()) return s;
  double m = 0;
  for (double x : f) m += x;
  m /= f.size();
  s.mean = m;
  if (f.size() > 1) {
    double q = 0;
    for (double x : f) q += (x - m) * (x - m);
    s.stderr_ = std::sqrt(q / (f.size() - 1) / f.size());
  }
  return s;
}

double first_crack_height(const RunResult& r) {
  double best_t = INFINITY, h = NAN;
  for (const auto& c : r.cracks)
    if (c.t_open < best_t) best_t = c.t_open, h = c.relative_height;
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_path = "scenes/duran1996.yaml", csv;
  int seeds = 4;
  std::vector<double> tcs{0.0, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4};
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--scene") && a + 1 < argc) scene_path = argv[++a];
    else if (!std::strcmp(argv[a], "--seeds") && a + 1 < argc) seeds = std::max(1, std::atoi(argv[++a]));
    else if (!std::strcmp(argv[a], "--csv") && a + 1 < argc) csv = argv[++a];
    else {
      std::printf("usage: fallens-tc-study [--scene FILE] [--seeds N] [--csv FILE]\n");
      return std::strcmp(argv[a], "--help") ? 2 : 0;
    }
  }
  Scene base = load_scene_file(scene_path);
  // Only what the study reports, but the cracks with the scene's own block rule: the default
  // bond gap (0.2 d) finds no crack in the paper's scene, so every first-crack height was NaN.
  const CrackSpec cracks = base.measure.cracks;
  base.measure = MeasurementSpec{};
  base.measure.top.enabled = base.measure.energy.enabled = true;
  base.measure.cracks = cracks;
  base.measure.cracks.enabled = true;
  FILE* out = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
  if (out) std::fprintf(out, "t_c,seed,status,wall_s,collisions,tc_fraction,energy_residual,gamma,first_crack\n");
  struct Row { double t_c; bool complete; Stat wall, events, tc, resid, gamma, crack; };
  std::vector<Row> rows;
  for (double t_c : tcs) {
    std::vector<double> wall, events, tc, resid, gamma, crack;
    bool complete = true;
    for (int s = 1; s <= seeds; ++s) {
      Scene scene = base;
      scene.stability.t_c = t_c;
      scene.protocol.seed = static_cast<uint64_t>(s);
      const RunResult r = run_scene(scene);
      const double ev = double(r.pair_collisions + r.wall_collisions + r.piston_collisions);
      complete = complete && r.status == "ok";
      wall.push_back(r.wall_seconds);
      events.push_back(ev);
      tc.push_back(r.tc_fraction);
      resid.push_back(r.energy_residual);
      gamma.push_back(r.status == "ok" ? r.fall.gamma : NAN);
      crack.push_back(r.status == "ok" ? first_crack_height(r) : NAN);
      if (out)
        std::fprintf(out, "%g,%d,%s,%.6g,%.0f,%.6g,%.6g,%.8g,%.6g\n", t_c, s, r.status.c_str(), r.wall_seconds, ev,
                     r.tc_fraction, r.energy_residual, gamma.back(), crack.back());
    }
    rows.push_back({t_c, complete, stat(wall), stat(events), stat(tc), stat(resid), stat(gamma), stat(crack)});
  }
  if (out) std::fclose(out);
  // The reference: the smallest t_c whose runs all completed.
  const Row* ref = nullptr;
  for (const auto& r : rows)
    if (r.complete && (!ref || r.t_c < ref->t_c)) ref = &r;
  std::printf("%-8s %-9s %-10s %-9s %-9s %-18s %-9s %-18s %-9s\n", "t_c/s", "wall/s", "events", "TC frac",
              "residual", "Gamma0 +- se", "dGamma0", "h_crack/h0 +- se", "dh_crack");
  for (const auto& r : rows) {
    const double dg = ref ? r.gamma.mean - ref->gamma.mean : NAN;
    const double dh = ref ? r.crack.mean - ref->crack.mean : NAN;
    std::printf("%-8.0e %-9.3f %-10.4g %-9.3g %-9.2g %.4f +- %-8.4f %-+9.4f %.3f +- %-8.3f %-+9.3f%s\n", r.t_c,
                r.wall.mean, r.events.mean, r.tc.mean, r.resid.mean, r.gamma.mean, r.gamma.stderr_, dg,
                r.crack.mean, r.crack.stderr_, dh, r.complete ? "" : "  (not all runs completed)");
  }
  for (const auto& r : rows) {
    std::printf("tc_study.%g.wall_s %.4g s\n", r.t_c, r.wall.mean);
    std::printf("tc_study.%g.gamma0_deviation %.4g 1\n", r.t_c, ref ? r.gamma.mean - ref->gamma.mean : NAN);
    std::printf("tc_study.%g.gamma0_stderr %.4g 1\n", r.t_c, r.gamma.stderr_);
  }
  if (ref) std::printf("tc_study.reference_t_c %g s\n", ref->t_c);
  return 0;
}
