#include "yaml_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>
#include <string_view>
#include <vector>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include "fallens/config_error.hpp"

namespace fallens::detail {

std::string child_path(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

static std::string element_path(const std::string& parent, size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "'" + shown(node.Scalar()) + "'";
}

size_t utf8_character(std::string_view text, size_t at, uint32_t* code_point) {
  const auto lead = static_cast<unsigned char>(text[at]);
  const size_t n = lead < 0x80 ? 1 : lead < 0xC2 ? 0 : lead < 0xE0 ? 2 : lead < 0xF0 ? 3 : lead < 0xF5 ? 4 : 0;
  if (n == 0 || at + n > text.size()) return 0;
  uint32_t code = n == 1 ? lead : lead & (0x7Fu >> n);
  for (size_t k = 1; k < n; ++k) {
    const auto byte = static_cast<unsigned char>(text[at + k]);
    if ((byte & 0xC0) != 0x80) return 0;
    code = (code << 6) | (byte & 0x3F);
  }
  const uint32_t least[] = {0, 0, 0x80, 0x800, 0x10000};
  if (code < least[n] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return 0;
  if (code_point) *code_point = code;
  return n;
}

std::string valid_utf8(std::string_view text) {
  std::string out;
  for (size_t at = 0; at < text.size();) {
    const size_t n = utf8_character(text, at);
    out += n > 0 ? text.substr(at, n) : std::string_view("\xEF\xBF\xBD");
    at += std::max<size_t>(n, 1);
  }
  return out;
}

// The length of the character of two to four bytes at `at` that a terminal prints as such, 0
// if there is none: names such as "μ_w" stay readable, while binary bytes, ill-formed sequences
// and characters that steer a terminal (C1 controls such as CSI U+009B, bidi overrides
// U+202A-E and U+2066-9) are escaped byte by byte.
static size_t printable_utf8_sequence(std::string_view text, size_t at) {
  uint32_t code = 0;
  const size_t n = utf8_character(text, at, &code);
  if (n < 2 || code <= 0x9F || (code >= 0x202A && code <= 0x202E) || (code >= 0x2066 && code <= 0x2069)) return 0;
  return n;
}

static std::string escaped(unsigned char byte) {
  if (byte == '\n') return "\\n";
  if (byte == '\t') return "\\t";
  if (byte == '\r') return "\\r";
  char buf[8];
  std::snprintf(buf, sizeof buf, "\\x%02X", static_cast<unsigned>(byte));
  return buf;
}

std::string shown(std::string_view text) {
  std::string out;
  size_t characters = 0;
  for (size_t k = 0; k < text.size(); ++characters) {
    if (characters == kShownLength) return out + "...";
    const auto byte = static_cast<unsigned char>(text[k]);
    if (byte >= 0x20 && byte < 0x7F) {
      out += text[k++];
    } else if (const size_t n = printable_utf8_sequence(text, k); n > 0) {
      out.append(text, k, n);
      k += n;
    } else {
      out += escaped(byte);
      ++k;
    }
  }
  return out;
}

std::string format_number(double value) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

std::string compact_yaml(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

// The 1-based line of the "---" that opens the document whose content yaml-cpp places on
// 0-based line `mark` (an empty document's mark is the line after its marker).
static int document_start_line(const std::string& text, int mark) {
  std::vector<size_t> starts{0};
  for (size_t k = 0; k < text.size(); ++k)
    if (text[k] == '\n' && k + 1 < text.size()) starts.push_back(k + 1);
  const auto marker = [&](int line, std::string_view word) {
    const std::string_view rest = std::string_view(text).substr(starts[static_cast<size_t>(line)]);
    return rest.starts_with(word) && (rest.size() == 3 || std::isspace(static_cast<unsigned char>(rest[3])));
  };
  for (int line = std::min(mark, static_cast<int>(starts.size()) - 1); line >= 0; --line) {
    if (marker(line, "---")) return line + 1;
    if (marker(line, "...")) break;  // a bare document after an end marker
  }
  return mark + 1;
}

namespace {

// Where each document of a stream starts, and its first node, from the parser's events.
class DocumentMarks final : public YAML::EventHandler {
 public:
  YAML::Mark start, first_node;

  void OnDocumentStart(const YAML::Mark& mark) override {
    start = mark;
    nodes_ = 0;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(mark); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { node(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string&) override {
    node(mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    node(mark);
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    node(mark);
  }
  void OnMapEnd() override {}

 private:
  void node(const YAML::Mark& mark) {
    if (nodes_++ == 0) first_node = mark;
  }
  int nodes_ = 0;
};

}  // namespace

// The byte at `pos`, as a message shows it.
static std::string shown_byte(const std::string& text, int pos) {
  const auto c = static_cast<unsigned char>(pos >= 0 && size_t(pos) < text.size() ? text[size_t(pos)] : 0);
  if (c >= 0x20 && c < 0x7f) return "'" + std::string(1, char(c)) + "'";
  char hex[8];
  std::snprintf(hex, sizeof hex, "0x%02x", c);
  return std::string("byte ") + hex;
}

// The 1-based line of byte `at`.
static int line_at(std::string_view text, size_t at) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

// The output stores a configuration's text and the strings in it (names, labels) as HDF5
// strings, which end at a NUL: a file with one would fail only when its results are written,
// after every run. Refused here, where the user can still be told the line and the key.
static void refuse_nul_bytes(const std::string& text, const std::string& file) {
  const size_t at = text.find('\0');
  if (at == std::string::npos) return;
  throw ConfigError(file, line_at(text, at), "syntax", "a NUL byte here (a YAML file is text)");
}

// yaml-cpp reads bytes that are not UTF-8 as they are, but the output's strings are UTF-8 (h5py
// decodes them so), and its emitter wrote such a byte as U+FFFD: a name in a file saved as
// Latin-1, say, would differ in the canonical scene a run stores and each rank reads back.
static void refuse_invalid_utf8(const std::string& text, const std::string& file) {
  for (size_t at = 0; at < text.size();) {
    const size_t n = utf8_character(text, at);
    if (n == 0) {
      // The column in characters, as an editor shows it: the line before `at` is valid UTF-8,
      // so its characters are the bytes that do not continue one.
      const size_t newline = at == 0 ? std::string::npos : text.rfind('\n', at - 1);
      const auto from = text.begin() + static_cast<long>(newline == std::string::npos ? 0 : newline + 1);
      const auto column = 1 + std::count_if(from, text.begin() + static_cast<long>(at),
                                            [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; });
      throw ConfigError(file, line_at(text, at), "syntax",
                        shown_byte(text, static_cast<int>(at)) + " at column " + std::to_string(column) +
                            " is not UTF-8 (a YAML file is UTF-8 text; was it saved in another encoding?)");
    }
    at += n;
  }
}

// Aliases (*name) share the node they name, so a few lines of nested aliases make a tree of
// 10^8 nodes and more (each level of `a2: [*a1, *a1, ...]` multiplies it): every walk over it,
// this one first, would take hours. A configuration, sweeps and seed lists included, holds far
// fewer values than this; counting them bounds every later walk too.
constexpr int64_t kMaxYamlNodes = 2'000'000;

static void refuse_nul_scalars(const YAML::Node& node, const std::string& path, const std::string& file,
                               int64_t& nodes) {
  const auto refuse = [&](const YAML::Node& at, const std::string& key) {
    throw ConfigError(file, at.Mark().line + 1, key.empty() ? "syntax" : key,
                      "contains a NUL character (\\0), which the output's strings cannot hold");
  };
  if (++nodes > kMaxYamlNodes)
    throw ConfigError(file, node.Mark().line + 1, path.empty() ? "syntax" : path,
                      "the file expands to more than " + std::to_string(kMaxYamlNodes) +
                          " values here (through aliases, *name, that repeat what they name)");
  if (node.IsScalar()) {
    if (node.Scalar().find('\0') != std::string::npos) refuse(node, path);
  } else if (node.IsSequence()) {
    for (size_t k = 0; k < node.size(); ++k)
      refuse_nul_scalars(node[k], path + "[" + std::to_string(k) + "]", file, nodes);
  } else if (node.IsMap()) {
    for (const auto& entry : node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
      const std::string child = path.empty() ? key : path + "." + key;
      if (key.find('\0') != std::string::npos) refuse(entry.first, path);
      refuse_nul_scalars(entry.second, child, file, nodes);
    }
  }
}

YAML::Node load_yaml(const std::string& text, const std::string& file) {
  refuse_nul_bytes(text, file);
  refuse_invalid_utf8(text, file);
  // The documents are walked here, not with YAML::LoadAll: yaml-cpp 0.7 (Debian 12) cannot get
  // past a token that no rule takes, such as a ',' outside any [list] or {map}. It then reads an
  // empty document at that place again and again, and LoadAll keeps them all until memory runs
  // out (yaml-cpp issue #1040, fixed upstream after 0.7). A document that starts where the one
  // before it started is that token. Two documents are all a refusal needs, three the check.
  std::vector<YAML::Mark> starts, first_nodes;
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentMarks marks;
    while (starts.size() < 3 && parser.HandleNextDocument(marks)) {
      if (!starts.empty() && marks.start.pos == starts.back().pos)
        throw ConfigError(file, marks.start.line + 1, "syntax",
                          "unexpected " + shown_byte(text, marks.start.pos) + " here");
      starts.push_back(marks.start);
      first_nodes.push_back(marks.first_node);
    }
    if (starts.size() > 1)
      throw ConfigError(file, document_start_line(text, first_nodes[1].line), "syntax",
                        "a second YAML document starts here; a file holds one");
    // The first document is parsed again to build it: yaml-cpp builds Nodes from parser events
    // only in its private NodeBuilder. Files are read before simulating, never during it.
    if (starts.empty()) return YAML::Node();
    YAML::Node root = YAML::Load(text);
    int64_t nodes = 0;
    refuse_nul_scalars(root, "", file, nodes);
    return root;
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp says only "bad file" here.
    throw ConfigError(file, e.mark.line + 1, "syntax",
                      "nested " + std::to_string(e.depth()) + " levels deep here, which is yaml-cpp's limit; no configuration nests so deep");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, e.mark.line + 1, "syntax", e.msg);
  }
}

std::string read_text_file(const std::string& path, std::string_view kind,
                           const std::string& error_file, int error_line,
                           const std::string& error_key) {
  const auto cannot = [&](int err) {
    return ConfigError(error_file, error_line, error_key,
                       "cannot open " + std::string(kind) + " file '" + path +
                           "': " + std::strerror(err));
  };
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"),
                                                          &std::fclose);
  if (!f) throw cannot(errno);
  std::string text;
  char buf[1 << 14];
  size_t n;
  // A configuration is a few kB; a device such as /dev/zero, or a data file given by mistake,
  // would otherwise be read until memory runs out (then: "std::bad_alloc", naming no file).
  constexpr size_t kMaxBytes = size_t{16} << 20;
  while ((n = std::fread(buf, 1, sizeof buf, f.get())) > 0) {
    text.append(buf, n);
    if (text.size() > kMaxBytes)
      throw ConfigError(error_file, error_line, error_key,
                        "cannot read " + std::string(kind) + " file '" + path +
                            "': longer than 16 MB, which no configuration is (is it the right file?)");
  }
  // fopen accepts a directory; the read then fails with EISDIR.
  if (std::ferror(f.get())) throw cannot(errno);
  return text;
}

// ---- Reader ----

// A path is at or below `prefix` if it equals it or continues with a child or an element.
static bool under(const std::string& path, const std::string& prefix) {
  if (path.size() < prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
  return path.size() == prefix.size() || path[prefix.size()] == '.' || path[prefix.size()] == '[';
}

const Substitution* Reader::substitution(const std::string& path) const {
  const Substitution* best = nullptr;
  for (const auto& s : sources_.substitutions)
    if (under(path, s.path) && (!best || s.path.size() >= best->path.size())) best = &s;
  return best;
}

static int mark_line(const YAML::Node& node) {
  return node.IsDefined() && node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
}

// The last byte of `line` that is neither blank nor in a comment, or npos. A comment starts at
// a '#' at the line's start or after a blank or a flow indicator (yaml-cpp takes `,#` as one),
// outside quotes; a quote opens a quoted scalar only where a scalar can start, so the
// apostrophe of a plain `it's` opens none.
static size_t last_significant(std::string_view line) {
  size_t end = line.size();
  char quote = 0;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    const bool after_separator = i == 0 || std::string_view(" \t,[]{}:-?").find(line[i - 1]) != std::string_view::npos;
    if (quote) {
      if (quote == '"' && c == '\\') ++i;  // an escape: \" does not close the quotes
      else if (c == quote) quote = 0;
    } else if ((c == '\'' || c == '"') && after_separator) {
      quote = c;
    } else if (c == '#' && (i == 0 || std::string_view(" \t,[]{}").find(line[i - 1]) != std::string_view::npos)) {
      end = i;
      break;
    }
  }
  return line.substr(0, end).find_last_not_of(" \t\r");
}

static bool is_explicit_null(std::string_view word) {
  return word == "~" || word == "null" || word == "Null" || word == "NULL";
}

// The 1-based line of `node` in `text`, 0 if it has no position. yaml-cpp places an empty value
// (a `-` or a `key:` with nothing after it) at the token that follows it, which may be lines
// further on, or at the end of the text; such a value is on the line of the last thing written
// before that token, comments aside. An explicit null (~, null, or a lone &anchor or !tag) is
// placed at itself, and an empty flow entry (`[1,` then `, 3]` on the next line) at the `,` or
// bracket that ends it.
static int value_line(const YAML::Node& node, std::string_view text) {
  const int marked = mark_line(node);
  if (marked == 0 || !node.IsNull() || text.empty() || node.Mark().pos < 0) return marked;
  // Marks count bytes from after a byte-order mark.
  const size_t bom = text.starts_with("\xEF\xBB\xBF") ? 3 : 0;
  const size_t at = std::min(text.size(), static_cast<size_t>(node.Mark().pos) + bom);
  const size_t line_start = at == 0 ? 0 : text.rfind('\n', at - 1) + 1;  // npos + 1 == 0
  if (at < text.size()) {
    const std::string_view rest = text.substr(at, text.find('\n', at) - at);
    constexpr std::string_view kWordEnd = " \t\r,[]{}#";
    const size_t word_end = std::min(rest.size(), rest.find_first_of(kWordEnd));
    const std::string_view word = rest.substr(0, word_end);
    // yaml-cpp marks the missing value of a `? key` at the `?` itself.
    if (is_explicit_null(word) || word == "?") return marked;
    if (word.starts_with('&') || word.starts_with('!')) {
      const size_t next = std::min(rest.size(), rest.find_first_not_of(" \t\r", word_end));
      const std::string_view after = rest.substr(next);
      if (after.empty() || std::string_view("#,]}").find(after.front()) != std::string_view::npos ||
          is_explicit_null(after.substr(0, after.find_first_of(kWordEnd))))
        return marked;
    }
  }
  // The last thing written before the mark: on its own line, then on the lines above.
  size_t from = line_start;
  std::string_view segment = text.substr(line_start, at - line_start);
  for (;;) {
    if (const size_t last = last_significant(segment); last != std::string_view::npos) {
      const char before = segment[last];
      const bool flow_entry = at < text.size() && std::string_view(",]}").find(text[at]) != std::string_view::npos;
      if (flow_entry && (before == ',' || before == '[' || before == '{')) return marked;
      return line_at(text, from + last);
    }
    if (from == 0) return marked;
    const size_t end = from - 1;  // the newline before this line
    from = end == 0 ? 0 : text.rfind('\n', end - 1) + 1;
    segment = text.substr(from, end - from);
  }
}

const Substitution* Reader::origin(const Item& at) const {
  const Substitution* s = substitution(at.path);
  if (s && s->path == at.path) return s;
  // A node with no position that no substitution put there was created on the way down to a
  // deeper one (set measure.top.dt.value made the mapping measure.top.dt): the first
  // substitution below it made it, and its file and line are where the mistake is.
  if (mark_line(at.key) == 0 && mark_line(at.value) == 0)
    for (const auto& below : sources_.substitutions)
      if (below.path.size() > at.path.size() && under(below.path, at.path)) return &below;
  return s;
}

const std::string& Reader::file(const Item& at) const {
  const Substitution* s = origin(at);
  return s ? s->file : sources_.file;
}

int Reader::line(const Item& at) const {
  // The key's line is where a reader looks (a block mapping's own mark is its first child);
  // but the key of a substituted value may belong to the base document, so there only the
  // value's position counts, or the substitution's when the value was computed.
  const Substitution* s = origin(at);
  if (s && s->path == at.path) {
    const int line = value_line(at.value, s->text);
    return line > 0 ? line : s->line;
  }
  if (const int line = mark_line(at.key); line > 0) return line;
  if (const int line = value_line(at.value, s ? s->text : sources_.text); line > 0) return line;
  // A mapping created on the way down to a substitution: what went wrong there is the key
  // that goes too deep.
  return s ? s->key_line : 0;
}

int Reader::key_line(const Item& at) const {
  // A substituted value's key is the one the ensemble names, on its own line (a sweep's `key:`),
  // wherever the value is; every other key is written where line() finds it.
  const Substitution* s = origin(at);
  return s && s->path == at.path ? s->key_line : line(at);
}

void Reader::fail(const Item& at, const std::string& reason) const { fail(at, line(at), reason); }

void Reader::fail(const Item& at, int line, const std::string& reason) const {
  throw ConfigError(file(at), line, at.path.empty() ? sources_.root_label : shown(at.path),
                    reason + sources_.context);
}

void Reader::require(const Item& at, bool ok, std::string_view requirement) const {
  if (!ok) fail(at, std::string(requirement) + ", got " + shown(at.value.Scalar()));
}

// Edit distance, for "did you mean": keys are short, so the quadratic table is fine.
static size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// A key without its underscores, in lower case: the schema spells mu_w but beta0w, and a key
// that differs from an allowed one only so (muw, Mu_W) is that key, before any closer edit
// (muw is one edit from mu too, the particles' friction, not the walls').
static std::string folded(std::string_view key) {
  std::string out;
  for (const char c : key)
    if (c != '_') out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

static std::string unknown_key_reason(std::string_view key,
                                      std::span<const std::string_view> allowed) {
  std::string_view best;
  size_t best_distance = 3;  // a closer match than this is a likely typo
  for (const auto candidate : allowed) {
    const size_t d = folded(key) == folded(candidate) ? 0 : edit_distance(key, candidate);
    if (d < best_distance) best_distance = d, best = candidate;
  }
  if (!best.empty()) return "unknown key, did you mean '" + std::string(best) + "'?";
  std::string list;
  for (const auto candidate : allowed) list += (list.empty() ? "" : ", ") + std::string(candidate);
  return "unknown key; allowed keys: " + list;
}

std::vector<Item> Reader::entries(const Item& map, std::span<const std::string_view> allowed) const {
  return checked_entries(map, &allowed);
}

std::vector<Item> Reader::any_entries(const Item& map) const { return checked_entries(map, nullptr); }

std::vector<Item> Reader::checked_entries(const Item& map,
                                          const std::span<const std::string_view>* allowed) const {
  if (!map.value.IsDefined() || map.value.IsNull()) return {};
  if (!map.value.IsMap()) fail(map, "must be a mapping, got " + describe(map.value));
  std::vector<Item> out;
  for (auto it = map.value.begin(); it != map.value.end(); ++it) {
    if (!it->first.IsScalar())
      fail({map.path, it->first, it->first}, "keys must be plain names, got " + describe(it->first));
    const std::string& name = it->first.Scalar();
    Item item{child_path(map.path, name), it->first, it->second};
    if (allowed && std::find(allowed->begin(), allowed->end(), name) == allowed->end())
      fail(item, key_line(item), unknown_key_reason(name, *allowed));
    for (const auto& earlier : out)
      if (earlier.key.Scalar() == name)
        fail(item, "duplicate key (first given on line " + std::to_string(line(earlier)) + ")");
    out.push_back(std::move(item));
  }
  return out;
}

std::vector<Item> Reader::elements(const Item& list) const {
  if (!list.value.IsSequence()) fail(list, "must be a list, got " + describe(list.value));
  std::vector<Item> out;
  out.reserve(list.value.size());
  for (size_t k = 0; k < list.value.size(); ++k)
    out.push_back({element_path(list.path, k), YAML::Node(), list.value[k]});
  return out;
}

static std::string_view requirement(Range range) {
  switch (range) {
    case Range::kAny: break;
    case Range::kPositive: return "must be > 0";
    case Range::kNonNegative: return "must be >= 0";
    case Range::kUnit: return "must be in [0, 1]";
    case Range::kSigned: return "must be in [-1, 1]";
    case Range::kFraction: return "must be in (0, 1]";
  }
  return "";
}

static bool in_range(double v, Range range) {
  switch (range) {
    case Range::kAny: break;
    case Range::kPositive: return v > 0.0;
    case Range::kNonNegative: return v >= 0.0;
    case Range::kUnit: return v >= 0.0 && v <= 1.0;
    case Range::kSigned: return v >= -1.0 && v <= 1.0;
    case Range::kFraction: return v > 0.0 && v <= 1.0;
  }
  return true;
}

// yaml-cpp reads each number through a std::stringstream, which cost a quarter of a scene's
// validation, and every run of an ensemble is validated. Text of digits, signs, points and
// exponents that std::from_chars reads whole is read by it: both round correctly, so the double
// is the same. All else (+1, .inf, 1e400, 0x10, spaces) is left to yaml-cpp, as before.
static bool decode_double(const YAML::Node& node, double& v) {
  const std::string& text = node.Scalar();
  if (!text.empty() && text.find_first_not_of("0123456789.eE-") == std::string::npos) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (error == std::errc() && end == text.data() + text.size()) return true;
  }
  return YAML::convert<double>::decode(node, v);
}

double Reader::number(const Item& at, Range range) const {
  double v = 0.0;
  if (!at.value.IsScalar() || !decode_double(at.value, v))
    fail(at, "must be a number, got " + describe(at.value));
  // yaml-cpp reads .inf and .nan; no physical quantity here may be either.
  if (!std::isfinite(v)) fail(at, "must be a finite number, got " + describe(at.value));
  require(at, in_range(v, range), requirement(range));
  return v;
}

int64_t Reader::integer(const Item& at) const {
  long long v = 0;
  if (!at.value.IsScalar() || !YAML::convert<long long>::decode(at.value, v))
    fail(at, "must be an integer, got " + describe(at.value));
  return v;
}

uint64_t Reader::unsigned_integer(const Item& at) const {
  unsigned long long v = 0;
  if (!at.value.IsScalar() || !YAML::convert<unsigned long long>::decode(at.value, v))
    fail(at, "must be a non-negative integer, got " + describe(at.value));
  return v;
}

bool Reader::boolean(const Item& at) const {
  bool v = false;
  if (!at.value.IsScalar() || !YAML::convert<bool>::decode(at.value, v))
    fail(at, "must be true or false, got " + describe(at.value));
  return v;
}

std::string Reader::string(const Item& at) const {
  if (!at.value.IsScalar()) fail(at, "must be a string, got " + describe(at.value));
  return at.value.Scalar();
}

// ---- Fields ----

const Item* Fields::get(std::string_view key) const {
  for (const auto& item : items_)
    if (item.key.Scalar() == key) return &item;
  return nullptr;
}

const Item* Fields::one_of(std::span<const std::string> keys) const {
  const Item* found = nullptr;
  for (const auto& item : items_) {  // document order, so the later spelling is reported
    if (std::find(keys.begin(), keys.end(), item.key.Scalar()) == keys.end()) continue;
    if (found) {
      std::string list;
      for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
      reader_->fail(item, "give only one of " + list);
    }
    found = &item;
  }
  return found;
}

double Fields::number(std::string_view key, double fallback, Range range) const {
  const Item* item = get(key);
  return item ? reader_->number(*item, range) : fallback;
}

bool Fields::boolean(std::string_view key, bool fallback) const {
  const Item* item = get(key);
  return item ? reader_->boolean(*item) : fallback;
}

}  // namespace fallens::detail
