#pragma once
// Synthetic runs for the run I/O tests and the plotter's test (make_sample_run_file): every
// RunResult part filled with plausible, irregular numbers, so a transposed table, a swapped
// column or a lost NaN shows, and the figures drawn from it look like a falling pile.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "fallens/initial_state.hpp"
#include "fallens/run_result.hpp"
#include "fallens/scene.hpp"

namespace fallens::testing {

// The paper's container and beads, 20 layers instead of 80 (small files, quick plots).
inline Scene sample_scene() {
  Scene s;
  s.name = "sample";
  s.particles.count = lattice_count(s.width, s.particles.diameter, s.protocol.lattice_spacing, 20);
  return s;
}

inline const char* sample_scene_yaml() {
  return "name: sample\n"
         "particles: {diameter: 1.5e-3, density: 2700, layers: 20}\n"
         "width: 0.0303\n"
         "walls: {eps: 0.98, mu: 1.0, beta0: 0.2}\n"
         "measure: {packing: {}, pressure: {}, top: {}, cracks: {}, energy: {}, snapshots: {}}\n";
}

// Only the always-present fields: a run that measured nothing and stopped early.
inline RunResult minimal_sample_run() {
  RunResult r;
  r.status = "event_rate_runaway";
  r.message = "1.2e6 events per particle and sqrt(d/g) at t = 0.0371 s (µ_w = 1)";
  r.end_time = 0.0371;
  r.pair_collisions = 123456789;
  r.wall_collisions = 2345678;
  r.piston_collisions = 34567;
  r.shell_crossings = 987654;
  r.stale_events = 4567890;
  r.tc_collisions = 1234;
  r.tc_fraction = 1234.0 / (123456789.0 + 2345678.0 + 34567.0);
  r.max_overlap = 3.7e-9;
  r.energy_residual = std::numeric_limits<double>::quiet_NaN();  // energy was not measured
  r.v_rms_t0 = 0.0498;
  r.v_rms_relaxed = 0.0821;
  r.wall_seconds = 12.5;
  r.cpu_seconds = 12.25;
  r.particles = 1562;
  return r;
}

// A pile that falls at Gamma = 0.45 g above a crack at a quarter of its height and at 0.9 g
// below it, sampled like the paper's figures.
inline RunResult full_sample_run(const Scene& scene) {
  const double g = scene.gravity, d = scene.particles.diameter, a = 0.5 * d;
  const double gamma_top = 0.45, gamma_low = 0.9;
  const ParticleArrays p0 = build_initial_state(scene);
  const size_t n = p0.size();
  double h0 = 0.0;
  for (double y : p0.y) h0 = std::max(h0, y + a);
  const double y_crack = 0.25 * h0;
  const auto y_at = [&](size_t i, double t) {
    return p0.y[i] - 0.5 * (p0.y[i] < y_crack ? gamma_low : gamma_top) * g * t * t;
  };

  RunResult r = minimal_sample_run();
  r.status = "ok";
  r.message.clear();
  r.end_time = 0.1;
  r.particles = static_cast<int64_t>(n);

  const std::vector<double> times{0.0, 0.02, 0.04, 0.06, 0.08};
  r.snapshots.times = times;
  for (double t : times) {
    Table s{n, 5, {}};
    for (size_t i = 0; i < n; ++i) {
      const double gamma = p0.y[i] < y_crack ? gamma_low : gamma_top;
      s.data.insert(s.data.end(), {p0.x[i], y_at(i, t), p0.vx[i], p0.vy[i] - gamma * g * t,
                                   0.1 * std::cos(static_cast<double>(i)) * t});
    }
    r.snapshots.positions.push_back(std::move(s));
  }

  // Packing: area fraction in bins two lattice rows high, relative to close packing, from the
  // particle centres.
  const double row = scene.protocol.lattice_spacing * d * std::sqrt(3.0) / 2.0;
  const double bin = 2.0 * row, y_lo = -0.5 * gamma_low * g * 0.08 * 0.08 - 0.5 * row;
  const size_t bins = static_cast<size_t>(std::ceil((h0 - y_lo) / bin));
  r.packing.times = times;
  for (size_t b = 0; b < bins; ++b) r.packing.heights.push_back(y_lo + (b + 0.5) * bin);
  r.packing.fraction = Table{times.size(), bins, std::vector<double>(times.size() * bins, 0.0)};
  const double close = std::numbers::pi / (2.0 * std::sqrt(3.0));
  const double disk = std::numbers::pi * a * a;
  for (size_t k = 0; k < times.size(); ++k)
    for (size_t i = 0; i < n; ++i) {
      const auto b = static_cast<size_t>(std::floor((y_at(i, times[k]) - y_lo) / bin));
      if (b < bins) r.packing.fraction.data[k * bins + b] += disk / (scene.width * bin) / close;
    }

  // Pressure: segments 6 layers high; profiles grow with depth and time, with zeros where the
  // pile has left the wall (which a log-scale plot must cope with).
  const double seg = 6.0 * row;
  PressureResult& pr = r.pressure;
  pr.segment_height = seg;
  for (double y = 0.0; y < h0; y += seg) pr.segment_bottoms.push_back(y);
  const size_t segs = pr.segment_bottoms.size();
  pr.window = 0.01;
  pr.profile_times = {0.02, 0.04, 0.06, 0.08};
  pr.left_profile = Table{pr.profile_times.size(), segs, {}};
  pr.right_profile = Table{pr.profile_times.size(), segs, {}};
  for (size_t k = 0; k < pr.profile_times.size(); ++k)
    for (size_t s = 0; s < segs; ++s) {
      const double depth = 1.0 - pr.segment_bottoms[s] / h0;
      const double p = s + 2 * k >= segs + 2 ? 0.0 : 0.05 * depth * (1.0 + 3.0 * k);
      pr.left_profile.data.push_back(p);
      pr.right_profile.data.push_back(0.9 * p + 1e-3 * static_cast<double>(s));
    }
  pr.series_dt = 1e-3;
  const size_t samples = 80;
  pr.left_series = Table{segs, samples, {}};
  pr.right_series = Table{segs, samples, {}};
  pr.total_series.assign(samples, 0.0);
  for (size_t s = 0; s < segs; ++s)
    for (size_t k = 0; k < samples; ++k) {
      const double left = 0.02 * (1.0 + std::sin(0.3 * k + s)) / (1.0 + s);
      const double right = 0.02 * (1.0 + std::cos(0.2 * k - s)) / (1.0 + s);
      pr.left_series.data.push_back(left);
      pr.right_series.data.push_back(right);
      pr.total_series[k] += (left + right) * seg;
    }

  for (double t = 0.0; t <= 0.1 + 1e-12; t += 5e-4) {
    r.top.t.push_back(t);
    r.top.h_top.push_back(h0 - 0.5 * gamma_top * g * t * t);
    r.top.h_bottom.push_back(-0.5 * gamma_low * g * t * t);
    r.top.h_cm.push_back(0.05 - 0.5 * gamma_low * g * t * t);
  }

  Crack stable;
  stable.t_open = 0.021;
  stable.height = y_crack;
  stable.relative_height = y_crack / h0;
  stable.mass_below = 0.3;
  stable.stable = true;
  stable.predicted_stable = true;
  stable.lasting = true;
  for (double t = 0.021; t <= 0.1; t += 0.01) {
    stable.t.push_back(t);
    stable.width.push_back(0.5 * (gamma_low - gamma_top) * g * (t * t - 0.021 * 0.021));
  }
  Crack closed;
  closed.t_open = 0.043;
  closed.height = 0.8 * h0;
  closed.relative_height = 0.8;
  closed.mass_below = 0.75;
  closed.t_close = 0.058;
  closed.t = {0.043, 0.05, 0.058};
  closed.width = {1.5e-3, 1.9e-3, 0.0};
  Crack glimpse;  // seen once, never measured: an empty width series
  glimpse.t_open = 0.07;
  glimpse.height = 0.5 * h0;
  glimpse.relative_height = 0.5;
  glimpse.mass_below = 0.55;
  glimpse.t_close = 0.07;
  r.cracks = {stable, closed, glimpse};

  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.blocks.t = {0.02, 0.03, 0.04};
  r.blocks.gamma = Table{3, 2, {0.45, nan, 0.9, 0.5, 0.92, 0.49}};
  r.blocks.product = {0.45, 0.45, 0.9 * 0.49 * 1.01};
  r.blocks.product_residual = {0.0, 0.0, 0.01};

  for (int k = 0; k <= 10; ++k) {
    const double t = 0.01 * k;
    r.energy.t.push_back(t);
    r.energy.kinetic.push_back(1e-5 * (1.0 + 40.0 * t * t));
    r.energy.rotational.push_back(1e-7 * t);
    r.energy.potential.push_back(-2e-4 * t * t);
    r.energy.dissipated.push_back(3e-5 * t);
  }
  r.energy.max_residual = 2.5e-12;
  r.energy_residual = r.energy.max_residual;

  r.fall.gamma = gamma_top;
  r.fall.gamma_stderr = 0.004;
  r.fall.K_mu_w = 0.121;
  r.fall.K_mu_w_stderr = 0.003;
  r.fall.h0 = h0;
  r.fall.S0 = h0 / scene.width;
  r.fall.t_fit_end = 0.021;
  r.fall.points = 43;
  r.fall.gamma_half = gamma_top + 0.03;
  r.fall.rms_residual = 2.5e-4;
  return r;
}

}  // namespace fallens::testing
