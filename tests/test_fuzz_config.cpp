// A deterministic mutation sweep of the configuration edge (ctest label `stress`): the shipped
// scene and ensemble files, each mutated a few places at a time (a value replaced by a hostile
// token, a line deleted, doubled, moved or re-indented, bytes inserted, the file cut short),
// then parsed. Every mutant must either give a validated result or be refused with a
// ConfigError whose what() is "FILE:LINE: KEY: REASON" (or "FILE: REASON") — no other
// exception, no crash (the sanitizer build, scripts/sanitize-tests.sh, sees memory errors).
// An accepted scene must also survive its own round trip, scene_to_yaml then parse: that text
// is what every ensemble run stores so that it can be rerun alone.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "fallens/config_error.hpp"
#include "fallens/ensemble_plan.hpp"
#include "fallens/scene_yaml.hpp"
#include "fuzz_draw.hpp"

using namespace fallens;
using fallens::testing::Draw;
using fallens::testing::from_environment;

namespace {

// Mutants of each file; 400 of each of the five take about 2 s in a Release build. A campaign:
// FALLENS_FUZZ_FIRST=K FALLENS_FUZZ_MUTANTS=M runs mutants K .. K+M-1 of each file.
constexpr uint64_t kMutants = 400;

// Values a user (or a broken editor) could put where a number, a word or a list belongs.
constexpr std::string_view kHostileTokens[] = {
    "-1",    "0",       "-0",    "1e308", "1e999",  "1e-320", "nan",   ".nan",  ".inf",
    "-.inf", "[]",      "{}",    "~",     "null",   "abc",    "\"\"",  "true",  "0x10",
    "1_000", "[1, 2]",  "{a: 1}", "&a 1", "*a",     "*zz",    "'",     "\"open", "!!binary aGk=",
    "18446744073709551616", "9223372036854775807", "-9223372036854775809", "1e-9", "2", "1.5",
    "[0.1, 0.2, 0.3]", "- 1", ": :", "|", ">", "#", "\t1", "\xff\xfe", "\xc3\x28", "\x01"};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += line + "\n";
  return text;
}

// One mutation of `lines` in place.
void mutate(Draw& g, std::vector<std::string>& lines) {
  if (lines.empty()) {
    lines.emplace_back(kHostileTokens[g.i(0, std::size(kHostileTokens) - 1)]);
    return;
  }
  const auto at = static_cast<size_t>(g.i(0, int64_t(lines.size()) - 1));
  std::string& line = lines[at];
  switch (g.i(0, 7)) {
    case 0:
    case 1: {  // replace the value after a "key:" (or a list item) by a hostile token
      const auto colon = line.find(": ");
      const auto cut = colon != std::string::npos ? colon + 2 : line.find_first_not_of(' ');
      const std::string token(kHostileTokens[g.i(0, std::size(kHostileTokens) - 1)]);
      line = (cut == std::string::npos ? line : line.substr(0, cut)) + token;
      break;
    }
    case 2:  // a line deleted
      lines.erase(lines.begin() + int64_t(at));
      break;
    case 3:  // a line doubled: duplicate keys
      lines.insert(lines.begin() + int64_t(at), line);
      break;
    case 4:  // a line moved under another parent
      std::swap(line, lines[static_cast<size_t>(g.i(0, int64_t(lines.size()) - 1))]);
      break;
    case 5:  // re-indented
      line = g.chance(0.5) ? "  " + line : line.substr(std::min<size_t>(2, line.size()));
      break;
    case 6: {  // a byte inserted: printable, control or not UTF-8
      const char bytes[] = {'"', '\'', '[', '{', ':', '-', '#', '&', '*', '\t', '\x7f', '\xff', '\0'};
      line.insert(static_cast<size_t>(g.i(0, int64_t(line.size()))), 1,
                  bytes[g.i(0, std::size(bytes) - 1)]);
      break;
    }
    default:  // the file cut short, mid-line
      line = line.substr(0, static_cast<size_t>(g.i(0, int64_t(line.size()))));
      lines.resize(at + 1);
      break;
  }
}

std::string mutant(const std::string& text, uint64_t k) {
  Draw g(k);
  std::vector<std::string> lines = lines_of(text);
  for (int64_t m = g.i(1, 3); m > 0; --m) mutate(g, lines);
  return joined(lines);
}

// The refusal a user reads: it names a file, and the file comes first.
void expect_named(const ConfigError& e) {
  EXPECT_FALSE(e.file().empty()) << e.what();
  EXPECT_FALSE(e.reason().empty()) << e.what();
  EXPECT_EQ(std::string(e.what()).rfind(e.file() + ":", 0), 0u) << e.what();
  if (e.line() > 0) {
    EXPECT_FALSE(e.key().empty()) << e.what();
  }
}

void expect_round_trip(const Scene& scene) {
  const std::string yaml = scene_to_yaml(scene);
  try {
    EXPECT_EQ(scene_to_yaml(parse_scene_text(yaml, "round-trip.yaml")), yaml);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "an accepted scene does not parse back: " << e.what() << "\n" << yaml;
  }
}

struct Tally {
  int accepted = 0, refused = 0;
};

// Parses each mutant of `path` with `parse`, which returns the scenes to round-trip.
template <class Parse>
Tally sweep(const std::string& path, Parse&& parse) {
  const std::string text = read_file(path);
  EXPECT_FALSE(text.empty()) << path;
  const uint64_t first = from_environment("FALLENS_FUZZ_FIRST", 0);
  const uint64_t mutants = from_environment("FALLENS_FUZZ_MUTANTS", kMutants);
  Tally tally;
  for (uint64_t k = first; k < first + mutants; ++k) {
    const std::string yaml = mutant(text, k);
    SCOPED_TRACE(path + ", mutant " + std::to_string(k) + ":\n" + yaml);
    try {
      for (const Scene& scene : parse(yaml)) expect_round_trip(scene);
      ++tally.accepted;
    } catch (const ConfigError& e) {
      expect_named(e);
      ++tally.refused;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a ConfigError: " << e.what();
    }
  }
  std::printf("  %s: %d mutants accepted, %d refused\n", path.c_str(), tally.accepted, tally.refused);
  return tally;
}

const std::string kRoot = FALLENS_SOURCE_DIR;

}  // namespace

TEST(FuzzConfig, SceneMutantsAreAcceptedOrRefusedByName) {
  for (const char* file : {"scenes/duran1996.yaml", "tests/data/scene-full.yaml"}) {
    const Tally t = sweep(kRoot + "/" + file, [](const std::string& yaml) {
      return std::vector<Scene>{parse_scene_text(yaml, "mutant.yaml")};
    });
    // A sweep that refuses everything tests only the first error path.
    EXPECT_GT(t.accepted, 0) << file;
    EXPECT_GT(t.refused, 0) << file;
  }
}

TEST(FuzzConfig, EnsembleMutantsAreAcceptedOrRefusedByName) {
  for (const char* file : {"ensembles/default.yaml", "ensembles/duran1996-aspect-ratio.yaml",
                           "ensembles/engraved-strip.yaml", "ensembles/wall-roughness.yaml"}) {
    const Tally t = sweep(kRoot + "/" + file, [](const std::string& yaml) {
      const EnsemblePlan plan = parse_ensemble_text(yaml, "mutant.yaml", kRoot + "/ensembles");
      // What a run stores to be rerun alone, and what every rank simulates: the scene read back
      // from it is the plan's, field for field. The first few runs stand for the rest.
      std::vector<Scene> scenes;
      for (size_t r = 0; r < plan.runs.size() && r < 3; ++r) {
        EXPECT_EQ(scene_to_yaml(plan.runs[r].scene), plan.runs[r].scene_yaml);
        EXPECT_TRUE(parse_scene_text(plan.runs[r].scene_yaml, "run.yaml") == plan.runs[r].scene) << plan.runs[r].scene_yaml;
        scenes.push_back(plan.runs[r].scene);
      }
      return scenes;
    });
    EXPECT_GT(t.accepted, 0) << file;
    EXPECT_GT(t.refused, 0) << file;
  }
}
