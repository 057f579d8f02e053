// A deterministic randomized sweep of small extreme scenes (ctest label `stress`): the engine's
// promise that every scene validation accepts ends with status ok or a named watchdog cause,
// within bounded time, with no NaN and no overlap beyond stability.overlap_tolerance. The
// scenes are written as YAML and go through parse_scene_text, so what is swept is exactly what
// a user could run; scenes it refuses are skipped and counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <ostream>
#include <string>

#include "fallens/config_error.hpp"
#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/scene_yaml.hpp"
#include "fuzz_draw.hpp"

using namespace fallens;
using fallens::testing::Draw;
using fallens::testing::from_environment;

namespace fallens {
// Failures name the status ("interrupted"), not its bytes.
void PrintTo(RunStatus status, std::ostream* os) { *os << to_string(status); }
}  // namespace fallens

namespace {

// Scene k is drawn from seed k. 1500 scenes take about 4 s in a Release build. A longer sweep
// for a campaign (e.g. in the sanitizer build): FALLENS_FUZZ_FIRST=K FALLENS_FUZZ_SCENES=M runs
// scenes K .. K+M-1 instead of 0 .. 1499.
constexpr uint64_t kScenes = 1500;
constexpr int64_t kMaxEvents = 300'000;  // bounds every scene, whatever its dynamics
// A scene's wall time. The slowest of 6000 took 0.23 s in Release; the rest is room for Debug
// builds and a loaded machine.
constexpr double kMaxSeconds = 5.0;
constexpr double kMinAccepted = 0.6;  // the sweep must mostly run, not mostly be refused

// Round-trips exactly: the scene run is the one the YAML says.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// "eps: .., mu: .., beta0: .." under the given key names.
std::string coefficients(Draw& g, const char* eps, const char* mu, const char* beta0) {
  return std::string(eps) + ": " + num(g.edgy(0, 1)) + ", " + mu + ": " + num(g.edgy(0, 2)) +
         ", " + beta0 + ": " + num(g.edgy(-1, 1));
}

// Everything but the walls' maps, whose bands must lie within the span the geometry gives.
std::string geometry_yaml(Draw& g, uint64_t k) {
  const int64_t count = g.chance(0.3) ? g.i(1, 5) : g.i(1, 200);
  const double spacing = g.chance(0.2) ? 1.0 : g.u(1.0, 1.5);
  // Just above one d (a single column), whole rows that fit exactly, or anything up to 30 d.
  const double r = g.u();
  double width_d = r < 0.15   ? 1.0 + std::pow(10.0, g.u(-9, -1))
                   : r < 0.3 ? 1.0 + spacing * double(g.i(1, 20))
                             : g.u(1.0, 30.0);
  width_d = std::max(width_d, 1.0 + 1e-9);
  const double gravities[] = {0.0, 9.81, 100.0};
  const double t_cs[] = {0.0, 1e-9, 1e-6, 1e-4};
  const bool remove_piston = g.chance(0.7);

  std::string y = "name: fuzz" + std::to_string(k) + "\n";
  y += "particles: {count: " + std::to_string(count) + "}\n";
  y += "width_d: " + num(width_d) + "\n";
  y += "gravity: " + num(gravities[g.i(0, 2)]) + "\n";
  y += "contacts: {" + coefficients(g, "eps", "mu", "beta0") + ", " +
       coefficients(g, "eps_w", "mu_w", "beta0w") + "}\n";
  if (!remove_piston) y += "piston: {" + coefficients(g, "eps", "mu", "beta0") + "}\n";
  y += "protocol:\n";
  y += "  lattice_spacing_d: " + num(spacing) + "\n";
  y += "  v0: " + num(g.chance(0.15) ? 0.0 : g.u(0, 1)) + "\n";
  y += "  t_relax: " + num(g.chance(0.3) ? 0.0 : g.u(0, 0.02)) + "\n";
  y += "  t_end: " + num(g.u(0.001, 0.02)) + "\n";
  y += std::string("  remove_piston: ") + (remove_piston ? "true" : "false") + "\n";
  // Validation refuses a rescale of a pile at rest: some of these are the skipped scenes.
  if (g.chance(0.25)) y += "  v_rms_at_removal: " + num(g.u(0.001, 1.0)) + "\n";
  y += "  seed: " + std::to_string(g.bits()) + "\n";
  y += "stability:\n";
  y += "  t_c: " + num(t_cs[g.i(0, 3)]) + "\n";
  y += "  max_events: " + std::to_string(kMaxEvents) + "\n";
  return y;
}

// 1..3 segments or strips (in m) strictly inside `span`, each with its own coefficients.
std::string bands_yaml(Draw& g, const WallSpan& span, bool strips, const std::string& indent) {
  // Shrunk by a hair, so that the centre +- half width validation computes cannot round out.
  const double margin = 1e-9 * (span.hi - span.lo), lo = span.lo + margin, hi = span.hi - margin;
  std::string y = indent + (strips ? "strips:\n" : "segments:\n");
  for (int64_t n = g.i(1, 3); n > 0; --n) {
    double a = g.u(lo, hi), b = g.u(lo, hi);
    if (a > b) std::swap(a, b);
    if (!(b > a)) b = hi;
    y += indent + "  - {";
    y += strips ? "y_s: " + num(0.5 * (a + b)) + ", width: " + num(b - a)
                : "from: " + num(a) + ", to: " + num(b);
    y += ", " + coefficients(g, "eps_w", "mu_w", "beta0w") + "}\n";
  }
  return y;
}

// Uniform walls (contacts.eps_w..), shared bands, or different bands on the left and right.
std::string walls_yaml(Draw& g, const Scene& geometry) {
  const WallSpan span = wall_span(geometry);
  switch (g.i(0, 3)) {
    case 0: return "";
    case 1: return "walls:\n" + bands_yaml(g, span, false, "  ");
    case 2: return "walls:\n" + bands_yaml(g, span, true, "  ");
    default:
      return "walls:\n  left:\n" + bands_yaml(g, span, false, "    ") + "  right:\n" +
             bands_yaml(g, span, true, "    ");
  }
}

// The scene the YAML describes, or nothing if validation refuses it.
std::optional<Scene> accepted(const std::string& yaml) {
  try {
    return parse_scene_text(yaml, "fuzz.yaml");
  } catch (const ConfigError&) {
    return std::nullopt;
  }
}

struct Outcome {
  StopReason stop;
  EngineCounters counters;
  Snapshot last;
  bool piston = false;
  double end_time = 0, wall_s = 0;
};

Outcome run(const Scene& s) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  Engine e(s, build_initial_state(s));
  // A hang becomes a failed scene (status interrupted, too slow) instead of a ctest timeout.
  e.set_stop_check([&] { return seconds() > 2 * kMaxSeconds; });
  Outcome out;
  out.stop = e.run();
  out.counters = e.counters();
  out.last = e.snapshot();
  out.piston = e.piston_present();
  out.end_time = e.time();
  out.wall_s = seconds();
  return out;
}

bool all_finite(const Snapshot& p) {
  for (size_t i = 0; i < p.x.size(); ++i)
    if (!std::isfinite(p.x[i] + p.y[i] + p.vx[i] + p.vy[i] + p.w[i])) return false;
  return true;
}

// The deepest overlap in the snapshot, in units of d: of two particles (all pairs, N <= 200),
// of a particle with a lateral wall, or with the piston while it is there.
double worst_overlap(const Scene& s, const Snapshot& p, bool piston) {
  const double d = s.particles.diameter, a = s.radius();
  double worst = 0.0;
  for (size_t i = 0; i < p.x.size(); ++i) {
    worst = std::max({worst, (a - p.x[i]) / d, (p.x[i] - (s.width - a)) / d});
    if (piston) worst = std::max(worst, (a - p.y[i]) / d);
    for (size_t j = i + 1; j < p.x.size(); ++j)
      worst = std::max(worst, (d - std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j])) / d);
  }
  return worst;
}

// The promise, whatever the status.
void expect_sound(const Scene& s, const Outcome& o) {
  const double tol = s.stability.overlap_tolerance;
  EXPECT_TRUE(o.stop.ok() || !o.stop.message.empty())
      << "unnamed stop " << to_string(o.stop.status);
  EXPECT_NE(o.stop.status, RunStatus::kInterrupted) << "the wall-time guard stopped it";
  if (o.stop.ok()) {
    EXPECT_EQ(o.end_time, s.protocol.t_end) << "ok before t_end";
  }
  EXPECT_TRUE(all_finite(o.last)) << "NaN or infinity in the final state";
  EXPECT_LE(worst_overlap(s, o.last, o.piston), tol) << "final state";
  EXPECT_LE(o.counters.max_overlap, tol) << "at a collision";
  EXPECT_LT(o.wall_s, kMaxSeconds) << "bounded time";
}

}  // namespace

TEST(FuzzScenes, AcceptedScenesEndOkOrNamedWithinTolerance) {
  const uint64_t first = from_environment("FALLENS_FUZZ_FIRST", 0);
  const uint64_t scenes = from_environment("FALLENS_FUZZ_SCENES", kScenes);
  std::map<std::string, int> per_status;
  int skipped = 0, ran = 0;
  for (uint64_t k = first; k < first + scenes; ++k) {
    Draw g(k);
    std::string yaml = geometry_yaml(g, k);
    const std::optional<Scene> geometry = accepted(yaml);
    std::optional<Scene> scene;
    if (geometry) scene = accepted(yaml += walls_yaml(g, *geometry));
    if (!scene) {
      ++skipped;
      continue;
    }
    SCOPED_TRACE("fuzz scene " + std::to_string(k) + ":\n" + yaml);
    try {
      const Outcome o = run(*scene);
      expect_sound(*scene, o);
      ++per_status[std::string(to_string(o.stop.status))];
      ++ran;
    } catch (const std::exception& ex) {  // an accepted scene must not throw either
      ADD_FAILURE() << "threw: " << ex.what();
    }
  }
  std::string counts;
  for (const auto& [status, n] : per_status) counts += " " + status + " " + std::to_string(n);
  std::printf("  %d of %llu scenes (from %llu) accepted and run, %d refused by validation; status:%s\n",
              ran, (unsigned long long)scenes, (unsigned long long)first, skipped, counts.c_str());
  EXPECT_GE(ran, kMinAccepted * double(scenes)) << "too few scenes ran";
}
