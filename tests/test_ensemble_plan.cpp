#include "fallens/ensemble_plan.hpp"

#include <gtest/gtest.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include <unistd.h>

#include "fallens/config_error.hpp"
#include "fallens/scene_yaml.hpp"
#include "fallens/stable_hash.hpp"

using namespace fallens;

namespace {

const std::string kSource = FALLENS_SOURCE_DIR;

// A small inline base scene; tests append what varies.
const std::string kTiny =
    "scene:\n"
    "  particles: {count: 100}\n"
    "  width_d: 10.1\n"
    "  protocol: {t_relax: 0.005, t_end: 0.01, seed: 77}\n";

EnsemblePlan plan_of(const std::string& text) { return parse_ensemble_text(text, "ens.yaml", "."); }

std::string error_of(const std::string& text, const std::string& base_dir = ".") {
  try {
    (void)parse_ensemble_text(text, "ens.yaml", base_dir);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

std::vector<std::string> labels(const EnsemblePlan& plan) {
  std::vector<std::string> out;
  for (const auto& run : plan.runs) out.push_back(run.label);
  return out;
}

}  // namespace

TEST(EnsemblePlan, ProductRunsEveryCombinationWithTheLastKeyFastest) {
  const EnsemblePlan plan = plan_of(kTiny +
                                    "sweep:\n"
                                    "  - {key: contacts.mu, values: [0.1, 0.2]}\n"
                                    "  - {key: contacts.mu_w, values: [0.5, 1.0, 1.5]}\n"
                                    "seeds: [7, 9]\n");
  EXPECT_EQ(plan.points, 6);
  EXPECT_EQ(plan.seeds_per_point, 2);
  EXPECT_EQ(plan.sweep_keys, (std::vector<std::string>{"contacts.mu", "contacts.mu_w"}));
  ASSERT_EQ(plan.runs.size(), 12u);
  EXPECT_EQ(plan.runs[0].label, "contacts.mu=0.1, contacts.mu_w=0.5, seed=7");
  EXPECT_EQ(plan.runs[1].label, "contacts.mu=0.1, contacts.mu_w=0.5, seed=9");
  EXPECT_EQ(plan.runs[2].label, "contacts.mu=0.1, contacts.mu_w=1.0, seed=7");
  EXPECT_EQ(plan.runs[11].label, "contacts.mu=0.2, contacts.mu_w=1.5, seed=9");
  EXPECT_EQ(plan.runs[7].values,
            (std::vector<std::pair<std::string, std::string>>{{"contacts.mu", "0.2"},
                                                              {"contacts.mu_w", "0.5"}}));
  EXPECT_EQ(plan.runs[7].scene.pair.mu, 0.2);
  EXPECT_EQ(plan.runs[7].scene.left_wall.base().mu, 0.5);
  EXPECT_EQ(plan.runs[7].scene.right_wall.base().mu, 0.5);
}

TEST(EnsemblePlan, RunIndexIsPointTimesSeedsPlusSeedIndex) {
  const EnsemblePlan plan =
      plan_of(kTiny + "sweep: [{key: gravity, values: [9, 9.5, 10]}]\nseeds: {count: 4, base: 100}\n");
  ASSERT_EQ(plan.runs.size(), 12u);
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    const PlannedRun& run = plan.runs[i];
    EXPECT_EQ(run.index, static_cast<int64_t>(i));
    EXPECT_EQ(run.index, run.point * plan.seeds_per_point + static_cast<int64_t>(run.seed - 100));
    EXPECT_EQ(run.scene.protocol.seed, run.seed);
    EXPECT_EQ(run.scene.gravity, std::vector<double>({9, 9.5, 10})[static_cast<size_t>(run.point)]);
  }
}

TEST(EnsemblePlan, ZipTakesTheListsTogether) {
  const EnsemblePlan plan = plan_of(kTiny +
                                    "combine: zip\n"
                                    "sweep:\n"
                                    "  - {key: contacts.mu, values: [0.1, 0.2, 0.3]}\n"
                                    "  - {key: contacts.mu_w, values: [1, 2, 3]}\n");
  EXPECT_EQ(plan.points, 3);
  EXPECT_EQ(labels(plan), (std::vector<std::string>{"contacts.mu=0.1, contacts.mu_w=1, seed=77",
                                                    "contacts.mu=0.2, contacts.mu_w=2, seed=77",
                                                    "contacts.mu=0.3, contacts.mu_w=3, seed=77"}));
}

TEST(EnsemblePlan, SeedsAsCountAndBaseOrAsAList) {
  const EnsemblePlan counted = plan_of(kTiny + "seeds: {count: 3, base: 5}\n");
  const EnsemblePlan listed = plan_of(kTiny + "seeds: [1, 5, 9]\n");
  const EnsemblePlan unseeded = plan_of(kTiny);
  std::vector<uint64_t> a, b;
  for (const auto& r : counted.runs) a.push_back(r.seed);
  for (const auto& r : listed.runs) b.push_back(r.seed);
  EXPECT_EQ(a, (std::vector<uint64_t>{5, 6, 7}));
  EXPECT_EQ(b, (std::vector<uint64_t>{1, 5, 9}));
  ASSERT_EQ(unseeded.runs.size(), 1u);  // no seeds: one run with the scene's own seed
  EXPECT_EQ(unseeded.runs[0].seed, 77u);
  EXPECT_EQ(unseeded.runs[0].label, "seed=77");
}

TEST(EnsemblePlan, NestedKeysReachTheScene) {
  const EnsemblePlan plan = plan_of(kTiny +
                                    "sweep:\n"
                                    "  - {key: walls.left.mu_w, values: [0.3]}\n"
                                    "  - {key: measure.top.dt, values: [0.002]}\n"
                                    "  - {key: particles.layers, values: [4]}\n");
  const Scene& s = plan.runs.at(0).scene;
  EXPECT_EQ(s.left_wall.base().mu, 0.3);
  EXPECT_EQ(s.right_wall.base().mu, 1.0);
  EXPECT_TRUE(s.measure.top.enabled);
  EXPECT_EQ(s.measure.top.dt, 0.002);
  EXPECT_EQ(s.particles.count, 38);  // layers replaces the base's count: 10 + 9 + 10 + 9
}

TEST(EnsemblePlan, AWholeMappingReplacesTheWalls) {
  const EnsemblePlan plan = plan_of(kTiny +
                                    "  walls: {mu_w: 0.4}\n"
                                    "sweep:\n"
                                    "  - key: walls\n"
                                    "    values:\n"
                                    "      - {}\n"
                                    "      - {strips: [{y_s_d: 5, width_d: 2, mu_w: 3}]}\n"
                                    "      - {random: {amplitude: 0.5, correlation_length_d: 3}}\n"
                                    "    labels: [uniform, strip, random]\n");
  ASSERT_EQ(plan.runs.size(), 3u);
  const double d = plan.runs[0].scene.particles.diameter;
  EXPECT_TRUE(plan.runs[0].scene.left_wall.uniform());
  EXPECT_EQ(plan.runs[0].scene.left_wall.base().mu, 1.0);  // the base's walls are gone
  EXPECT_EQ(plan.runs[1].scene.left_wall.at(5 * d).mu, 3.0);
  EXPECT_GT(plan.runs[2].scene.right_wall.values().size(), 5u);
  EXPECT_EQ(plan.runs[1].label, "walls=strip, seed=77");
  EXPECT_EQ(plan.runs[1].values[0].second, "strip");
}

TEST(EnsemblePlan, ValuesWithoutLabelsAreShownAsOneLineOfYaml) {
  const EnsemblePlan plan =
      plan_of(kTiny + "sweep: [{key: walls, values: [{strips: [{y_s_d: 5, width_d: 2}]}]}]\n");
  EXPECT_EQ(plan.runs.at(0).label, "walls={strips: [{y_s_d: 5, width_d: 2}]}, seed=77");
}

TEST(EnsemblePlan, SeedsReachTheRandomWalls) {
  const EnsemblePlan plan = plan_of(kTiny +
                                    "  walls: {random: {amplitude: 0.5, correlation_length_d: 3}}\n"
                                    "seeds: [1, 2]\n");
  const auto& a = plan.runs.at(0).scene.left_wall.values();
  const auto& b = plan.runs.at(1).scene.left_wall.values();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_NE(a[0].mu, b[0].mu);
}

// A point's scene document is built once and each seed set into it in turn: a run's scene must
// be the one a plan of its seed alone gives, whatever seeds came before it.
TEST(EnsemblePlan, ARunsSceneIsTheSameWhateverSeedsComeBeforeIt) {
  const std::string body = kTiny +
                           "  walls: {random: {amplitude: 0.5, correlation_length_d: 3}}\n"
                           "aspect_ratio: {values: [1, 2], at: fixed_count}\n"
                           "sweep: [{key: contacts.mu_w, values: [0.5, 1.0]}]\n";
  const std::vector<uint64_t> seeds{5, 9, 13};
  const EnsemblePlan plan = plan_of(body + "seeds: [5, 9, 13]\n");
  ASSERT_EQ(plan.runs.size(), 12u);
  for (size_t k = 0; k < seeds.size(); ++k) {
    const EnsemblePlan alone = plan_of(body + "seeds: [" + std::to_string(seeds[k]) + "]\n");
    ASSERT_EQ(alone.runs.size(), 4u);
    for (size_t p = 0; p < 4; ++p) {
      EXPECT_EQ(plan.runs[p * 3 + k].scene_yaml, alone.runs[p].scene_yaml) << "point " << p << ", seed " << seeds[k];
      EXPECT_EQ(plan.runs[p * 3 + k].seed, seeds[k]);
    }
  }
}

// The seed applies before the aspect ratio is derived: a base seed the ensemble replaces is
// never read, with or without aspect_ratio (reading it was a regression of one document per
// point).
TEST(EnsemblePlan, TheBaseSeedIsReplacedBeforeTheAspectRatioIsDerived) {
  const std::string base =
      "scene: {particles: {count: 100}, width_d: 10.1, protocol: {t_relax: 0.005, t_end: 0.01, seed: -3}}\n"
      "seeds: [1, 2]\n";
  EXPECT_EQ(plan_of(base).runs.size(), 2u);
  EXPECT_EQ(plan_of(base + "aspect_ratio: {values: [2], at: fixed_width}\n").runs.size(), 2u);
}

TEST(EnsemblePlan, SetChangesTheBaseAndReplacesOtherSpellings) {
  const EnsemblePlan plan = plan_of(
      "scene: {width: 0.05, particles: {count: 100}}\n"
      "set:\n"
      "  width_d: 12.12\n"
      "  protocol.t_end: 0.02\n");
  const Scene& s = plan.runs.at(0).scene;
  EXPECT_DOUBLE_EQ(s.width, 12.12 * 1.5e-3);
  EXPECT_EQ(s.protocol.t_end, 0.02);
  // An empty inline scene is the paper scene, and set reaches it too.
  EXPECT_EQ(plan_of("scene:\nset: {particles.count: 10}\n").runs.at(0).scene.particles.count, 10);
}

TEST(EnsemblePlan, ASweepRefinesAMeasurementTheBaseTurnsOnAsTrue) {
  const EnsemblePlan plan =
      plan_of("scene:\n  measure: {top: true}\nsweep:\n  - {key: measure.top.dt, values: [0.001, 0.002]}\n");
  ASSERT_EQ(plan.runs.size(), 2u);
  EXPECT_TRUE(plan.runs[0].scene.measure.top.enabled);
  EXPECT_EQ(plan.runs[0].scene.measure.top.dt, 0.001);
  EXPECT_EQ(plan.runs[1].scene.measure.top.dt, 0.002);
}

TEST(EnsemblePlan, AFileNameUnderSceneIsReportedThereWithTheRightKey) {
  EXPECT_EQ(error_of("scene: base.yaml\nsweep:\n  - {key: gravity, values: [1, 2]}\n"),
            "ens.yaml:1: scene: must be the scene itself, a mapping, got 'base.yaml'; to name a scene "
            "file, write scene_file: instead");
}

TEST(EnsemblePlan, SetSwitchesOffAMeasurementTheBaseSceneLists) {
  const std::string base = "scene:\n  measure: {top: {}, snapshots: {times: [0, 0.05]}}\n";
  ASSERT_TRUE(plan_of(base).runs.at(0).scene.measure.snapshots.enabled);
  const EnsemblePlan plan = plan_of(base + "set: {measure.snapshots: false}\n");
  EXPECT_FALSE(plan.runs.at(0).scene.measure.snapshots.enabled);
  EXPECT_TRUE(plan.runs.at(0).scene.measure.top.enabled);
  // The run's canonical scene, stored with its results, lists only what it measures.
  EXPECT_EQ(plan.runs.at(0).scene_yaml.find("snapshots"), std::string::npos);
  // null is ambiguous there (a scene's bare `snapshots:` is on), so it is refused.
  EXPECT_EQ(error_of(base + "set: {measure.snapshots: null}\n"),
            "ens.yaml:3: measure.snapshots: null would turn it on with its defaults: give false to leave it out, "
            "or {} to keep it on (run 0: base seed)");
}

TEST(EnsemblePlan, ANarrowerSweepRefinesAWiderOne) {
  const EnsemblePlan plan = plan_of(kTiny +
                                    "sweep:\n"
                                    "  - {key: walls, values: [{mu_w: 0.2}, {strips: [{y_s_d: 5, width_d: 2, mu_w: 3}]}]}\n"
                                    "  - {key: walls.left.mu_w, values: [0.7]}\n");
  ASSERT_EQ(plan.runs.size(), 2u);
  EXPECT_EQ(plan.runs[0].scene.left_wall.base().mu, 0.7);
  EXPECT_EQ(plan.runs[0].scene.right_wall.base().mu, 0.2);
  EXPECT_EQ(plan.runs[1].scene.left_wall.base().mu, 0.7);
  EXPECT_FALSE(plan.runs[1].scene.left_wall.uniform());
}

TEST(EnsemblePlan, AspectRatioAtFixedWidthSetsTheLayers) {
  const EnsemblePlan plan =
      plan_of(kTiny + "aspect_ratio: {values: [1, 2.5], at: fixed_width}\nseeds: {count: 2}\n");
  EXPECT_EQ(plan.sweep_keys, (std::vector<std::string>{"aspect_ratio"}));
  ASSERT_EQ(plan.runs.size(), 4u);
  for (const auto& run : plan.runs) {
    const double target = run.point == 0 ? 1.0 : 2.5;
    const Scene& s = run.scene;
    EXPECT_DOUBLE_EQ(s.width, 10.1 * 1.5e-3);
    // layers = round(S0 L / row height), so S0 is within half a row of the target.
    EXPECT_LE(std::abs(initial_aspect_ratio(s) - target), 0.5 * lattice_row_height(s) / s.width);
  }
  EXPECT_EQ(plan.runs[0].label, "aspect_ratio=1, seed=1");
  // 10.1 d at s = 1.01 d: rows of 10 and 9; S0 = 1 needs round(10.1 / 0.8747) = 12 layers.
  EXPECT_EQ(plan.runs[0].scene.particles.count, 6 * 19);
}

TEST(EnsemblePlan, AspectRatioAtFixedCountSetsTheWidth) {
  const EnsemblePlan plan =
      plan_of(kTiny + "aspect_ratio: {values: [0.5, 2, 6], at: fixed_count}\n");
  ASSERT_EQ(plan.runs.size(), 3u);
  double previous_width = INFINITY;
  for (const auto& run : plan.runs) {
    const Scene& s = run.scene;
    EXPECT_EQ(s.particles.count, 100);
    const double cells = s.width / (1.01 * s.particles.diameter);  // L = n s d, n whole
    EXPECT_NEAR(cells, std::round(cells), 1e-9);
    EXPECT_LT(s.width, previous_width);  // taller piles in narrower boxes
    previous_width = s.width;
  }
  EXPECT_NEAR(initial_aspect_ratio(plan.runs[1].scene), 2.0, 0.3);
}

// A base scene that gives its pile in layers keeps the count those give at its own width; it
// used to keep the layers, so that N followed the new width and S0 missed (1.87 for 1).
TEST(EnsemblePlan, AspectRatioAtFixedCountKeepsTheCountOfABaseGivenInLayers) {
  const EnsemblePlan plan = plan_of(
      "scene: {particles: {layers: 80}, protocol: {t_end: 0.01, t_relax: 0}}\n"
      "aspect_ratio: {values: [1, 3.5], at: fixed_count}\n");
  ASSERT_EQ(plan.runs.size(), 2u);
  for (const auto& run : plan.runs) EXPECT_EQ(run.scene.particles.count, 1560);  // 80 rows of 19.5 at L = 20.2 d
  EXPECT_NEAR(initial_aspect_ratio(plan.runs[0].scene), 1.0, 0.05);
  EXPECT_NEAR(initial_aspect_ratio(plan.runs[1].scene), 3.5, 0.2);
}

// With s = d a box of one lattice site is as wide as a particle, which no scene may be: the
// search starts at two sites (it chose L = d, and the run was refused).
TEST(EnsemblePlan, AspectRatioAtFixedCountNeverChoosesABoxOneParticleWide) {
  const EnsemblePlan plan = plan_of(
      "scene: {particles: {count: 50}, protocol: {lattice_spacing_d: 1, t_end: 0.01, t_relax: 0}}\n"
      "aspect_ratio: {values: [40], at: fixed_count}\n");
  ASSERT_EQ(plan.runs.size(), 1u);
  EXPECT_NEAR(plan.runs[0].scene.width, 2.0 * plan.runs[0].scene.particles.diameter, 1e-15);
}

TEST(EnsemblePlan, SceneFileIsRelativeToTheEnsembleAndItsErrorsNameIt) {
  const std::string dir = kSource + "/tests/data";
  const EnsemblePlan plan = parse_ensemble_text(
      "scene_file: scene-full.yaml\nsweep: [{key: contacts.mu, values: [0.3]}]\n", "ens.yaml", dir);
  EXPECT_EQ(plan.runs.at(0).scene.name, "full scene: every feature");
  EXPECT_EQ(plan.runs.at(0).scene.pair.mu, 0.3);
  EXPECT_EQ(error_of("scene_file: scene-bad-eps.yaml\nseeds: [4]\n", dir),
            dir + "/scene-bad-eps.yaml:7: contacts.eps: must be in [0, 1], got 1.2 (run 0: seed=4)");
  EXPECT_EQ(error_of("name: x\nscene_file: missing.yaml\n", dir),
            "ens.yaml:2: scene_file: cannot open scene file '" + dir +
                "/missing.yaml': No such file or directory");
}

TEST(EnsemblePlan, InvalidSweptValueNamesTheEnsembleFileLineAndKey) {
  const std::string text = kTiny +
                           "sweep:\n"
                           "  - key: contacts.eps\n"
                           "    values: [0.5,\n"
                           "             1.5]\n"
                           "seeds: [3]\n";
  EXPECT_EQ(error_of(text),
            "ens.yaml:8: contacts.eps: must be in [0, 1], got 1.5 (run 1: contacts.eps=1.5, seed=3)");
  // The same with the base in another file: the swept value still points at the ensemble.
  const std::string dir = kSource + "/tests/data";
  EXPECT_EQ(error_of("scene_file: scene-full.yaml\nsweep: [{key: contacts.eps, values: [1.5]}]\n", dir),
            "ens.yaml:2: contacts.eps: must be in [0, 1], got 1.5 (run 0: contacts.eps=1.5, base seed)");
}

// yaml-cpp places an empty value at the token after it, which may be lines on or past the end
// of the file; the message names the line of the `-` or `key:` that has nothing after it.
TEST(EnsemblePlan, AnEmptyValueIsReportedOnItsOwnLine) {
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - key: contacts.eps\n    values:\n      - 0.5\n      -\n\n"
                             "      # a comment line between\n      - 0.7\n"),
            "ens.yaml:9: contacts.eps: must be a number, got nothing (run 1: contacts.eps=~, base seed)");
  // The last element, at the end of the file.
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - key: contacts.eps\n    values:\n      - 0.5\n      -\n"),
            "ens.yaml:9: contacts.eps: must be a number, got nothing (run 1: contacts.eps=~, base seed)");
  // A setting with nothing after its key, before the next key and at the end.
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.eps:\nseeds: [3]\n"),
            "ens.yaml:6: contacts.eps: must be a number, got nothing (run 0: seed=3)");
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.eps:\n"),
            "ens.yaml:6: contacts.eps: must be a number, got nothing (run 0: base seed)");
  // An explicit null is where it is written, also alone on the line after its `-`.
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - key: contacts.eps\n    values:\n      - 0.5\n      -\n        ~\n"),
            "ens.yaml:10: contacts.eps: must be a number, got nothing (run 1: contacts.eps=~, base seed)");
  // An empty flow entry is at the comma that ends it.
  EXPECT_EQ(error_of(kTiny + "seeds: [1,\n   ,\n   3]\n"),
            "ens.yaml:6: seeds[1]: must be a non-negative integer, got nothing");
  // Found by review: without a final newline yaml-cpp marks the end of the text at column 0 of
  // the last line; a comment there is no value; an anchored or tagged key after an empty value
  // is the next key's; an empty value in a flow mapping that spans lines is at its key.
  const std::string empty_eps = "ens.yaml:6: contacts.eps: must be a number, got nothing (run 0: base seed)";
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.eps:"), empty_eps);
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.eps: # a comment"), empty_eps);
  EXPECT_EQ(error_of(kTiny + "seeds:\n- 1\n-"), "ens.yaml:7: seeds[1]: must be a non-negative integer, got nothing");
  EXPECT_EQ(error_of(kTiny + "seeds:\n  - 1\n  -\n# a comment"),
            "ens.yaml:7: seeds[1]: must be a non-negative integer, got nothing");
  EXPECT_EQ(error_of(kTiny + "seeds:\r\n  - 1\r\n  -\r\n# a comment\r\n"),
            "ens.yaml:7: seeds[1]: must be a non-negative integer, got nothing");
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.eps:\n  &k contacts.mu: 1\n"), empty_eps);
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.eps:\n  !!str contacts.mu: 1\n"), empty_eps);
  EXPECT_EQ(error_of(kTiny + "set: {contacts.mu: 0.3,\n      contacts.eps:\n     }\n"), empty_eps);
  EXPECT_EQ(error_of(kTiny + "set: {contacts.eps:\n      , contacts.mu: 0.3}\n"),
            "ens.yaml:5: contacts.eps: must be a number, got nothing (run 0: base seed)");
  // Found by a second review: a lone &anchor in a flow list is where it is written; an
  // apostrophe in a plain scalar opens no quotes, so the comment after it is still one; yaml-cpp
  // takes `,#` for a comment; a `? key` without a value is marked at its `?`.
  EXPECT_EQ(error_of(kTiny + "seeds: [1,\n   &a, 3]\n"),
            "ens.yaml:6: seeds[1]: must be a non-negative integer, got nothing");
  EXPECT_EQ(error_of(kTiny + "set: {contacts.mu: 0.3,\n      contacts.eps:\n        &a}\n"),
            "ens.yaml:7: contacts.eps: must be a number, got nothing (run 0: base seed)");
  EXPECT_EQ(error_of(kTiny + "set: {name: it's, contacts.eps: # see [\n     }\n"),
            "ens.yaml:5: contacts.eps: must be a number, got nothing (run 0: base seed)");
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - key: name\n    values: [it's, # c\n       , b]\n"),
            "ens.yaml:8: name: must be a string, got nothing (run 1: name=~, base seed)");
  EXPECT_EQ(error_of(kTiny + "seeds: [1,#c\n   , 3]\n"),
            "ens.yaml:6: seeds[1]: must be a non-negative integer, got nothing");
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.mu: 0.3\n  ? contacts.eps\n"),
            "ens.yaml:7: contacts.eps: must be a number, got nothing (run 0: base seed)");
}

TEST(EnsemblePlan, MisspelledSweepKeyIsReportedAtTheSweep) {
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - {key: contacts.mu_ww, values: [1]}\n"),
            "ens.yaml:6: contacts.mu_ww: unknown key, did you mean 'mu_w'? (run 0: "
            "contacts.mu_ww=1, base seed)");
}

// An unknown key is a mistake in the key, so it points at the line where the ensemble writes
// the key, not at the value that happens to be set there; a bad value still points at the value.
TEST(EnsemblePlan, AnUnknownSettingIsReportedAtItsKeyNotItsValue) {
  EXPECT_EQ(error_of(kTiny +
                     "sweep:\n"
                     "  - key: protocol.bogus\n"
                     "    values: [1, 2]\n"),
            "ens.yaml:6: protocol.bogus: unknown key; allowed keys: lattice_spacing, "
            "lattice_spacing_d, v0, t_relax, t_end, remove_piston, v_rms_at_removal, seed (run 0: "
            "protocol.bogus=1, base seed)");
  EXPECT_EQ(error_of(kTiny +
                     "sweep:\n"
                     "  - key: contacts.eps\n"
                     "    values: [1.5]\n"),
            "ens.yaml:7: contacts.eps: must be in [0, 1], got 1.5 (run 0: contacts.eps=1.5, base seed)");
  // The second of two zipped dimensions, labelled, its values one per line.
  EXPECT_EQ(error_of(kTiny +
                     "combine: zip\n"
                     "sweep:\n"
                     "  - {key: gravity, values: [1, 2]}\n"
                     "  - key: contacts.mu_ww\n"
                     "    labels: [low, high]\n"
                     "    values:\n"
                     "      - 0.1\n"
                     "      - 0.2\n"),
            "ens.yaml:8: contacts.mu_ww: unknown key, did you mean 'mu_w'? (run 0: gravity=1, "
            "contacts.mu_ww=low, base seed)");
  // A `set` entry whose value is a block mapping, which starts on the next line.
  EXPECT_EQ(error_of(kTiny +
                     "set:\n"
                     "  walls.lef:\n"
                     "    mu_w: 2\n"),
            "ens.yaml:6: walls.lef: unknown key, did you mean 'left'? (run 0: base seed)");
  // A key inside the value is written in the value: it stays at its own line.
  EXPECT_EQ(error_of(kTiny +
                     "set:\n"
                     "  walls:\n"
                     "    mu_ww: 2\n"),
            "ens.yaml:7: walls.mu_ww: unknown key, did you mean 'mu_w'? (run 0: base seed)");
}

// The same for the mappings a key set deeper than the scene goes creates on the way down, and
// for a key that runs into a value: the key, not the value, goes too deep.
TEST(EnsemblePlan, AKeySetTooDeepIsReportedAtItsKey) {
  EXPECT_EQ(error_of(kTiny +
                     "sweep:\n"
                     "  - key: measure.top.rate.value\n"
                     "    values: [1]\n"),
            "ens.yaml:6: measure.top.rate: unknown key; allowed keys: dt (run 0: "
            "measure.top.rate.value=1, base seed)");
  EXPECT_EQ(error_of(kTiny +
                     "sweep:\n"
                     "  - key: measure.top.dt.value\n"
                     "    values: [0.001]\n"),
            "ens.yaml:6: measure.top.dt: must be a number, got a mapping (run 0: "
            "measure.top.dt.value=0.001, base seed)");
  EXPECT_EQ(error_of(kTiny +
                     "sweep:\n"
                     "  - key: protocol.t_end.x\n"
                     "    values: [1]\n"),
            "ens.yaml:6: protocol.t_end.x: cannot set it: 'protocol.t_end' is '0.01', not a mapping");
}

TEST(EnsemblePlan, EnsembleLevelErrors) {
  EXPECT_EQ(error_of(kTiny + "combine: zip\nsweep:\n  - {key: gravity, values: [1, 2]}\n"
                             "  - {key: contacts.mu, values: [1, 2, 3]}\n"),
            "ens.yaml:8: sweep[1].values: zip needs equally long value lists: 2 in sweep[0].values, 3 here");
  // The aspect ratio is the first list when there is one (it said "1 before this one").
  EXPECT_EQ(error_of(kTiny + "combine: zip\naspect_ratio: {values: [2]}\nsweep:\n  - {key: contacts.mu, values: [1, 2, 3, 4]}\n"),
            "ens.yaml:8: sweep[0].values: zip needs equally long value lists: 1 in aspect_ratio.values, 4 here");
  EXPECT_EQ(error_of(kTiny + "combine: cross\n"), "ens.yaml:5: combine: must be product or zip, got 'cross'");
  EXPECT_EQ(error_of(kTiny + "seeds: {count: 0}\n"), "ens.yaml:5: seeds.count: must be in [1, 1000000], got 0");
  EXPECT_EQ(error_of(kTiny + "seeds: [1, 2, 1]\n"), "ens.yaml:5: seeds[2]: duplicate seed 1");
  EXPECT_EQ(error_of(kTiny + "seeds: 8\n"),
            "ens.yaml:5: seeds: must be {count: N, base: B} or a list of seeds, got '8'");
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: protocol.seed, values: [1]}]\n"),
            "ens.yaml:5: sweep[0].key: the seed is set by 'seeds'; vary it there");
  // Nor inside a whole protocol mapping, where 'seeds' silently replaced it.
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: protocol, values: [{t_end: 0.01, seed: 5}]}]\n"),
            "ens.yaml:5: sweep[0].values[0]: sets protocol.seed: the seed is set by 'seeds'; vary it there");
  EXPECT_EQ(error_of(kTiny + "set: {protocol: {t_end: 0.01, seed: 5}}\n"),
            "ens.yaml:5: set.protocol: sets protocol.seed: the seed is set by 'seeds'; vary it there");
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: 'contacts..mu', values: [1]}]\n"),
            "ens.yaml:5: sweep[0].key: must be a dotted scene key such as contacts.mu_w, got 'contacts..mu'");
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - {key: gravity, values: [1]}\n  - {key: gravity, values: [2]}\n"),
            "ens.yaml:7: sweep[1].key: 'gravity' is swept twice");
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: gravity, values: []}]\n"),
            "ens.yaml:5: sweep[0].values: must list at least one value");
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: gravity, values: [1, 2], labels: [a]}]\n"),
            "ens.yaml:5: sweep[0].labels: needs one label per value (2), got 1");
  EXPECT_EQ(error_of(kTiny + "aspect_ratio: {values: [1], at: fixed_height}\n"),
            "ens.yaml:5: aspect_ratio.at: must be fixed_width or fixed_count, got 'fixed_height'");
  EXPECT_EQ(error_of(kTiny + "aspect_ratio: {values: [0]}\n"),
            "ens.yaml:5: aspect_ratio.values[0]: must be in [0.01, 1000], got 0");
  EXPECT_EQ(error_of(kTiny + "aspect_ratio: {values: [1]}\nsweep: [{key: particles.count, values: [5]}]\n"),
            "ens.yaml:6: sweep[0].key: 'particles.count' is what aspect_ratio sets; sweep one or the other");
  EXPECT_EQ(error_of(kTiny + "set: {gravity: 1}\nsweep: [{key: gravity, values: [2]}]\n"),
            "ens.yaml:5: set.gravity: 'gravity' is also set by the sweep of 'gravity'");
  EXPECT_EQ(error_of(kTiny + "set: {walls.mu_w: 1}\nsweep: [{key: walls, values: [{}]}]\n"),
            "ens.yaml:5: set.walls.mu_w: 'walls.mu_w' is also set by the sweep of 'walls'");
  EXPECT_EQ(error_of(kTiny + "aspect_ratio: {values: [1]}\nset: {particles.layers: 3}\n"),
            "ens.yaml:6: set.particles.layers: 'particles.layers' is also set by the sweep of "
            "'aspect_ratio'");
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - {key: walls.left.mu_w, values: [1]}\n  - {key: walls, values: [{}]}\n"),
            "ens.yaml:7: sweep[1].key: 'walls' would replace the swept 'walls.left.mu_w'; list the "
            "wider key first");
  EXPECT_EQ(error_of(kTiny + "target_standard_error: {quantity: gamma, value: -1}\n"),
            "ens.yaml:5: target_standard_error.value: must be > 0, got -1");
  EXPECT_EQ(error_of(kTiny + "target_standard_error: {quantity: gamm, value: 0.01}\n"),
            "ens.yaml:5: target_standard_error.quantity: must be gamma or K_mu_w, got 'gamm'");
  EXPECT_EQ(error_of("seeds: [1]\nparticles: {count: 5}\n"),
            "ens.yaml:1: ensemble: missing key 'scene' or 'scene_file': an ensemble names its base "
            "scene (is this a scene file?)");
  EXPECT_EQ(error_of(kTiny + "scene_file: x.yaml\n"), "ens.yaml:5: scene_file: give only one of scene, scene_file");
  EXPECT_EQ(error_of(kTiny + "sweeps: []\n"), "ens.yaml:5: sweeps: unknown key, did you mean 'sweep'?");
  EXPECT_EQ(error_of(kTiny + "  contacts: {eps: 0.5}\nset: {contacts.eps.x: 1}\n"),
            "ens.yaml:6: contacts.eps.x: cannot set it: 'contacts.eps' is '0.5', not a mapping");
  EXPECT_EQ(error_of("scene: {}\nseeds: [1\n"), "ens.yaml:3: syntax: end of sequence flow not found");
  EXPECT_EQ(parse_ensemble_text(kTiny, "ens.yaml", ".").runs.size(), 1u);
  try {
    (void)load_ensemble_file("no/such/ensemble.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "no/such/ensemble.yaml: cannot open ensemble file "
                           "'no/such/ensemble.yaml': No such file or directory");
  }
}

TEST(EnsemblePlan, AKeySetDeeperThanAValueNamesTheEnsembleLineAndKey) {
  // The mapping measure.top.dt that setting measure.top.dt.value creates has no line of its
  // own: the error points at the set entry that made it, not at the base scene as a whole.
  EXPECT_EQ(error_of(kTiny + "set:\n  measure.top.dt.value: 0.001\n"),
            "ens.yaml:6: measure.top.dt: must be a number, got a mapping (run 0: base seed)");
  const std::string dir = kSource + "/tests/data";
  EXPECT_EQ(error_of("scene_file: scene-full.yaml\nsweep: [{key: walls.right.segments.x, values: [1]}]\n", dir),
            "ens.yaml:2: walls.right.segments: must be a list, got a mapping (run 0: "
            "walls.right.segments.x=1, base seed)");
  EXPECT_EQ(error_of("scene_file: scene-full.yaml\nset:\n  measure.top.rate.value: 1\n", dir),
            "ens.yaml:3: measure.top.rate: unknown key; allowed keys: dt (run 0: base seed)");
}

TEST(EnsemblePlan, SetEntriesMayNotWipeEachOtherOut) {
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts.eps: 0.5\n  contacts: {mu: 0.1}\n"),
            "ens.yaml:7: set.contacts: would replace 'contacts.eps', set on line 6; set each value once");
  // The other order would work, but only by the order of a mapping's keys.
  EXPECT_EQ(error_of(kTiny + "set:\n  contacts: {mu: 0.1}\n  contacts.eps: 0.5\n"),
            "ens.yaml:7: set.contacts.eps: lies inside 'contacts', set on line 6; set each value once");
  // As in a scene file ("give only one of width, width_d"): setting one spelling drops the other.
  EXPECT_EQ(error_of(kTiny + "set:\n  width_d: 10\n  width: 0.009\n"),
            "ens.yaml:7: set.width: sets the same quantity as 'width_d', set on line 6; give only one of them");
  EXPECT_EQ(error_of(kTiny + "set:\n  particles.layers: 3\n  particles.count: 5\n"),
            "ens.yaml:7: set.particles.count: sets the same quantity as 'particles.layers', set on line 6; "
            "give only one of them");
  EXPECT_EQ(error_of(kTiny + "set: {width: 0.02}\nsweep: [{key: width_d, values: [12]}]\n"),
            "ens.yaml:5: set.width: 'width' is also set by the sweep of 'width_d'");
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - {key: particles.count, values: [50]}\n"
                             "  - {key: particles.layers, values: [3]}\n"),
            "ens.yaml:7: sweep[1].key: 'particles.layers' and the swept 'particles.count' are the same "
            "quantity; sweep one of them");
  // Different quantities side by side are fine.
  const EnsemblePlan fine = plan_of(kTiny + "set: {contacts.eps: 0.5, contacts.mu: 0.1, width_d: 12}\n");
  EXPECT_EQ(fine.runs.at(0).scene.pair.eps, 0.5);
}

TEST(EnsemblePlan, SecondDocumentIsRefused) {
  EXPECT_EQ(error_of(kTiny + "---\nname: other\n"),
            "ens.yaml:5: syntax: a second YAML document starts here; a file holds one");
}

// yaml-cpp 0.7's LoadAll read empty documents at a stray ',' until memory ran out.
TEST(EnsemblePlan, StrayCommaIsRefused) {
  EXPECT_EQ(error_of(", 2]\n" + kTiny), "ens.yaml:1: syntax: unexpected ',' here");
}

// A NUL in a value a label shows, or in the ensemble's name, would fail the output's HDF5 strings
// after every run had been computed.
TEST(EnsemblePlan, NulCharactersAreRefused) {
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - key: name\n    values: [\"a\\0b\", c]\n"),
            "ens.yaml:7: sweep[0].values[0]: contains a NUL character (\\0), which the output's strings "
            "cannot hold");
  EXPECT_EQ(error_of("name: \"x\\0y\"\n" + kTiny),
            "ens.yaml:1: name: contains a NUL character (\\0), which the output's strings cannot hold");
}

TEST(EnsemblePlan, SeedRangeMayNotPassTheLargestSeed) {
  EXPECT_EQ(error_of(kTiny + "seeds: {count: 3, base: 18446744073709551615}\n"),
            "ens.yaml:5: seeds.base: must be <= 18446744073709551613 for 3 seeds (the last, base + "
            "count - 1, must not pass 2^64-1), got 18446744073709551615");
  const EnsemblePlan plan = plan_of(kTiny + "seeds: {count: 3, base: 18446744073709551613}\n");
  EXPECT_EQ(plan.runs.back().seed, 18446744073709551615u);
}

TEST(EnsemblePlan, PointsNeedNamesOfTheirOwn) {
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: walls, values: [{}, {mu_w: 2}], labels: [a, a]}]\n"),
            "ens.yaml:5: sweep[0].labels[1]: repeats 'a', so points 0 and 1 would both be 'walls=a'; "
            "give each point its own label");
  EXPECT_EQ(error_of(kTiny + "sweep:\n  - {key: contacts.mu, values: [0.1, 0.2]}\n"
                             "  - {key: gravity, values: [1, 2, 1]}\n"),
            "ens.yaml:7: sweep[1].values[2]: repeats '1', so points 0 and 2 would both be "
            "'contacts.mu=0.1, gravity=1'; give each point its own value");
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: walls, values: [{}], labels: [\"a\\nb\"]}]\n"),
            "ens.yaml:5: sweep[0].labels[0]: must be one line (the output lists the points' labels one "
            "per line), got 'a\\nb'");
  // zip may repeat a value in one list as long as the points differ.
  EXPECT_EQ(plan_of(kTiny + "combine: zip\nsweep:\n  - {key: contacts.mu, values: [0.1, 0.1]}\n"
                            "  - {key: gravity, values: [1, 2]}\n").points, 2);
}

TEST(EnsemblePlan, NameWithASlashIsNoDefaultOutput) {
  EXPECT_EQ(error_of("name: \"wall/roughness v2\"\n" + kTiny),
            "ens.yaml:1: name: must not contain '/' when it names the output (NAME.h5 in the working "
            "directory); give output: for a file elsewhere");
  EXPECT_EQ(plan_of("name: \"wall/roughness v2\"\noutput: v2.h5\n" + kTiny).name, "wall/roughness v2");
}

TEST(EnsemblePlan, ALongSweptValueIsCutShortInTheMessage) {
  const std::string word(5'000, 'a');
  const std::string shown = word.substr(0, 60) + "...";
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: gravity, values: [" + word + "]}]\n"),
            "ens.yaml:5: gravity: must be a number, got '" + shown + "' (run 0: gravity=" + shown + ", base seed)");
  // Also where a repeated value names the point both would be.
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: gravity, values: [" + word + ", " + word + "]}]\n"),
            "ens.yaml:5: sweep[0].values[1]: repeats '" + shown + "', so points 0 and 1 would both be "
            "'gravity=" + shown + "'; give each point its own value");
}

TEST(EnsemblePlan, TargetOutputAndName) {
  const std::string text = kTiny + "  measure: {top: {dt: 5e-4}}\ntarget_standard_error: {quantity: gamma, value: 0.01}\n";
  const EnsemblePlan plan = parse_ensemble_text(text, "studies/my-study.yaml", "studies");
  EXPECT_EQ(plan.name, "my-study");
  EXPECT_EQ(plan.output, "my-study.h5");
  EXPECT_EQ(plan.source, "studies/my-study.yaml");
  ASSERT_TRUE(plan.target.has_value());
  EXPECT_EQ(plan.target->quantity, "gamma");
  EXPECT_EQ(plan.target->value, 0.01);
  EXPECT_EQ(plan.yaml_text, text);
  // Gamma and K mu_w are fitted to the top: a target on them needs it measured in every run.
  EXPECT_EQ(error_of(kTiny + "target_standard_error: {quantity: K_mu_w, value: 0.01}\n"),
            "ens.yaml:5: target_standard_error: needs measure.top in every run's scene (K_mu_w is fitted to the "
            "top), and run 0 (seed=77) does not measure it");
  // ... and a fall: a pile kept on its piston has no Gamma, and the target would run every seed.
  EXPECT_EQ(error_of(kTiny + "  measure: {top: {}}\nset: {protocol.remove_piston: false}\n"
                             "target_standard_error: {quantity: gamma, value: 0.01}\n"),
            "ens.yaml:7: target_standard_error: needs a fall in every run (gamma is fitted to it), and run 0 "
            "(seed=77) keeps its piston (protocol.remove_piston: false)");
  // A file name may hold any bytes; the name, an HDF5 string, is UTF-8 (each other byte U+FFFD).
  const EnsemblePlan latin1 = parse_ensemble_text(kTiny, "studies/caf\xe9.yaml", "studies");
  EXPECT_EQ(latin1.name, "caf\xef\xbf\xbd");
  EXPECT_EQ(latin1.output, "caf\xef\xbf\xbd.h5");
  const EnsemblePlan named = plan_of("name: other\noutput: out/x.h5\n" + kTiny);
  EXPECT_EQ(named.name, "other");
  EXPECT_EQ(named.output, "out/x.h5");
  EXPECT_FALSE(named.target.has_value());
}

TEST(EnsemblePlan, ExpectedCostIsParticlesTimesSimulatedTime) {
  const EnsemblePlan plan = plan_of(kTiny + "sweep: [{key: particles.count, values: [50, 200]}]\n");
  EXPECT_DOUBLE_EQ(plan.runs[0].expected_cost, 50 * 0.015);
  EXPECT_DOUBLE_EQ(plan.runs[1].expected_cost, 200 * 0.015);
}

// `measure: all` in the base scene reads as every measurement listed, so that a setting can drop
// or refine one of them (it was refused: "'measure' is 'all', not a mapping").
TEST(EnsemblePlan, SettingsRefineAMeasureAll) {
  const std::string all = kTiny + "  measure: all\n";
  const Scene dropped = plan_of(all + "set: {measure.snapshots: false}\n").runs.at(0).scene;
  EXPECT_FALSE(dropped.measure.snapshots.enabled);
  EXPECT_TRUE(dropped.measure.packing.enabled && dropped.measure.pressure.enabled && dropped.measure.top.enabled &&
              dropped.measure.cracks.enabled && dropped.measure.energy.enabled);
  const Scene refined = plan_of(all + "set: {measure.energy.dt: 2e-3}\n").runs.at(0).scene;
  Scene expected = plan_of(all).runs.at(0).scene;
  EXPECT_NE(expected.measure.energy.dt, 2e-3);
  expected.measure.energy.dt = 2e-3;
  EXPECT_TRUE(refined == expected) << scene_to_yaml(refined);
}

// A value that changes nothing would average one scene under two labels (found by review).
TEST(EnsemblePlan, PointsThatRunTheSameSceneAreRefused) {
  const std::string why = ": this value changes nothing (another key of the scene overrides it, as walls.mu_w does "
                          "contacts.mu_w; it is the same number written otherwise; or an aspect ratio rounds to the same lattice)";
  EXPECT_EQ(error_of(kTiny + "  walls: {mu_w: 0.5}\nsweep: [{key: contacts.mu_w, values: [0, 1.0, 2.0]}]\n"),
            "ens.yaml:6: sweep[0].values[1]: point 1 (contacts.mu_w=1.0) runs the same scene as point 0 (contacts.mu_w=0)" + why);
  EXPECT_EQ(error_of(kTiny + "sweep: [{key: contacts.eps, values: [0.5, 0.50]}]\n"),
            "ens.yaml:5: sweep[0].values[1]: point 1 (contacts.eps=0.50) runs the same scene as point 0 (contacts.eps=0.5)" + why);
  EXPECT_EQ(error_of(kTiny + "aspect_ratio: {values: [1.0, 1.02]}\n"),
            "ens.yaml:5: aspect_ratio.values[1]: point 1 (aspect_ratio=1.02) runs the same scene as point 0 (aspect_ratio=1.0)" + why);
  // Zipped points differ in every list: the message points at the first list.
  EXPECT_EQ(error_of(kTiny + "  walls: {mu_w: 0.5}\ncombine: zip\nsweep:\n  - {key: contacts.mu_w, values: [0, 1]}\n"
                             "  - {key: stability.max_events, values: [0, 0]}\n"),
            "ens.yaml:8: sweep[0].values: point 1 (contacts.mu_w=1, stability.max_events=0) runs the same scene as "
            "point 0 (contacts.mu_w=0, stability.max_events=0): their values change nothing" + why.substr(std::string(": this value changes nothing").size()));
  // Values that do change the scene are points of their own.
  EXPECT_EQ(plan_of(kTiny + "sweep: [{key: contacts.mu_w, values: [0, 1.0, 2.0]}]\n").points, 3);
}

// Every rank simulates a run from its scene's YAML (rank 0 sends no other): read back, it is the
// plan's scene field for field, random walls, strips and a fixed-count aspect ratio included.
TEST(EnsemblePlan, EachRunCarriesItsSceneAsYaml) {
  const EnsemblePlan plan = plan_of(kTiny +
                                    "  walls: {strips: [{y_s_h0: 0.5, width_d: 2, mu_w: 3}]}\n"
                                    "sweep: [{key: contacts.mu_w, values: [0.5, 2]}]\n");
  for (const auto& run : plan.runs) {
    EXPECT_EQ(scene_to_yaml(parse_scene_text(run.scene_yaml, "run.yaml")), run.scene_yaml);
    EXPECT_TRUE(parse_scene_text(run.scene_yaml, "run.yaml") == run.scene) << run.scene_yaml;
  }
  const EnsemblePlan varied = plan_of(kTiny +
                                      "sweep: [{key: walls, values: [{random: {amplitude: 0.3, correlation_length_d: 3}},"
                                      " {strips: [{y_s_h0: 0.3, width_d: 2, mu_w: 2}]}]}]\n"
                                      "aspect_ratio: {values: [1.3, 2.7], at: fixed_count}\nseeds: {count: 2, base: 77}\n");
  ASSERT_EQ(varied.runs.size(), 8u);
  for (const auto& run : varied.runs)
    EXPECT_TRUE(parse_scene_text(run.scene_yaml, "run.yaml") == run.scene) << run.scene_yaml;
  EXPECT_NE(plan.runs[0].scene_yaml, plan.runs[1].scene_yaml);
}

// The published FNV-1a 64 test vectors: the hash is the same under every compiler and library.
static_assert(stable_hash64("") == 0xcbf29ce484222325ULL);
TEST(StableHash, MatchesTheFnv1a64TestVectors) {
  EXPECT_EQ(stable_hash64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(stable_hash64("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(stable_hash64(std::string_view("\0", 1)), 0xaf63bd4c8601b7dfULL);
  EXPECT_EQ(stable_hash64("bar", stable_hash64("foo")), stable_hash64("foobar"));  // in pieces
}

TEST(EnsemblePlan, FingerprintCoversVersionEnsembleTextAndEveryRunsScene) {
  const std::string text = kTiny + "sweep: [{key: contacts.mu_w, values: [0.5, 2]}]\n";
  const EnsemblePlan plan = plan_of(text);
  std::string what = std::string(FALLENS_VERSION) + "\n" + text;
  for (const auto& run : plan.runs) what += "\n---\n" + run.scene_yaml;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016" PRIx64, stable_hash64(what));
  EXPECT_EQ(plan.fingerprint, std::string(hex) + ":2");
  EXPECT_EQ(plan_of(text).fingerprint, plan.fingerprint);
  EXPECT_NE(plan_of(text + "seeds: [3]\n").fingerprint, plan.fingerprint);
}

TEST(EnsemblePlan, AnEditedSceneFileIsAnotherEnsemble) {
  const auto dir = std::filesystem::temp_directory_path() / ("fallens-fp-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto write_scene = [&](const std::string& mu) {
    std::ofstream(dir / "base.yaml") << "particles: {count: 100}\nwidth_d: 10.1\ncontacts: {mu: " << mu
                                     << "}\nprotocol: {t_relax: 0.005, t_end: 0.01, seed: 77}\n";
  };
  const std::string text = "scene_file: base.yaml\nseeds: [1]\n";
  write_scene("0.5");
  const std::string before = parse_ensemble_text(text, "ens.yaml", dir.string()).fingerprint;
  write_scene("0.6");
  const std::string after = parse_ensemble_text(text, "ens.yaml", dir.string()).fingerprint;
  std::filesystem::remove_all(dir);
  EXPECT_NE(before, after);
  EXPECT_EQ(before.substr(16), ":1");
}

TEST(EnsemblePlan, FormatPlanListsRunsAndEndsWithTheTotal) {
  const EnsemblePlan plan = plan_of(kTiny + "sweep: [{key: contacts.mu_w, values: [0.5, 1]}]\nseeds: [3, 4]\n");
  const std::string table = format_plan(plan);
  ASSERT_FALSE(table.empty());
  EXPECT_EQ(table.back(), '\n');
  const std::string last = table.substr(table.rfind('\n', table.size() - 2) + 1);
  EXPECT_EQ(last, "total: 4 runs\n");
  EXPECT_NE(table.find("index  point  contacts.mu_w  seed  N\n"), std::string::npos) << table;
  EXPECT_NE(table.find("3      1      1              4     100\n"), std::string::npos) << table;
}

TEST(EnsemblePlan, ShardsCoverEveryIndexExactlyOnce) {
  for (int shards = 1; shards <= 5; ++shards) {
    std::multiset<int64_t> seen;
    for (int shard = 0; shard < shards; ++shard)
      for (int64_t i : shard_indices(13, shard, shards)) {
        EXPECT_EQ(i % shards, shard);
        seen.insert(i);
      }
    EXPECT_EQ(seen.size(), 13u);
    for (int64_t i = 0; i < 13; ++i) EXPECT_EQ(seen.count(i), 1u) << i;
  }
  EXPECT_TRUE(shard_indices(2, 3, 4).empty());
  EXPECT_THROW((void)shard_indices(10, 2, 2), std::invalid_argument);
  EXPECT_THROW((void)shard_indices(10, -1, 2), std::invalid_argument);
  EXPECT_THROW((void)shard_indices(10, 0, 0), std::invalid_argument);
}

TEST(EnsemblePlan, TellsEnsemblesFromScenes) {
  EXPECT_TRUE(is_ensemble_text(kTiny));
  EXPECT_TRUE(is_ensemble_text("scene_file: a.yaml\n"));
  EXPECT_FALSE(is_ensemble_text("particles: {count: 5}\n"));
  EXPECT_FALSE(is_ensemble_text("a: [1\n"));
  EXPECT_FALSE(is_ensemble_text(""));
  EXPECT_TRUE(is_ensemble_file(kSource + "/ensembles/default.yaml"));
  EXPECT_FALSE(is_ensemble_file(kSource + "/scenes/duran1996.yaml"));
  EXPECT_FALSE(is_ensemble_file("no/such/file.yaml"));
}

// ---- the shipped files ----

TEST(ShippedEnsembles, EveryFileExpandsAndValidates) {
  std::vector<std::string> files{kSource + "/tests/data/ensemble-tiny.yaml"};
  for (const auto& entry : std::filesystem::directory_iterator(kSource + "/ensembles"))
    if (entry.path().extension() == ".yaml") files.push_back(entry.path().string());
  EXPECT_GE(files.size(), 5u);
  for (const auto& file : files) {
    SCOPED_TRACE(file);
    const EnsemblePlan plan = load_ensemble_file(file);
    EXPECT_EQ(static_cast<int64_t>(plan.runs.size()), plan.points * plan.seeds_per_point);
    EXPECT_EQ(plan.output, plan.name + ".h5");
    EXPECT_EQ(format_plan(plan).substr(format_plan(plan).rfind("total:")),
              "total: " + std::to_string(plan.runs.size()) + " runs\n");
  }
}

TEST(ShippedEnsembles, DefaultIsSmall) {
  const EnsemblePlan plan = load_ensemble_file(kSource + "/ensembles/default.yaml");
  EXPECT_EQ(plan.points, 2);
  EXPECT_EQ(plan.seeds_per_point, 4);
  double cost = 0.0;
  for (const auto& run : plan.runs) {
    cost += run.expected_cost;
    const MeasurementSpec& m = run.scene.measure;
    EXPECT_TRUE(m.packing.enabled && m.pressure.enabled && m.top.enabled && m.cracks.enabled &&
                m.energy.enabled && m.snapshots.enabled);
  }
  // At most the cost of 6 runs of the paper scene (N = 1562 over 0.05 + 0.1 s, about 1 s each).
  EXPECT_LT(cost, 6 * 1562 * 0.15);
}

TEST(ShippedEnsembles, AspectRatioStudyCoversFourRatiosAtThePaperWidth) {
  const EnsemblePlan plan = load_ensemble_file(kSource + "/ensembles/duran1996-aspect-ratio.yaml");
  EXPECT_GE(plan.points, 4);
  EXPECT_GE(plan.seeds_per_point, 8);
  for (const auto& run : plan.runs) {
    EXPECT_DOUBLE_EQ(run.scene.width, 20.2 * 1.5e-3);
    EXPECT_EQ(run.scene.protocol.t_end, 0.1);
  }
  EXPECT_NEAR(initial_aspect_ratio(plan.runs.front().scene), 1.0, 0.05);
  EXPECT_NEAR(initial_aspect_ratio(plan.runs.back().scene), 5.0, 0.05);
  ASSERT_TRUE(plan.target.has_value());
}

TEST(ShippedEnsembles, EngravedStripsSitAtAQuarterAndAHalfOfThePile) {
  const EnsemblePlan plan = load_ensemble_file(kSource + "/ensembles/engraved-strip.yaml");
  ASSERT_EQ(plan.points, 3);
  const auto& runs = plan.runs;
  const size_t per = static_cast<size_t>(plan.seeds_per_point);
  EXPECT_TRUE(runs[0].scene.left_wall.uniform());
  for (const double fraction : {0.25, 0.5}) {
    const Scene& s = runs[(fraction == 0.25 ? 1 : 2) * per].scene;
    const double h0 = initial_pile_height(s), d = s.particles.diameter;
    for (const WallFrictionMap* wall : {&s.left_wall, &s.right_wall}) {
      EXPECT_EQ(wall->at(fraction * h0).mu, 3.0 * wall->base().mu);
      EXPECT_EQ(wall->at(fraction * h0 + 1.01 * d).mu, wall->base().mu);
      EXPECT_EQ(wall->at(fraction * h0 - 0.99 * d).mu, 3.0 * wall->base().mu);
    }
  }
}

TEST(ShippedEnsembles, WallRoughnessKeepsTheMeanAndSweepsMuW) {
  const EnsemblePlan plan = load_ensemble_file(kSource + "/ensembles/wall-roughness.yaml");
  ASSERT_EQ(plan.points, 6);
  const size_t per = static_cast<size_t>(plan.seeds_per_point);
  std::vector<double> uniform_mu;
  for (size_t p = 0; p < 4; ++p) {
    EXPECT_TRUE(plan.runs[p * per].scene.left_wall.uniform());
    uniform_mu.push_back(plan.runs[p * per].scene.left_wall.base().mu);
  }
  EXPECT_EQ(uniform_mu, (std::vector<double>{0, 0.25, 0.5, 1.0}));
  for (size_t p = 4; p < 6; ++p) {
    const WallFrictionMap& wall = plan.runs[p * per].scene.left_wall;
    double sum = 0.0, length = 0.0;
    for (size_t k = 0; k < wall.values().size(); ++k) {
      const double dy = wall.edges()[k + 1] - wall.edges()[k];
      sum += wall.values()[k].mu * dy;
      length += dy;
    }
    EXPECT_NEAR(sum / length, 1.0, 0.15) << "point " << p;  // about 24 patches: loose bound
  }
}

TEST(ShippedEnsembles, TinyEnsembleIsTiny) {
  const EnsemblePlan plan = load_ensemble_file(kSource + "/tests/data/ensemble-tiny.yaml");
  EXPECT_GE(plan.runs.size(), 4u);
  EXPECT_LE(plan.runs.size(), 6u);
  for (const auto& run : plan.runs) {
    const Scene& s = run.scene;
    EXPECT_EQ(s.particles.count, 100);
    EXPECT_DOUBLE_EQ(s.width, 10.1 * s.particles.diameter);
    EXPECT_EQ(s.protocol.t_relax, 0.005);
    EXPECT_EQ(s.protocol.t_end, 0.01);
    EXPECT_TRUE(s.measure.top.enabled && s.measure.pressure.enabled && s.measure.cracks.enabled);
    EXPECT_FALSE(s.measure.packing.enabled || s.measure.snapshots.enabled || s.measure.energy.enabled);
  }
}
