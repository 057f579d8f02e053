#include "fallens/scene_yaml.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "fallens/config_error.hpp"
#include "fallens/initial_state.hpp"

using namespace fallens;

namespace {

const std::string kSource = FALLENS_SOURCE_DIR;

void expect_same(const ContactCoefficients& a, const ContactCoefficients& b, const char* what) {
  EXPECT_EQ(a.eps, b.eps) << what;
  EXPECT_EQ(a.mu, b.mu) << what;
  EXPECT_EQ(a.beta0, b.beta0) << what;
}

void expect_same(const WallFrictionMap& a, const WallFrictionMap& b, const char* what) {
  expect_same(a.base(), b.base(), what);
  ASSERT_EQ(a.edges().size(), b.edges().size()) << what;
  for (size_t k = 0; k < a.edges().size(); ++k) EXPECT_EQ(a.edges()[k], b.edges()[k]) << what;
  ASSERT_EQ(a.values().size(), b.values().size()) << what;
  for (size_t k = 0; k < a.values().size(); ++k) expect_same(a.values()[k], b.values()[k], what);
}

// Every field of a Scene, compared exactly: a round trip must not lose a bit.
void expect_same(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.particles.diameter, b.particles.diameter);
  EXPECT_EQ(a.particles.density, b.particles.density);
  EXPECT_EQ(a.particles.count, b.particles.count);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.gravity, b.gravity);
  expect_same(a.pair, b.pair, "pair");
  expect_same(a.left_wall, b.left_wall, "left wall");
  expect_same(a.right_wall, b.right_wall, "right wall");
  expect_same(a.piston, b.piston, "piston");
  const ProtocolSpec &p = a.protocol, &q = b.protocol;
  EXPECT_EQ(p.lattice_spacing, q.lattice_spacing);
  EXPECT_EQ(p.v0, q.v0);
  EXPECT_EQ(p.t_relax, q.t_relax);
  EXPECT_EQ(p.t_end, q.t_end);
  EXPECT_EQ(p.remove_piston, q.remove_piston);
  EXPECT_EQ(p.seed, q.seed);
  const StabilitySpec &s = a.stability, &t = b.stability;
  EXPECT_EQ(s.t_c, t.t_c);
  EXPECT_EQ(s.overlap_tolerance, t.overlap_tolerance);
  EXPECT_EQ(s.max_rate_per_particle, t.max_rate_per_particle);
  EXPECT_EQ(s.max_events, t.max_events);
  const MeasurementSpec &m = a.measure, &n = b.measure;
  EXPECT_EQ(m.packing.enabled, n.packing.enabled);
  EXPECT_EQ(m.packing.times, n.packing.times);
  EXPECT_EQ(m.packing.bin_height, n.packing.bin_height);
  EXPECT_EQ(m.pressure.enabled, n.pressure.enabled);
  EXPECT_EQ(m.pressure.segment_layers, n.pressure.segment_layers);
  EXPECT_EQ(m.pressure.window, n.pressure.window);
  EXPECT_EQ(m.pressure.profile_times, n.pressure.profile_times);
  EXPECT_EQ(m.pressure.series_dt, n.pressure.series_dt);
  EXPECT_EQ(m.top.enabled, n.top.enabled);
  EXPECT_EQ(m.top.dt, n.top.dt);
  EXPECT_EQ(m.cracks.enabled, n.cracks.enabled);
  EXPECT_EQ(m.cracks.dt, n.cracks.dt);
  EXPECT_EQ(m.cracks.bin_height, n.cracks.bin_height);
  EXPECT_EQ(m.cracks.bond_gap, n.cracks.bond_gap);
  EXPECT_EQ(m.cracks.min_gap, n.cracks.min_gap);
  EXPECT_EQ(m.energy.enabled, n.energy.enabled);
  EXPECT_EQ(m.energy.dt, n.energy.dt);
  EXPECT_EQ(m.snapshots.enabled, n.snapshots.enabled);
  EXPECT_EQ(m.snapshots.times, n.snapshots.times);
}

Scene round_trip(const Scene& s) {
  const std::string yaml = scene_to_yaml(s);
  const Scene back = parse_scene_text(yaml, "round-trip.yaml");
  EXPECT_EQ(scene_to_yaml(back), yaml);  // and the emitted form is a fixed point
  return back;
}

std::string error_of(const std::string& text) {
  try {
    (void)parse_scene_text(text, "bad.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// The coefficients on the left wall at height y (in units of d) of the scene.
const ContactCoefficients& left_at(const Scene& s, double y_d) {
  return s.left_wall.at(y_d * s.particles.diameter);
}

}  // namespace

TEST(SceneYaml, DuranFileHasThePaperValues) {
  const Scene s = load_scene_file(kSource + "/scenes/duran1996.yaml");
  const double d = 1.5e-3;
  EXPECT_EQ(s.name, "duran1996");
  EXPECT_EQ(s.particles.diameter, d);
  EXPECT_EQ(s.particles.count, 1562);
  EXPECT_DOUBLE_EQ(s.width, 20.2 * d);
  EXPECT_EQ(s.protocol.lattice_spacing, 1.01);
  EXPECT_EQ(s.pair, (ContactCoefficients{0.99, 0.5, 0.2}));
  for (const WallFrictionMap* wall : {&s.left_wall, &s.right_wall}) {
    EXPECT_TRUE(wall->uniform());
    EXPECT_EQ(wall->base(), (ContactCoefficients{0.98, 1.0, 0.2}));
  }
  EXPECT_EQ(s.protocol.v0, 0.06);
  EXPECT_EQ(s.protocol.t_relax, 0.05);
  EXPECT_EQ(s.protocol.t_end, 0.1);
  EXPECT_TRUE(s.protocol.remove_piston);
  EXPECT_EQ(s.protocol.v_rms_at_removal, 0.05);  // "v(t = 0) ~ 0.05 m/s" (Fig. 3b)
  EXPECT_EQ(s.stability.t_c, 1e-9);  // the t_c study: within the standard error of TC off
  EXPECT_EQ(s.gravity, 9.81);
  const MeasurementSpec& m = s.measure;
  EXPECT_TRUE(m.packing.enabled && m.pressure.enabled && m.top.enabled && m.cracks.enabled &&
              m.energy.enabled && m.snapshots.enabled);
  EXPECT_EQ(m.snapshots.times, (std::vector<double>{0, 0.02, 0.04, 0.06, 0.08}));
  EXPECT_EQ(m.pressure.window, 0.01);
  EXPECT_EQ(m.pressure.segment_layers, 6.0);
  // "about 80 layers" (81 rows, the last one holding 2) and S0 ~ 3.5 (Fig. 3b).
  EXPECT_EQ(lattice_layers(s.width, d, 1.01, s.particles.count), 81);
  EXPECT_NEAR(initial_aspect_ratio(s), 3.5, 0.05);
}

// Numbers are read by std::from_chars where it reads the whole text, and by yaml-cpp
// otherwise: every text must read as yaml-cpp alone reads it, to the bit, or be refused as it
// refuses it (the oracle here is yaml-cpp's own decode).
TEST(SceneYaml, NumbersReadAsYamlCppReadsThem) {
  std::vector<std::string> texts = {
      "0", "-0", "1", "9.81", "010", "0005", "00.5", "0x10", "0X1A", "0b101", "0o17", "1e3", "1E3",
      "1e+3", "1e-3", "1e03", ".5", "5.", "-.5", "+1", "+.5", "-", ".", "e3", "1e", "1.5e", "1e3.5",
      "1..2", "--1", "1-", "1e-", "1,5", "1_000", " 1", "1 ", "1\t", "", "inf", "INF", "nan", ".inf",
      ".Inf", "-.inf", ".nan", ".NaN", "infinity", "1e400", "-1e400", "1e-400", "-1e-400",
      "4.9e-324", "2.4703282292062327e-324", "2.4703282292062328e-324", "1e-310",
      "2.2250738585072011e-308", "2.2250738585072014e-308", "0.30000000000000004", "0.1", "1e4",
      "10000.000000000002", "9999.999999999998", "123456789012345678901234567890e-26",
      "0.000000000000000000000000000001", "1.7976931348623157e308", "1.7976931348623159e308",
      "4.35e-2", "-2.5e-3", "3.14159265358979323846264338327950288"};
  uint64_t x = 88172645463325252ull;  // xorshift64: digits of every length and exponent
  for (int k = 0; k < 2000; ++k) {
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    const double v = std::ldexp(double(x >> 11) / 9007199254740992.0, int(x % 60) - 50) * 1e4;
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", int(1 + x % 17), v);
    texts.emplace_back(buf);
  }
  for (const std::string& text : texts) {
    SCOPED_TRACE("gravity: '" + text + "'");
    double expected = 0.0;
    const bool readable = YAML::convert<double>::decode(YAML::Node(text), expected);
    const std::string error = error_of("gravity: '" + text + "'\n");
    if (!readable) {
      EXPECT_EQ(error, "bad.yaml:1: gravity: must be a number, got '" + text + "'");
    } else if (!std::isfinite(expected)) {
      EXPECT_EQ(error, "bad.yaml:1: gravity: must be a finite number, got '" + text + "'");
    } else if (expected >= 0.0 && expected <= 1e4) {
      ASSERT_EQ(error, "no error");
      const double read = parse_scene_text("gravity: '" + text + "'\n", "n.yaml").gravity;
      EXPECT_EQ(std::bit_cast<uint64_t>(read), std::bit_cast<uint64_t>(expected)) << read << " " << expected;
    } else {
      EXPECT_NE(error.find("bad.yaml:1: gravity: must be "), std::string::npos) << error;
    }
  }
}

TEST(SceneYaml, AbsentKeysKeepThePaperValues) {
  Scene expected;
  expected.name = "empty";
  expect_same(parse_scene_text("", "dir/empty.yaml"), expected);
  expect_same(parse_scene_text("{}", "dir/empty.yaml"), expected);
}

TEST(SceneYaml, RoundTripKeepsEveryField) {
  const Scene s = load_scene_file(kSource + "/tests/data/scene-full.yaml");
  // The input really exercises every feature: otherwise the round trip proves little.
  EXPECT_EQ(s.name, "full scene: every feature");
  EXPECT_FALSE(s.left_wall.uniform());
  EXPECT_FALSE(s.right_wall.uniform());
  EXPECT_FALSE(s.protocol.remove_piston);
  EXPECT_EQ(s.protocol.seed, 12345678901234u);
  EXPECT_TRUE(s.measure.snapshots.enabled && s.measure.energy.enabled);
  expect_same(round_trip(s), s);
}

TEST(SceneYaml, RoundTripOfDefaultsAndOfThePaperScene) {
  const Scene defaults;
  expect_same(round_trip(defaults), defaults);
  const Scene paper = load_scene_file(kSource + "/scenes/duran1996.yaml");
  expect_same(round_trip(paper), paper);
}

// A name is stored as it is, whatever UTF-8 it holds: yaml-cpp's emitter wrote noncharacters
// (U+FFFE, U+1FFFE, U+10FFFF) as U+FFFD, so the canonical scene named another pile.
TEST(SceneYaml, RoundTripOfNamesWithAnyCharacter) {
  for (const std::string name :
       {"pile \"1\" \\ 2", "tab\there\nnewline\r\x01\x1b\x7f", "C1 \xc2\x80\xc2\x85\xc2\x9f, NBSP \xc2\xa0",
        "BOM \xef\xbb\xbf, U+FFFE \xef\xbf\xbe, U+FFFF \xef\xbf\xbf, U+FFFD \xef\xbf\xbd",
        "U+1FFFE \xf0\x9f\xbf\xbe, U+10FFFF \xf4\x8f\xbf\xbf, \xce\xbc \xe2\x82\xac \xf0\x9f\x98\x80",
        " leading and trailing spaces ", "# not a comment: [a, b] {c: d} &e *f !g |h >i"}) {
    Scene s;
    s.name = name;
    EXPECT_EQ(round_trip(s).name, name) << scene_to_yaml(s);
  }
}

// A name taken from a file name, which may hold any bytes, is made UTF-8 (each other byte
// U+FFFD), and a Scene built in code with such a name still gives text that reads back and
// cannot end its quotes early.
TEST(SceneYaml, NamesThatAreNotUtf8BecomeUtf8) {
  const Scene from_file = parse_scene_text("gravity: 9.81\n", "/tmp/caf\xe9.yaml");
  EXPECT_EQ(from_file.name, "caf\xef\xbf\xbd");
  EXPECT_EQ(round_trip(from_file).name, from_file.name);
  Scene s;
  s.gravity = 9.81;
  s.name = "a\xf0\"\ngravity: 5 #";  // a lead byte that would swallow '"' and the line break
  const Scene back = parse_scene_text(scene_to_yaml(s), "round-trip.yaml");
  EXPECT_EQ(back.name, "a\xef\xbf\xbd\"\ngravity: 5 #");
  EXPECT_EQ(back.gravity, 9.81);
}

TEST(SceneYaml, RoundTripOfBandsPaintedWithTheBaseValue) {
  // The strip carries the wall's own coefficients over the middle of the segment, so the
  // flattened map holds an interval equal to the base that the emitted form leaves out.
  const Scene s = parse_scene_text(
      "walls:\n"
      "  segments: [{from_d: 0, to_d: 10, mu_w: 0.3}]\n"
      "  strips: [{y_s_d: 10, width_d: 4}]\n",
      "bands.yaml");
  EXPECT_EQ(left_at(s, 5).mu, 0.3);
  EXPECT_EQ(left_at(s, 9).mu, 1.0);
  expect_same(round_trip(s), s);
}

TEST(SceneYaml, LayersFillWholeRows) {
  // L = 10.1 d = 10 s: 10 particles in even rows, 9 in odd ones.
  const Scene s = parse_scene_text("width_d: 10.1\nparticles: {layers: 10}\n", "l.yaml");
  EXPECT_EQ(s.particles.count, 95);
  EXPECT_EQ(s.particles.count, lattice_count(s.width, s.particles.diameter, 1.01, 10));
}

TEST(SceneYaml, WidthInMetresOrDiameters) {
  EXPECT_EQ(parse_scene_text("width: 0.0303", "w.yaml").width, 0.0303);
  EXPECT_EQ(parse_scene_text("particles: {diameter: 2e-3}\nwidth_d: 10", "w.yaml").width, 0.02);
  // Without a width the container is the paper's 20.2 d for whatever diameter.
  EXPECT_EQ(parse_scene_text("particles: {diameter: 2e-3}", "w.yaml").width, 20.2 * 2e-3);
}

TEST(SceneYaml, MeasureAllEnablesEverythingWithTimesScaledToTheRun) {
  const Scene s = parse_scene_text("protocol: {t_end: 0.05}\nmeasure: all\n", "m.yaml");
  const MeasurementSpec& m = s.measure;
  EXPECT_TRUE(m.packing.enabled && m.pressure.enabled && m.top.enabled && m.cracks.enabled &&
              m.energy.enabled && m.snapshots.enabled);
  EXPECT_EQ(m.packing.times, (std::vector<double>{0, 0.01, 0.02, 0.03, 0.04}));
  EXPECT_EQ(m.snapshots.times, m.packing.times);
  EXPECT_EQ(m.pressure.profile_times, (std::vector<double>{0.01, 0.02, 0.03, 0.04}));
  EXPECT_EQ(m.pressure.window, 0.005);
  EXPECT_EQ(m.top.dt, TopSpec{}.dt);
  // At the paper's t_end the defaults are exactly the paper's times (and the struct's).
  const MeasurementSpec paper = parse_scene_text("measure: all", "m.yaml").measure;
  EXPECT_EQ(paper.packing.times, PackingSpec{}.times);
  EXPECT_EQ(paper.snapshots.times, SnapshotSpec{}.times);
  EXPECT_EQ(paper.pressure.profile_times, PressureSpec{}.profile_times);
  EXPECT_EQ(paper.pressure.window, PressureSpec{}.window);
  EXPECT_EQ(paper.pressure.series_dt, PressureSpec{}.series_dt);
  // A fall shorter than 1 ms still gets a series of 10 samples, not an empty one.
  const MeasurementSpec short_fall = parse_scene_text("protocol: {t_end: 1e-5}\nmeasure: {pressure: {}}", "m.yaml").measure;
  EXPECT_DOUBLE_EQ(short_fall.pressure.series_dt, 1e-6);
}

TEST(SceneYaml, PresentMeasurementIsOnAbsentIsOff) {
  const Scene s = parse_scene_text("measure:\n  top: {}\n  energy:\n  cracks: {dt: 2e-3}\n", "m.yaml");
  EXPECT_TRUE(s.measure.top.enabled);
  EXPECT_TRUE(s.measure.energy.enabled);
  EXPECT_TRUE(s.measure.cracks.enabled);
  EXPECT_EQ(s.measure.cracks.dt, 2e-3);
  EXPECT_FALSE(s.measure.packing.enabled);
  EXPECT_FALSE(s.measure.pressure.enabled);
  EXPECT_FALSE(s.measure.snapshots.enabled);
  EXPECT_FALSE(parse_scene_text("gravity: 9.81", "m.yaml").measure.top.enabled);
}

TEST(SceneYaml, AMeasurementListedAsFalseIsOffAndAsTrueOnWithItsDefaults) {
  const Scene s = parse_scene_text("measure:\n  top: false\n  energy: true\n  snapshots: no\n  cracks: ~\n", "m.yaml");
  EXPECT_TRUE(s.measure.cracks.enabled);  // in a scene file a bare or null entry is on
  EXPECT_FALSE(s.measure.top.enabled);
  EXPECT_TRUE(s.measure.energy.enabled);
  EXPECT_EQ(s.measure.energy.dt, EnergySpec{}.dt);
  EXPECT_FALSE(s.measure.snapshots.enabled);
  try {
    (void)parse_scene_text("measure:\n  pressure: 3\n", "bad.yaml");
    FAIL() << "a number is not a measurement";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "bad.yaml:2: measure.pressure: must be a mapping of its settings, true or false, got '3'");
  }
}

TEST(SceneYaml, SegmentHeightsAreMeasuredFromThePistonTop) {
  const Scene s = parse_scene_text(
      "walls:\n  segments:\n    - {from_d: 2, to_d: 5, mu_w: 0.25, beta0w: -1, eps_w: 0.5}\n",
      "seg.yaml");
  const double d = s.particles.diameter;
  for (const WallFrictionMap* wall : {&s.left_wall, &s.right_wall}) {
    ASSERT_EQ(wall->edges().size(), 2u);
    EXPECT_EQ(wall->edges()[0], 2 * d);
    EXPECT_EQ(wall->edges()[1], 5 * d);
    EXPECT_EQ(wall->values()[0], (ContactCoefficients{0.5, 0.25, -1}));
    EXPECT_EQ(wall->at(1.9 * d), (ContactCoefficients{0.98, 1.0, 0.2}));
  }
}

TEST(SceneYaml, StripIsCentredOnItsHeight) {
  const Scene s = parse_scene_text("walls: {strips: [{y_s_h0: 0.5, width_d: 2, mu_w: 3}]}", "s.yaml");
  const double d = s.particles.diameter, h0 = initial_pile_height(s);
  ASSERT_EQ(s.left_wall.edges().size(), 2u);
  EXPECT_DOUBLE_EQ(s.left_wall.edges()[0], 0.5 * h0 - d);
  EXPECT_DOUBLE_EQ(s.left_wall.edges()[1], 0.5 * h0 + d);
  EXPECT_EQ(s.left_wall.at(0.5 * h0).mu, 3.0);
  EXPECT_EQ(s.left_wall.at(0.5 * h0).beta0, 0.2);  // unset coefficients keep the base
}

TEST(SceneYaml, LaterBandsWinAndSidesOverrideSharedKeys) {
  const Scene s = parse_scene_text(
      "walls:\n"
      "  mu_w: 0.7\n"
      "  segments: [{from_d: 0, to_d: 20, mu_w: 0.1}]\n"
      "  strips: [{y_s_d: 10, width_d: 2, mu_w: 5}]\n"
      "  right: {mu_w: 0.4, segments: []}\n",
      "w.yaml");
  EXPECT_EQ(left_at(s, 5).mu, 0.1);
  EXPECT_EQ(left_at(s, 10).mu, 5.0);   // the strip is painted over the segment
  EXPECT_EQ(left_at(s, 30).mu, 0.7);   // the walls-level base
  EXPECT_EQ(s.right_wall.base().mu, 0.4);
  EXPECT_EQ(s.right_wall.at(5 * s.particles.diameter).mu, 0.4);  // its own (empty) segments
  EXPECT_EQ(s.right_wall.at(10 * s.particles.diameter).mu, 5.0);  // the shared strip
}

TEST(SceneYaml, RandomWallFollowsThePhiloxRule) {
  const Scene s = parse_scene_text(
      "protocol: {seed: 42}\n"
      "walls: {random: {amplitude: 0.8, correlation_length_d: 5, mean: 0.5}}\n",
      "r.yaml");
  const double d = s.particles.diameter, l = 5 * d;
  const WallSpan span = wall_span(s);
  EXPECT_EQ(s.left_wall.edges().front(), span.lo);
  EXPECT_EQ(s.left_wall.edges().back(), span.hi);
  bool clipped = false, lanes_differ = false;
  for (int64_t k = static_cast<int64_t>(std::floor(span.lo / l)); (k + 0.5) * l < span.hi; ++k) {
    const double y = std::max(span.lo, (k + 0.5) * l);
    const auto u = [&](unsigned lane) {
      return philox_uniform(42, RandomStream::kWallHeterogeneity, static_cast<uint64_t>(k), lane);
    };
    const double left = std::max(0.0, 0.5 + 0.8 * (2 * u(0) - 1));
    const double right = std::max(0.0, 0.5 + 0.8 * (2 * u(1) - 1));
    EXPECT_EQ(s.left_wall.at(y).mu, left) << "patch " << k;
    EXPECT_EQ(s.right_wall.at(y).mu, right) << "patch " << k;
    EXPECT_EQ(s.left_wall.at(y).beta0, 0.2);
    clipped = clipped || left == 0.0;
    lanes_differ = lanes_differ || left != right;
  }
  EXPECT_TRUE(clipped);  // amplitude > mean: some patches are cut at mu_w = 0
  EXPECT_TRUE(lanes_differ);
  // The map's own seed takes precedence over the scene's.
  const Scene a = parse_scene_text(
      "protocol: {seed: 1}\nwalls: {random: {amplitude: 0.5, correlation_length_d: 5, seed: 9}}", "a.yaml");
  const Scene b = parse_scene_text(
      "protocol: {seed: 2}\nwalls: {random: {amplitude: 0.5, correlation_length_d: 5, seed: 9}}", "b.yaml");
  expect_same(a.left_wall, b.left_wall, "same map seed");
}

// Nested aliases: nine short lines that expand to 10^9 values. Walking them took hours; the
// count of values stops the walk once it passes two million.
TEST(SceneYaml, AliasesExpandingBeyondTwoMillionValuesAreRefusedAtOnce) {
  std::ostringstream text;
  text << "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k <= 8; ++k) {
    text << 'a' << k << ": &a" << k << " [*a" << k - 1;
    for (int j = 1; j < 10; ++j) text << ", *a" << k - 1;
    text << "]\n";
  }
  EXPECT_EQ(error_of(text.str()), "bad.yaml:1: a6[0][6][8][8][8][8][8]: the file expands to more than 2000000 values "
                            "here (through aliases, *name, that repeat what they name)");
  // A few aliases are fine (and then reported as the unknown keys they are here).
  EXPECT_EQ(error_of("a0: &a0 [x, x]\na1: [*a0, *a0]\n").substr(0, 27), "bad.yaml:1: a0: unknown key");
}

// yaml-cpp stops deep nesting with its own depth guard, whose message is only "bad file".
TEST(SceneYaml, NestingBeyondYamlCppsDepthLimitIsNamed) {
  const std::string deep = "name: " + std::string(1500, '[') + std::string(1500, ']') + "\n";
  EXPECT_EQ(error_of(deep), "bad.yaml:1: syntax: nested 500 levels deep here, which is yaml-cpp's limit; no "
                            "configuration nests so deep");
  std::string indented;
  for (int level = 0; level < 600; ++level) indented += std::string(2 * level, ' ') + "a:\n";
  EXPECT_EQ(error_of(indented).substr(0, 45), "bad.yaml:499: syntax: nested 500 levels deep ");
}

TEST(SceneYaml, ErrorCarriesFileLineAndKey) {
  try {
    (void)load_scene_file(kSource + "/tests/data/scene-bad-eps.yaml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), kSource + "/tests/data/scene-bad-eps.yaml");
    EXPECT_EQ(e.line(), 7);
    EXPECT_EQ(e.key(), "contacts.eps");
    EXPECT_EQ(e.reason(), "must be in [0, 1], got 1.2");
    EXPECT_EQ(std::string(e.what()),
              kSource + "/tests/data/scene-bad-eps.yaml:7: contacts.eps: must be in [0, 1], got 1.2");
  }
}

TEST(SceneYaml, MissingFileIsReportedAtLineZero) {
  EXPECT_THROW(
      {
        try {
          (void)load_scene_file("no/such/scene.yaml");
        } catch (const ConfigError& e) {
          EXPECT_STREQ(e.what(),
                       "no/such/scene.yaml: cannot open scene file 'no/such/scene.yaml': "
                       "No such file or directory");
          throw;
        }
      },
      ConfigError);
}

TEST(SceneYaml, ALongValueIsCutShortInTheMessage) {
  const std::string digits(10'000, '7');
  EXPECT_EQ(error_of("gravity: x" + digits + "\n"),
            "bad.yaml:1: gravity: must be a number, got 'x" + digits.substr(0, 59) + "...'");
  const std::string minus_one = "-1." + std::string(10'000, '0') + "1";  // read as -1
  EXPECT_EQ(error_of("gravity: " + minus_one + "\n"),
            "bad.yaml:1: gravity: must be >= 0, got " + minus_one.substr(0, 60) + "...");
}

// The scene of PressureSeriesOfALongFall with the piston kept: the pile cannot fall, so the
// pressure segments stop a diameter below the piston and the series is small.
TEST(SceneYaml, AStayingPistonKeepsTheLongPressureSeriesSmall) {
  const Scene s = parse_scene_text(
      "particles: {count: 60}\nwidth_d: 6.06\ncontacts: {eps: 1, mu: 0, eps_w: 1, mu_w: 0}\n"
      "protocol: {remove_piston: false, t_relax: 0.001, t_end: 2}\nmeasure: {pressure: {}}\n",
      "a.yaml");
  EXPECT_EQ(wall_segments(s, s.measure.pressure.segment_layers).count, 4u);
}

TEST(SceneYaml, EveryShippedSceneLoads) {
  size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kSource + "/scenes")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const Scene s = load_scene_file(entry.path().string());
    expect_same(round_trip(s), s);
    ++count;
  }
  EXPECT_GE(count, 1u);
}

// ---- bad input: one case per class of error, with its exact message ----

struct BadInput {
  const char* name;
  const char* text;
  const char* message;
};

// Failures name the case, not its bytes.
void PrintTo(const BadInput& input, std::ostream* os) { *os << input.name; }

class SceneYamlErrors : public testing::TestWithParam<BadInput> {};

TEST_P(SceneYamlErrors, ExactMessage) { EXPECT_EQ(error_of(GetParam().text), GetParam().message); }

TEST(SceneYaml, NulByteInTheFileIsRefused) {
  const std::string text("gravity: 9.81\n# a comment \0 with a NUL\n", 39);
  EXPECT_EQ(error_of(text), "bad.yaml:2: syntax: a NUL byte here (a YAML file is text)");
}

// A byte that is not UTF-8 would reach the output's UTF-8 strings, and yaml-cpp's emitter wrote
// it as U+FFFD into the canonical scene a run stores and each rank reads back.
TEST(SceneYaml, BytesThatAreNotUtf8AreRefused) {
  EXPECT_EQ(error_of("gravity: 9.81\nname: caf\xe9\n"),
            "bad.yaml:2: syntax: byte 0xe9 at column 10 is not UTF-8 (a YAML file is UTF-8 text; was it saved in another encoding?)");
  EXPECT_EQ(error_of("\xffname: x\n"),
            "bad.yaml:1: syntax: byte 0xff at column 1 is not UTF-8 (a YAML file is UTF-8 text; was it saved in another encoding?)");
  // Overlong forms, surrogates, code points past U+10FFFF and cut sequences are not UTF-8 either.
  const std::pair<std::string, std::string> bad_and_first_byte[] = {
      {"\xc0\xaf", "0xc0"}, {"\xe0\x80\xaf", "0xe0"}, {"\xed\xa0\x80", "0xed"},
      {"\xf4\x90\x80\x80", "0xf4"}, {"\xf0\x8f\xbf\xbf", "0xf0"}, {"\xf5\x80\x80\x80", "0xf5"},
      {"\xe2\x82", "0xe2"}, {"\x80", "0x80"}};
  for (const auto& [bad, first_byte] : bad_and_first_byte)
    EXPECT_EQ(error_of("name: a" + bad + "\n"), "bad.yaml:1: syntax: byte " + first_byte +
                                                 " at column 8 is not UTF-8 (a YAML file is UTF-8 text; was it saved in another encoding?)")
        << first_byte;
  // A sequence cut by the end of the file; the column counts characters, as an editor does.
  EXPECT_EQ(error_of("name: a\xe2\x82"),
            "bad.yaml:1: syntax: byte 0xe2 at column 8 is not UTF-8 (a YAML file is UTF-8 text; was it saved in another encoding?)");
  EXPECT_EQ(error_of("name: \xce\xbc\xe2\x82\xac\xff\n"),
            "bad.yaml:1: syntax: byte 0xff at column 9 is not UTF-8 (a YAML file is UTF-8 text; was it saved in another encoding?)");
  // Two-, three- and four-byte characters and a byte order mark are read as they are.
  EXPECT_EQ(parse_scene_text("\xef\xbb\xbfname: \xce\xbc-\xe2\x82\xac-\xf0\x9f\x98\x80-\xf4\x8f\xbf\xbf\n", "ok.yaml").name,
            "\xce\xbc-\xe2\x82\xac-\xf0\x9f\x98\x80-\xf4\x8f\xbf\xbf");
}

INSTANTIATE_TEST_SUITE_P(
    Scene, SceneYamlErrors,
    testing::Values(
        BadInput{"Syntax", "gravity: 9.81\na: [1, 2\nb: 3\n",
                 "bad.yaml:3: syntax: end of sequence flow not found"},
        BadInput{"NotAMapping", "- 1\n- 2\n", "bad.yaml:1: scene: must be a mapping, got a list"},
        BadInput{"UnknownKeyDidYouMean", "contacts:\n  mu_ww: 1\n",
                 "bad.yaml:2: contacts.mu_ww: unknown key, did you mean 'mu_w'?"},
        // One edit from mu (the particles') and from mu_w: the underscore decides for the walls.
        BadInput{"UnknownKeyWithoutUnderscore", "contacts:\n  muw: 1\n",
                 "bad.yaml:2: contacts.muw: unknown key, did you mean 'mu_w'?"},
        BadInput{"UnknownKeyWithUnderscore", "contacts:\n  beta0_w: 1\n",
                 "bad.yaml:2: contacts.beta0_w: unknown key, did you mean 'beta0w'?"},
        BadInput{"UnknownKeyList", "contacts:\n  friction: 1\n",
                 "bad.yaml:2: contacts.friction: unknown key; allowed keys: eps, mu, beta0, eps_w, "
                 "mu_w, beta0w"},
        BadInput{"UnknownTopLevelKey", "partcles: {count: 5}\n",
                 "bad.yaml:1: partcles: unknown key, did you mean 'particles'?"},
        BadInput{"DuplicateKey", "gravity: 9.81\ngravity: 10\n",
                 "bad.yaml:2: gravity: duplicate key (first given on line 1)"},
        BadInput{"NotANumber", "contacts: {eps: abc}\n",
                 "bad.yaml:1: contacts.eps: must be a number, got 'abc'"},
        BadInput{"NumberMissing", "contacts:\n  eps:\n  mu: 0.5\n",
                 "bad.yaml:2: contacts.eps: must be a number, got nothing"},
        // A list element with nothing after its `-` is on that line, not the next element's.
        BadInput{"ListElementMissing",
                 "walls:\n  left:\n    segments:\n      -\n      - {from: 0, mu_w: 1}\n",
                 "bad.yaml:4: walls.left.segments[0]: missing key 'from' (or from_d, from_h0)"},
        BadInput{"LastListElementMissingAtTheEndOfTheFile",
                 "measure:\n  packing:\n    times:\n      - 0\n      -",
                 "bad.yaml:5: measure.packing.times[1]: must be a number, got nothing"},
        BadInput{"NotFinite", "gravity: .inf\n", "bad.yaml:1: gravity: must be a finite number, got '.inf'"},
        BadInput{"NotAnInteger", "particles: {count: 2.5}\n",
                 "bad.yaml:1: particles.count: must be an integer, got '2.5'"},
        BadInput{"NegativeSeed", "protocol:\n  seed: -1\n",
                 "bad.yaml:2: protocol.seed: must be a non-negative integer, got '-1'"},
        BadInput{"NotABoolean", "protocol: {remove_piston: maybe}\n",
                 "bad.yaml:1: protocol.remove_piston: must be true or false, got 'maybe'"},
        BadInput{"SectionNotAMapping", "particles: 3\n", "bad.yaml:1: particles: must be a mapping, got '3'"},
        BadInput{"NotAList", "measure:\n  packing: {times: 0.1}\n",
                 "bad.yaml:2: measure.packing.times: must be a list, got '0.1'"},
        BadInput{"EpsAboveOne", "name: x\ncontacts:\n  eps: 1.2\n",
                 "bad.yaml:3: contacts.eps: must be in [0, 1], got 1.2"},
        BadInput{"EpsWallBelowZero", "contacts: {eps_w: -0.1}\n",
                 "bad.yaml:1: contacts.eps_w: must be in [0, 1], got -0.1"},
        BadInput{"Beta0OutOfRange", "contacts: {beta0: 1.5}\n",
                 "bad.yaml:1: contacts.beta0: must be in [-1, 1], got 1.5"},
        BadInput{"Beta0WallOutOfRange", "walls:\n  right: {beta0w: -2}\n",
                 "bad.yaml:2: walls.right.beta0w: must be in [-1, 1], got -2"},
        BadInput{"NegativeMu", "contacts: {mu: -0.1}\n", "bad.yaml:1: contacts.mu: must be >= 0, got -0.1"},
        BadInput{"NegativeMuWallSide", "walls:\n  left:\n    mu_w: -1\n",
                 "bad.yaml:3: walls.left.mu_w: must be >= 0, got -1"},
        BadInput{"NegativePistonMu", "piston: {mu: -1}\n", "bad.yaml:1: piston.mu: must be >= 0, got -1"},
        BadInput{"WidthBelowOneDiameter", "width_d: 0.5\n",
                 "bad.yaml:1: width_d: must be > 1 (the container must be wider than a particle), got 0.5"},
        BadInput{"WidthOfOneDiameter", "width_d: 1\n",
                 "bad.yaml:1: width_d: must be > 1 (the container must be wider than a particle), got 1"},
        BadInput{"WidthInMetresBelowOneDiameter", "width: 0.001\n",
                 "bad.yaml:1: width: must be > d = 0.0015 m (the container must be wider than a particle), "
                 "got 0.001"},
        BadInput{"WidthBeyondTheGrid", "width_d: 1e9\n",
                 "bad.yaml:1: width_d: must be <= 1e+07 (the cell grid takes about 8 bytes per d of width), "
                 "got 1e9"},
        BadInput{"PressureWindowBeforeTheRelaxation", "protocol: {t_relax: 0.005, t_end: 0.01}\nmeasure: {pressure: {window: 1}}\n",
                 "bad.yaml:2: measure.pressure.window: the window of 1 s ending at profile time 0.002 s starts "
                 "before -t_relax = -0.005 s"},
        BadInput{"PressureProfileTimeBeforeItsWindow",
                 "protocol: {t_relax: 0, t_end: 0.03}\nmeasure: {pressure: {profile_times: [0.005], window: 0.025}}\n",
                 "bad.yaml:2: measure.pressure.window: the window of 0.025 s ending at profile time 0.005 s starts "
                 "before -t_relax = 0 s"},
        BadInput{"PressureSeriesStepLongerThanTheFall", "protocol: {t_end: 0.01}\nmeasure: {pressure: {series_dt: 1}}\n",
                 "bad.yaml:2: measure.pressure.series_dt: must be <= t_end = 0.01 s, got 1"},
        BadInput{"WidthTwice", "width: 0.03\nwidth_d: 20\n", "bad.yaml:2: width_d: give only one of width, width_d"},
        BadInput{"OverlappingLattice", "protocol: {lattice_spacing_d: 0.9}\n",
                 "bad.yaml:1: protocol.lattice_spacing_d: must be >= 1 (closer lattice sites would "
                 "overlap), got 0.9"},
        BadInput{"ZeroDiameter", "particles: {diameter: 0}\n",
                 "bad.yaml:1: particles.diameter: must be > 0, got 0"},
        BadInput{"NegativeDensity", "particles: {density: -2700}\n",
                 "bad.yaml:1: particles.density: must be > 0, got -2700"},
        BadInput{"NoParticles", "particles: {count: 0}\n", "bad.yaml:1: particles.count: must be >= 1, got 0"},
        BadInput{"CountAndLayers", "particles:\n  count: 100\n  layers: 10\n",
                 "bad.yaml:3: particles.layers: give only one of count, layers"},
        BadInput{"ZeroDuration", "protocol: {t_end: 0}\n", "bad.yaml:1: protocol.t_end: must be > 0, got 0"},
        BadInput{"NegativeRelaxation", "protocol: {t_relax: -0.01}\n",
                 "bad.yaml:1: protocol.t_relax: must be >= 0, got -0.01"},
        BadInput{"RemovalSpeedForAPileAtRest", "protocol: {v0: 0, t_relax: 0, v_rms_at_removal: 0.05}\n",
                 "bad.yaml:1: protocol.v_rms_at_removal: needs a pile that moves at t = 0: v0 > 0, or a "
                 "relaxation (t_relax > 0) under gravity"},
        BadInput{"NegativeRemovalSpeed", "protocol: {v_rms_at_removal: -0.05}\n",
                 "bad.yaml:1: protocol.v_rms_at_removal: must be >= 0, got -0.05"},
        BadInput{"NegativeTc", "stability: {t_c: -1e-6}\n", "bad.yaml:1: stability.t_c: must be >= 0, got -1e-6"},
        BadInput{"NegativeMaxEvents", "stability: {max_events: -5}\n",
                 "bad.yaml:1: stability.max_events: must be >= 0, got -5"},
        BadInput{"StripAboveThePile", "walls:\n  strips:\n    - {y_s_d: 100, width_d: 2}\n",
                 "bad.yaml:3: walls.strips[0]: must lie within the walls' span [-36.7, 80.06] d "
                 "(free fall below the piston top to h0 + 10 d), got [99, 101) d"},
        BadInput{"SegmentBelowTheFall", "walls:\n  left:\n    segments:\n      - {from_d: -50, to_d: 0}\n",
                 "bad.yaml:4: walls.left.segments[0]: must lie within the walls' span [-36.7, 80.06] d "
                 "(free fall below the piston top to h0 + 10 d), got [-50, 0) d"},
        BadInput{"SegmentBelowAStayingPiston",
                 "protocol: {remove_piston: false}\nwalls: {segments: [{from_d: -1, to_d: 5}]}\n",
                 "bad.yaml:2: walls.segments[0]: must lie within the walls' span [0, 80.06] d "
                 "(free fall below the piston top to h0 + 10 d), got [-1, 5) d"},
        BadInput{"SegmentUpsideDown", "walls: {segments: [{from_d: 5, to_d: 2}]}\n",
                 "bad.yaml:1: walls.segments[0].to_d: must be above from_d = 5, got 2"},
        BadInput{"SegmentWithoutStart", "walls:\n  segments:\n    - {to_d: 2}\n",
                 "bad.yaml:3: walls.segments[0]: missing key 'from' (or from_d, from_h0)"},
        BadInput{"StripWithoutWidth", "walls: {strips: [{y_s_h0: 0.25}]}\n",
                 "bad.yaml:1: walls.strips[0]: missing key 'width' (or width_d, width_h0)"},
        BadInput{"RandomWithoutAmplitude", "walls:\n  random: {correlation_length_d: 5}\n",
                 "bad.yaml:2: walls.random: missing key 'amplitude'"},
        BadInput{"RandomTooFine", "walls:\n  random: {amplitude: 0.1, correlation_length_d: 0.1}\n",
                 "bad.yaml:2: walls.random.correlation_length_d: gives 1168 bands on one wall, more "
                 "than the 400 a map may hold"},
        BadInput{"MeasureWord", "measure: everything\n",
                 "bad.yaml:1: measure: must be 'all' or a mapping of measurements, got 'everything'"},
        BadInput{"UnknownMeasurement", "measure: {pressur: {}}\n",
                 "bad.yaml:1: measure.pressur: unknown key, did you mean 'pressure'?"},
        BadInput{"TimeAfterTheEnd", "measure:\n  snapshots: {times: [0, 0.2]}\n",
                 "bad.yaml:2: measure.snapshots.times[1]: must be within [-t_relax, t_end] = [-0.05, "
                 "0.1] s, got 0.2"},
        BadInput{"TimesOutOfOrder", "measure:\n  packing:\n    times: [0.02, 0.01]\n",
                 "bad.yaml:3: measure.packing.times[1]: must be later than the time before it, 0.02, "
                 "got 0.01"},
        BadInput{"NoTimes", "measure: {snapshots: {times: []}}\n",
                 "bad.yaml:1: measure.snapshots.times: must list at least one time"},
        BadInput{"ZeroSamplingStep", "measure: {top: {dt: 0}}\n", "bad.yaml:1: measure.top.dt: must be > 0, got 0"},
        BadInput{"BondGap", "measure: {cracks: {bond_gap_d: -0.5}}\n",
                 "bad.yaml:1: measure.cracks.bond_gap_d: must be > 0, got -0.5"},
        BadInput{"EmptyName", "name: ''\n", "bad.yaml:1: name: must not be empty"},
        BadInput{"SecondDocument", "gravity: 9.81\n---\ngravity: 1\n",
                 "bad.yaml:2: syntax: a second YAML document starts here; a file holds one"},
        BadInput{"EmptySecondDocument", "gravity: 9.81\n...\n---\n",
                 "bad.yaml:3: syntax: a second YAML document starts here; a file holds one"},
        // A ',' no rule takes: yaml-cpp 0.7's LoadAll read empty documents there until memory
        // ran out (found by test_fuzz_config).
        BadInput{"StrayComma", "# a comment\n, 2]\ngravity: 9.81\n", "bad.yaml:2: syntax: unexpected ',' here"},
        BadInput{"StrayCommaAfterTheDocument", "gravity: 9.81\n...\n,\n",
                 "bad.yaml:3: syntax: unexpected ',' here"},
        // HDF5 strings end at a NUL: found only when the results are written, after the runs.
        // (A NUL byte in the file itself: NulByteInTheFileIsRefused.)
        BadInput{"NulCharacterInAName", "gravity: 9.81\nname: \"pile\\0 1\"\n",
                 "bad.yaml:2: name: contains a NUL character (\\0), which the output's strings cannot hold"},
        BadInput{"PressureSeriesOfAVeryLongFall", "protocol: {t_end: 1e4}\nmeasure: {pressure: {}}\n",
                 "bad.yaml:1: protocol.t_end: the wall-pressure series would hold 1.2e+19 values (limit "
                 "1e+08); raise series_dt or segment_layers, or shorten protocol.t_end"},
        BadInput{"DensityBeyondArithmetic", "particles: {density: 1e300}\n",
                 "bad.yaml:1: particles.density: must be in [1e-3, 1e6] kg/m^3 (plausible materials; it "
                 "sets the unit of mass only), got 1e300"},
        // Finite as written, beyond what a run can do: each used to crash, hang or fail later.
        BadInput{"LatticeSpacingOverflowingInDiameters", "protocol: {lattice_spacing: 1e308}\n",
                 "bad.yaml:1: protocol.lattice_spacing: must be <= 1.5 m = 1000 d (a starting lattice, not a "
                 "gas; far beyond it the pile's height overflows), got 1e308"},
        BadInput{"BinHeightOverflowingInDiameters", "measure: {packing: {bin_height: 1e308}}\n",
                 "bad.yaml:1: measure.packing.bin_height: must be a finite number of diameters once divided "
                 "by d = 0.0015 m, got 1e308"},
        BadInput{"VelocitiesThatRunAway", "protocol: {v0: 1e10}\n",
                 "bad.yaml:1: protocol.v0: must be <= 1e3 m/s (the events of a run grow with v0; beyond it "
                 "they and its arithmetic run away), got 1e10"},
        BadInput{"GravityThatRunsAway", "gravity: 1e300\n",
                 "bad.yaml:1: gravity: must be <= 1e4 m/s^2 (about 1000 g; beyond it the runs' events and "
                 "arithmetic run away), got 1e300"},
        BadInput{"AFallOfAgesBeyondTheClock", "protocol: {t_end: 1e300}\n",
                 "bad.yaml:1: protocol.t_end: must be <= 1e4 s (the clock resolves t * 2.2e-16 s, which must "
                 "stay far below a dense pile's collision times), got 1e300"},
        BadInput{"ARelaxationOfAgesBeyondTheClock", "protocol: {t_relax: 2e4}\n",
                 "bad.yaml:1: protocol.t_relax: must be <= 1e4 s (the clock resolves t * 2.2e-16 s, which must "
                 "stay far below a dense pile's collision times), got 2e4"},
        // 397 random patches and 3 strips inside them, 400 bands as written, 402 pieces as
        // stored: the stored scene did not read back.
        BadInput{"BandsThatCutEachOtherBeyondTheLimit",
                 "particles: {count: 50}\nprotocol: {t_end: 0.01, t_relax: 0}\nwalls:\n"
                 "  random: {amplitude: 0.5, correlation_length_d: 0.0328}\n  strips:\n"
                 "    - {y_s_d: 4.01, width_d: 0.01, mu_w: 3}\n    - {y_s_d: 5.01, width_d: 0.01, mu_w: 3}\n"
                 "    - {y_s_d: 6.01, width_d: 0.01, mu_w: 3}\n",
                 "bad.yaml:5: walls.strips: paints 402 bands on one wall once overlapping bands cut each other, "
                 "more than the 400 a map may hold (a stored scene lists each piece)"},
        BadInput{"DiameterBelowAMicron", "particles:\n  diameter: 1e-20\n",
                 "bad.yaml:2: particles.diameter: must be in [1e-6, 10] m (grains from a micron to "
                 "ten metres), got 1e-20"},
        BadInput{"LayersBeyondTheParticleLimit", "particles: {layers: 100000}\nwidth_d: 10000\n",
                 "bad.yaml:1: particles.layers: gives 990000000 particles, more than the 100000000 "
                 "count allows"},
        BadInput{"PressureSegmentBelowOneLayer", "measure:\n  pressure: {segment_layers: 0.5}\n",
                 "bad.yaml:2: measure.pressure.segment_layers: must be >= 1 (a segment lower than a "
                 "lattice row holds one row's wall contacts or none), got 0.5"},
        BadInput{"PressureSeriesTooFine", "measure: {pressure: {series_dt: 1e-15}}\n",
                 "bad.yaml:1: measure.pressure.series_dt: the wall-pressure series would hold 4.5e+15 "
                 "values (limit 1e+08); raise series_dt or segment_layers, or shorten protocol.t_end"},
        // Each of the three culprits of a large pressure series with all three keys given, so
        // that only the choice of culprit decides which is named. A very long fall:
        BadInput{"PressureSeriesOfAVeryLongFallWithEveryKey",
                 "protocol: {t_end: 1e4}\nmeasure:\n  pressure:\n    series_dt: 1e-4\n    segment_layers: 6\n",
                 "bad.yaml:1: protocol.t_end: the wall-pressure series would hold 1.2e+19 values (limit "
                 "1e+08); raise series_dt or segment_layers, or shorten protocol.t_end"},
        // Fine sampling in time:
        BadInput{"PressureSeriesTooFineWithEveryKey",
                 "protocol: {t_end: 0.1}\nmeasure:\n  pressure:\n    series_dt: 1e-15\n    segment_layers: 6\n",
                 "bad.yaml:4: measure.pressure.series_dt: the wall-pressure series would hold 4.5e+15 "
                 "values (limit 1e+08); raise series_dt or segment_layers, or shorten protocol.t_end"},
        // Fine segments: a column of 10^5 rows in segments of one row, 1000 samples each.
        BadInput{"PressureSeriesOfFineSegments",
                 "particles: {layers: 100000}\nwidth_d: 1.2\nprotocol: {t_end: 0.1}\nmeasure:\n  pressure:\n"
                 "    series_dt: 1e-4\n    segment_layers: 1\n",
                 "bad.yaml:7: measure.pressure.segment_layers: the wall-pressure series would hold 2e+08 "
                 "values (limit 1e+08); raise series_dt or segment_layers, or shorten protocol.t_end"},
        // The same culprit left at its default (6 rows, over 10^6 rows): series_dt comes next.
        BadInput{"PressureSeriesOfDefaultSegments",
                 "particles: {layers: 1000000}\nwidth_d: 1.2\nprotocol: {t_end: 0.1}\n"
                 "measure: {pressure: {series_dt: 1e-4}}\n",
                 "bad.yaml:4: measure.pressure.series_dt: the wall-pressure series would hold 3.3e+08 "
                 "values (limit 1e+08); raise series_dt or segment_layers, or shorten protocol.t_end"},
        // Free fall over 2 s spans 13,000 d of wall: 2511 segments of 6 rows, 20,000 samples each.
        BadInput{"PressureSeriesOfALongFall",
                 "particles: {count: 60}\nwidth_d: 6.06\ncontacts: {eps: 1, mu: 0, eps_w: 1, mu_w: 0}\n"
                 "protocol: {remove_piston: true, t_relax: 0.001, t_end: 2}\nmeasure: {pressure: {}}\n",
                 "bad.yaml:4: protocol.t_end: the wall-pressure series would hold 1.005e+08 values "
                 "(limit 1e+08); raise series_dt or segment_layers, or shorten protocol.t_end"},
        BadInput{"TopSeriesTooFine", "measure: {top: {dt: 1e-15}}\n",
                 "bad.yaml:1: measure.top.dt: the top-of-pile series would hold 5e+14 values (limit "
                 "1e+08); raise dt or shorten protocol.t_end"},
        BadInput{"EnergySeriesTooFine", "measure:\n  energy: {dt: 1e-15}\n",
                 "bad.yaml:2: measure.energy.dt: the energy series would hold 5e+14 values (limit "
                 "1e+08); raise dt or shorten protocol.t_end"},
        BadInput{"CrackAnalysesTooFine", "measure: {cracks: {dt: 1e-15}}\n",
                 "bad.yaml:1: measure.cracks.dt: the block analyses would hold 4e+14 values (limit "
                 "1e+08); raise dt or shorten protocol.t_end"},
        BadInput{"PackingBinsTooFine", "measure: {packing: {bin_height_d: 1e-15}}\n",
                 "bad.yaml:1: measure.packing.bin_height_d: the packing profiles would hold 5.8e+17 "
                 "values (limit 1e+08); raise bin_height or list fewer times"},
        BadInput{"SnapshotsOfTooManyParticles", "measure: all\nparticles: {count: 10000000}\n",
                 "bad.yaml:2: particles.count: the snapshots would hold 2.5e+08 values (limit 1e+08); "
                 "list fewer times, or take fewer particles"},
        BadInput{"MeasurementsTooLargeTogether", "measure: {top: {dt: 1e-8}, energy: {dt: 1e-8}}\n",
                 "bad.yaml:1: measure.top.dt: the measurements would hold 1.0000001e+08 values in all "
                 "(limit 1e+08); the most, 5e+07, in the top-of-pile series: raise dt or shorten "
                 "protocol.t_end"},
        BadInput{"ControlBytesEscaped", "gravity: \x01\x7f \xc2\xb5g\n",
                 "bad.yaml:1: gravity: must be a number, got '\\x01\\x7F \xc2\xb5g'"},
        // C1 CSI (U+009B) and a bidi override (U+202E): escaped.
        BadInput{"TerminalControlsEscaped",
                 "gravity: \"\\u009B31m\\u202Ex\"\n",
                 "bad.yaml:1: gravity: must be a number, got '\\xC2\\x9B31m\\xE2\\x80\\xAEx'"},
        BadInput{"OverlongUtf8Refused", "gravity: \xc0\xaf\xed\xa0\x80\n",
                 "bad.yaml:1: syntax: byte 0xc0 at column 10 is not UTF-8 (a YAML file is UTF-8 text; "
                 "was it saved in another encoding?)"}),
    [](const testing::TestParamInfo<BadInput>& info) { return std::string(info.param.name); });
