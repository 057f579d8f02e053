#pragma once
// Reading YAML nodes into checked values, shared by the scene and ensemble parsers. Private to
// fallens_config so that the public headers stay free of yaml-cpp. Every failure is a
// ConfigError that names the file, the 1-based line and the dotted key path of the value.
#include <yaml-cpp/yaml.h>

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fallens/scene.hpp"

namespace fallens::detail {

// A subtree put into a document from elsewhere (an ensemble's sweep value or seed). Errors at
// or below `path` name `file`. `line` stands in where the substituted node has no position
// (values the ensemble computes, such as the seed). `key_line` is where `path` itself is
// written, which for a sweep is not where its values are: errors about the key rather than the
// value point there (an unknown key, or a mapping that setting `path` created on the way down,
// as for a key set deeper than the scene goes: measure.top.dt.value).
struct Substitution {
  std::string path;
  std::string file;
  int line = 0;
  int key_line = 0;
  std::string_view text;  // the text of `file`, which outlives the reading (see Sources::text)
};

// Where the nodes of one document came from.
struct Sources {
  std::string file;                         // the document's own file (or source name)
  std::string root_label;                   // KEY of errors about the document as a whole
  std::vector<Substitution> substitutions;  // the deepest matching path wins
  std::string context;                      // appended to every reason (the run being expanded)
  // The text of `file` as parsed, kept by the caller while the document is read: an empty
  // value's line is found in it (yaml-cpp places one at the token after it).
  std::string_view text;
};

// One value with the key path that names it and the nodes that locate it in the file.
struct Item {
  std::string path;  // "" for the document root
  YAML::Node key;    // undefined for list elements and the root
  YAML::Node value;
};

[[nodiscard]] std::string child_path(const std::string& parent, std::string_view key);

// Range requirements with their messages ("must be in [0, 1]").
enum class Range { kAny, kPositive, kNonNegative, kUnit, kSigned, kFraction };

class Reader {
 public:
  explicit Reader(Sources sources) : sources_(std::move(sources)) {}

  [[noreturn]] void fail(const Item& at, const std::string& reason) const;
  // Fails with "REQUIREMENT, got TEXT" (TEXT as written in the file) unless `ok`.
  void require(const Item& at, bool ok, std::string_view requirement) const;
  // The same, with the requirement's text made only if it fails: for checks in a loop over a
  // list, where making the message would cost more than the check (the times of a measure).
  template <std::invocable Requirement>
  void require(const Item& at, bool ok, Requirement&& requirement) const {
    if (!ok) require(at, false, std::string_view(std::string(requirement())));
  }
  [[nodiscard]] int line(const Item& at) const;

  // The entries of a mapping (null counts as empty) once unknown and duplicate keys are ruled out.
  [[nodiscard]] std::vector<Item> entries(const Item& map,
                                          std::span<const std::string_view> allowed) const;
  // The same for a mapping whose keys are free (ensemble `set:`), duplicates still ruled out.
  [[nodiscard]] std::vector<Item> any_entries(const Item& map) const;
  // The elements of a list.
  [[nodiscard]] std::vector<Item> elements(const Item& list) const;

  [[nodiscard]] double number(const Item& at, Range range = Range::kAny) const;
  [[nodiscard]] int64_t integer(const Item& at) const;
  [[nodiscard]] uint64_t unsigned_integer(const Item& at) const;
  [[nodiscard]] bool boolean(const Item& at) const;
  [[nodiscard]] std::string string(const Item& at) const;
  // Whether an ensemble's set or sweep put exactly this entry here (not the scene file).
  [[nodiscard]] bool substituted(const Item& at) const {
    const Substitution* s = substitution(at.path);
    return s && s->path == at.path;
  }

 private:
  [[nodiscard]] const Substitution* substitution(const std::string& path) const;
  [[nodiscard]] const Substitution* origin(const Item& at) const;
  [[nodiscard]] const std::string& file(const Item& at) const;
  // Where the key of `at` is written, for failures about the key itself (an unknown key).
  [[nodiscard]] int key_line(const Item& at) const;
  [[noreturn]] void fail(const Item& at, int line, const std::string& reason) const;
  [[nodiscard]] std::vector<Item> checked_entries(
      const Item& map, const std::span<const std::string_view>* allowed) const;
  Sources sources_;
};

// The checked entries of one mapping, looked up by key.
class Fields {
 public:
  Fields(const Reader& reader, const Item& map, std::span<const std::string_view> allowed)
      : reader_(&reader), items_(reader.entries(map, allowed)) {}

  [[nodiscard]] const Item* get(std::string_view key) const;
  // The entry among alternative spellings of one quantity; nullptr if none is given, a
  // failure ("give only one of ...") at the later one if several are.
  [[nodiscard]] const Item* one_of(std::span<const std::string> keys) const;
  [[nodiscard]] const Reader& reader() const { return *reader_; }

  [[nodiscard]] double number(std::string_view key, double fallback, Range range) const;
  [[nodiscard]] bool boolean(std::string_view key, bool fallback) const;

 private:
  const Reader* reader_;
  std::vector<Item> items_;
};

// How an unexpected value is quoted in a message: 'abc', a list, a mapping, nothing.
[[nodiscard]] std::string describe(const YAML::Node& node);
// Text from a file as a message may echo it: bytes that are neither printable ASCII nor UTF-8
// escaped (\n, \t, \xNN), cut after kShownLength characters with "...".
inline constexpr size_t kShownLength = 60;
[[nodiscard]] std::string shown(std::string_view text);
// The length of the UTF-8 character at text[at] (1 to 4 bytes), or 0 if the bytes there are
// not one (RFC 3629: no overlong forms, no surrogates, nothing past U+10FFFF, no cut sequence);
// its code point goes to *code_point when given.
[[nodiscard]] size_t utf8_character(std::string_view text, size_t at, uint32_t* code_point = nullptr);
// `text` with each byte that is not part of a UTF-8 character replaced by U+FFFD: for names
// taken from file names, which may hold any bytes, where the output's strings are UTF-8.
[[nodiscard]] std::string valid_utf8(std::string_view text);
// The shortest decimal text that reads back as the same double.
[[nodiscard]] std::string format_number(double value);
// The value as one line of YAML (scalars as written, collections in flow style).
[[nodiscard]] std::string compact_yaml(const YAML::Node& node);

// Parses YAML text; a syntax error becomes ConfigError(file, line, "syntax", message), and so
// does a second document (yaml-cpp's Load would silently drop it).
[[nodiscard]] YAML::Node load_yaml(const std::string& text, const std::string& file);
// The whole content of `path`. If it cannot be read: ConfigError(error_file, error_line,
// error_key, "cannot open KIND file 'PATH': REASON").
[[nodiscard]] std::string read_text_file(const std::string& path, std::string_view kind,
                                         const std::string& error_file, int error_line,
                                         const std::string& error_key);

// ---- scene documents (defined in scene_yaml.cpp) ----

// Validates a scene mapping (null counts as empty) into a Scene.
[[nodiscard]] Scene parse_scene_node(const YAML::Node& root, const Sources& sources);
// Only the geometry (particles, width, protocol) of a scene mapping, the rest left at its
// defaults: what an ensemble needs to derive layers or width from an aspect ratio before the
// values that depend on h0 (heights in h0 on the walls) can be read.
[[nodiscard]] Scene parse_scene_geometry(const YAML::Node& root, const Sources& sources);
// Sets the value at the dotted scene key `where.path`, creating mappings on the way. Other
// spellings of the same quantity are dropped (width for width_d, count for layers), so that a
// substituted value replaces the base's whatever unit either uses.
void set_scene_value(YAML::Node& root, const Substitution& where, const YAML::Node& value);
// Whether two dotted scene keys are other spellings of one quantity (width and width_d,
// particles.count and particles.layers), of which set_scene_value keeps only the last set.
[[nodiscard]] bool same_quantity(const std::string& a, const std::string& b);

}  // namespace fallens::detail
