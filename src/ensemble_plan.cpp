#include "fallens/ensemble_plan.hpp"

#include <algorithm>
#include <cctype>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "fallens/config_error.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/scene_yaml.hpp"
#include "fallens/stable_hash.hpp"
#include "yaml_reader.hpp"

namespace fallens {

namespace {

using detail::Fields;
using detail::Item;
using detail::Range;
using detail::Reader;
using detail::Substitution;

constexpr std::string_view kEnsembleKeys[] = {"name",  "scene",        "scene_file", "set",
                                              "seeds", "aspect_ratio", "sweep",      "combine",
                                              "target_standard_error", "output"};
constexpr std::string_view kSeedKeys[] = {"count", "base"};
constexpr std::string_view kAspectKeys[] = {"values", "at"};
constexpr std::string_view kSweepKeys[] = {"key", "values", "labels"};
constexpr std::string_view kTargetKeys[] = {"quantity", "value"};

// Beyond this an ensemble is a typo (a product over long lists), and expanding it would take
// minutes before anything runs: 10^5 seeds of the paper's scene expand in 12.3 s and 317 MB here
// (session 20), so the bound costs about 2 minutes and 3 GB, on rank 0 alone (the other ranks
// are handed each run's scene and hold no plan).
constexpr int64_t kMaxRuns = 1'000'000;

// One key set to a value from the ensemble file. The node itself is found again in each fresh
// load of the file (`locate`), so that no run shares a node with another.
struct Setting {
  std::string key;
  int line = 0;      // where the value is
  int key_line = 0;  // where the key is: a sweep's `key:`, apart from its values
  std::vector<std::string> locate;  // keys and indices from the ensemble root to the value
};

enum class AspectAt { kFixedWidth, kFixedCount };

struct Dimension {
  std::string key;                  // the scene key, or "aspect_ratio"
  Item key_item, values_item;       // where errors about the dimension point (key: sweeps only)
  std::vector<std::string> texts;   // per value: its label, or the value as one line of YAML
  std::vector<Item> text_items;     // per value: where its text is written
  bool labelled = false;            // the texts are labels
  std::vector<Setting> values;      // sweep values
  std::vector<double> aspect;       // aspect_ratio values
  std::vector<int> aspect_lines;
  AspectAt at = AspectAt::kFixedWidth;
};

struct Expansion {
  std::string source;       // the ensemble file
  std::string text;         // the ensemble text, loaded afresh per run
  bool inline_scene = true;
  std::string base_file;    // where the base scene's own nodes come from
  std::string base_text;    // the scene file's text (scene_file)
  std::vector<Setting> set;
  std::vector<Dimension> dims;
  std::vector<uint64_t> seeds;  // empty: the base scene's own seed
  int seeds_line = 0;
};

// What tells an ensemble from a scene file (const access: a lookup never inserts the key).
bool names_a_base_scene(const YAML::Node& doc) {
  return doc.IsMap() && (doc["scene"].IsDefined() || doc["scene_file"].IsDefined());
}

YAML::Node locate(const YAML::Node& root, const std::vector<std::string>& steps) {
  YAML::Node node;
  node.reset(root);
  for (const auto& step : steps) {
    const YAML::Node& current = node;  // const access never inserts a missing key
    YAML::Node next = current.IsSequence() ? current[std::stoul(step)] : current[step];
    node.reset(next);
  }
  return node;
}

// A dotted scene key: names of letters, digits and '_' joined by '.'.
bool valid_key(const std::string& key) {
  if (key.empty() || key.front() == '.' || key.back() == '.') return false;
  for (size_t k = 0; k < key.size(); ++k) {
    const char c = key[k];
    const bool name = std::isalnum(static_cast<unsigned char>(c)) || c == '_';
    if (!name && !(c == '.' && key[k + 1] != '.')) return false;
  }
  return true;
}

std::string checked_key(const Reader& r, const Item& at, const std::string& key) {
  if (!valid_key(key))
    r.fail(at, "must be a dotted scene key such as contacts.mu_w, got '" + detail::shown(key) + "'");
  if (key == "protocol.seed") r.fail(at, "the seed is set by 'seeds'; vary it there");
  return key;
}

// A whole protocol mapping may not carry a seed either: 'seeds' would silently replace it, and
// without 'seeds' the seed would vary outside the one place that names it.
void refuse_seed_inside(const Reader& r, const std::string& key, const Item& value) {
  if (key == "protocol" && value.value.IsMap() && value.value["seed"])
    r.fail(value, "sets protocol.seed: the seed is set by 'seeds'; vary it there");
}

// Whether setting `outer` replaces what was set at `key` (the same key, or one inside it).
bool covers(const std::string& outer, const std::string& key) {
  return key == outer || (key.starts_with(outer) && key[outer.size()] == '.');
}

// Whether setting `later` wipes out what was set at `earlier`: it covers it, or it is another
// spelling of the same quantity, which setting drops (width_d after width).
bool replaces(const std::string& later, const std::string& earlier) {
  return covers(later, earlier) || detail::same_quantity(later, earlier);
}

// Keys the aspect ratio derives, and the keys that would fight over them.
bool conflicts_with_aspect(const std::string& key, AspectAt at) {
  if (at == AspectAt::kFixedWidth)
    return key == "particles" || key == "particles.count" || key == "particles.layers";
  return key == "width" || key == "width_d";
}

// The entries of `set` apply in the order written, but a mapping's order is no meaning a reader
// sees: so no entry may wipe out another (contacts after contacts.eps, width after width_d),
// nor lie inside one (contacts.eps after contacts), which would refine it by that order alone.
void require_apart_from_set(const Reader& r, const Item& entry, const std::string& key,
                            const std::vector<Setting>& earlier) {
  for (const auto& other : earlier) {
    const std::string where = "'" + other.key + "', set on line " + std::to_string(other.line);
    if (detail::same_quantity(key, other.key))
      r.fail(entry, "sets the same quantity as " + where + "; give only one of them");
    if (covers(key, other.key)) r.fail(entry, "would replace " + where + "; set each value once");
    if (covers(other.key, key)) r.fail(entry, "lies inside " + where + "; set each value once");
  }
}

std::vector<uint64_t> read_seeds(const Reader& r, const Item& item) {
  std::vector<uint64_t> seeds;
  if (item.value.IsSequence()) {
    std::unordered_set<uint64_t> seen;
    for (const auto& e : r.elements(item)) {
      const uint64_t seed = r.unsigned_integer(e);
      if (!seen.insert(seed).second) r.fail(e, "duplicate seed " + std::to_string(seed));
      seeds.push_back(seed);
    }
    if (seeds.empty()) r.fail(item, "must list at least one seed");
    return seeds;
  }
  if (!item.value.IsMap())
    r.fail(item, "must be {count: N, base: B} or a list of seeds, got " +
                     detail::describe(item.value));
  const Fields f(r, item, kSeedKeys);
  const Item* count_item = f.get("count");
  if (!count_item) r.fail(item, "missing key 'count'");
  const int64_t count = r.integer(*count_item);
  r.require(*count_item, count >= 1 && count <= kMaxRuns,
            "must be in [1, " + std::to_string(kMaxRuns) + "]");
  const Item* base_item = f.get("base");
  const uint64_t base = base_item ? r.unsigned_integer(*base_item) : 1;
  // Past 2^64-1 the seeds would wrap around to 0, 1, ...; only a given base can get there.
  const uint64_t highest_base = std::numeric_limits<uint64_t>::max() - static_cast<uint64_t>(count - 1);
  if (base_item)
    r.require(*base_item, base <= highest_base,
              "must be <= " + std::to_string(highest_base) + " for " + std::to_string(count) +
                  " seeds (the last, base + count - 1, must not pass 2^64-1)");
  for (int64_t k = 0; k < count; ++k) seeds.push_back(base + static_cast<uint64_t>(k));
  return seeds;
}

// The output stores the points' labels one per line and reads them back on --resume, so a
// label (or a value shown as one) must be one line.
void require_one_line(const Reader& r, const Item& at, const std::string& text) {
  if (text.find_first_of("\n\r") != std::string::npos)
    r.fail(at, "must be one line (the output lists the points' labels one per line), got '" +
                   detail::shown(text) + "'");
}

Dimension read_aspect(const Reader& r, const Item& item) {
  const Fields f(r, item, kAspectKeys);
  Dimension dim;
  dim.key = "aspect_ratio";
  const Item* values = f.get("values");
  if (!values) r.fail(item, "missing key 'values'");
  dim.values_item = *values;
  for (const auto& e : r.elements(*values)) {
    // Bounds that keep the derived pile sane: below 0.01 the width search at fixed count runs
    // long for a pile of a single row; above 1000 the layers at fixed width exhaust memory.
    const double value = r.number(e);
    r.require(e, value >= 0.01 && value <= 1000.0, "must be in [0.01, 1000]");
    dim.aspect.push_back(value);
    dim.aspect_lines.push_back(r.line(e));
    dim.texts.push_back(e.value.Scalar());
    dim.text_items.push_back(e);
  }
  if (dim.aspect.empty()) r.fail(*values, "must list at least one value");
  if (const Item* at = f.get("at")) {
    const std::string name = r.string(*at);
    if (name == "fixed_count") dim.at = AspectAt::kFixedCount;
    else if (name != "fixed_width")
      r.fail(*at, "must be fixed_width or fixed_count, got '" + detail::shown(name) + "'");
  }
  return dim;
}

Dimension read_sweep_entry(const Reader& r, const Item& entry, size_t index) {
  const Fields f(r, entry, kSweepKeys);
  Dimension dim;
  const Item* key = f.get("key");
  if (!key) r.fail(entry, "missing key 'key'");
  dim.key = checked_key(r, *key, r.string(*key));
  const Item* values = f.get("values");
  if (!values) r.fail(entry, "missing key 'values'");
  dim.key_item = *key;
  dim.values_item = *values;
  const auto elements = r.elements(*values);
  if (elements.empty()) r.fail(*values, "must list at least one value");
  for (size_t k = 0; k < elements.size(); ++k) {
    refuse_seed_inside(r, dim.key, elements[k]);
    dim.values.push_back({dim.key, r.line(elements[k]), r.line(*key),
                          {"sweep", std::to_string(index), "values", std::to_string(k)}});
    dim.texts.push_back(detail::compact_yaml(elements[k].value));
    dim.text_items.push_back(elements[k]);
  }
  if (const Item* labels = f.get("labels")) {
    const auto names = r.elements(*labels);
    if (names.size() != elements.size())
      r.fail(*labels, "needs one label per value (" + std::to_string(elements.size()) + "), got " +
                          std::to_string(names.size()));
    for (size_t k = 0; k < names.size(); ++k) dim.texts[k] = r.string(names[k]);
    dim.text_items = names;
    dim.labelled = true;
  }
  for (size_t k = 0; k < dim.texts.size(); ++k) require_one_line(r, dim.text_items[k], dim.texts[k]);
  return dim;
}

// The dimension indices of point `point`: zip takes the same index everywhere; product counts
// in mixed radix with the last dimension fastest.
std::vector<size_t> point_indices(const std::vector<Dimension>& dims, int64_t point, bool zip) {
  std::vector<size_t> at(dims.size());
  auto rest = static_cast<size_t>(point);
  for (size_t k = dims.size(); k-- > 0;) {
    const size_t n = dims[k].texts.size();
    at[k] = zip ? static_cast<size_t>(point) : rest % n;
    rest = zip ? rest : rest / n;
  }
  return at;
}

// "key=text, " per dimension: what names the point in the plan, the run labels and the output;
// and the same as messages show it, long texts cut short. Every user of one wants the other.
struct PointLabel {
  std::string text, shown;
};

PointLabel point_label(const std::vector<Dimension>& dims, const std::vector<size_t>& at) {
  PointLabel label;
  for (size_t k = 0; k < dims.size(); ++k) {
    const std::string& text = dims[k].texts[at[k]];
    label.text += dims[k].key + "=" + text + ", ";
    label.shown += dims[k].key + "=" + detail::shown(text) + ", ";
  }
  return label;
}

// Points are known by their labels: in the plan, the runs' labels, the summary and the output's
// point labels. Two points of one label (a label or a value given twice in a product) could
// not be told apart there; the first text that makes a point repeat an earlier one is named.
void require_distinct_points(const Reader& r, const std::vector<Dimension>& dims, int64_t points,
                             bool zip) {
  std::unordered_map<std::string, int64_t> seen;
  for (int64_t point = 0; point < points; ++point) {
    const auto at = point_indices(dims, point, zip);
    const PointLabel label = point_label(dims, at);
    const auto [first, fresh] = seen.emplace(label.text, point);
    if (fresh) continue;
    const auto earlier = point_indices(dims, first->second, zip);
    size_t k = 0;
    while (at[k] == earlier[k]) ++k;  // two points differ in some index
    r.fail(dims[k].text_items[at[k]],
           "repeats '" + detail::shown(dims[k].texts[at[k]]) + "', so points " +
               std::to_string(first->second) + " and " + std::to_string(point) + " would both be '" +
               label.shown.substr(0, label.shown.size() - 2) + "'; give each point its own " +
               (dims[k].labelled ? "label" : "value"));
  }
}

// The width n s d whose aspect ratio is closest to `target` for the scene's particle count.
double width_for_aspect(Scene scene, double target) {
  const double step = scene.protocol.lattice_spacing * scene.particles.diameter;
  // Beyond n = count + 1/target every pile is one row with S0 < target: the search ends there.
  const auto last = scene.particles.count + static_cast<int64_t>(std::ceil(1.0 / target)) + 1;
  // The container must be wider than a particle: with s = d one site per row is not enough.
  const int64_t first = step > scene.particles.diameter ? 1 : 2;
  double best_width = static_cast<double>(first) * step, best_error = INFINITY;
  for (int64_t n = first; n <= last; ++n) {
    scene.width = static_cast<double>(n) * step;
    const double error = std::abs(initial_aspect_ratio(scene) - target);
    if (error < best_error) best_error = error, best_width = scene.width;
  }
  return best_width;
}

// Points whose scenes are the same (their first runs compared, which share the first seed; the
// name aside): the value that tells them apart changes nothing, and the ensemble would average
// one scene under two labels. Found by review: a sweep of contacts.mu_w over a scene that sets
// walls.mu_w ran three identical points; so do 0.5 and 0.50, or two aspect ratios that round to
// the same lattice. Scenes are compared by the hash of their text, and the texts on a match.
void require_distinct_scenes(const Reader& r, const std::vector<Dimension>& dims, const EnsemblePlan& plan,
                             bool zip) {
  const auto unnamed = [&](int64_t point) {  // the canonical text without its "name:" line
    std::string text = plan.runs[static_cast<size_t>(point * plan.seeds_per_point)].scene_yaml;
    if (const size_t at = text.find("\nname: "); at != std::string::npos) text.erase(at, text.find('\n', at + 1) - at);
    return text;
  };
  std::unordered_multimap<uint64_t, int64_t> seen;
  for (int64_t point = 0; point < plan.points; ++point) {
    const std::string text = unnamed(point);
    const uint64_t hash = stable_hash64(text);
    const auto [lo, hi] = seen.equal_range(hash);
    const auto same = std::find_if(lo, hi, [&](const auto& entry) { return unnamed(entry.second) == text; });
    if (same == hi) {
      seen.emplace(hash, point);
      continue;
    }
    const int64_t earlier_point = same->second;
    const auto at = point_indices(dims, point, zip), earlier = point_indices(dims, earlier_point, zip);
    const auto shown = [&](const std::vector<size_t>& indices) {
      const std::string label = point_label(dims, indices).shown;
      return label.substr(0, label.size() - 2);
    };
    const std::string why = " (another key of the scene overrides it, as walls.mu_w does contacts.mu_w; it is the same "
                            "number written otherwise; or an aspect ratio rounds to the same lattice)";
    const std::string both = "point " + std::to_string(point) + " (" + shown(at) + ") runs the same scene as point " +
                             std::to_string(earlier_point) + " (" + shown(earlier) + ")";
    // Zipped points differ in every list: no one value is to blame, the first list is where to look.
    if (zip) r.fail(dims[0].values_item, both + ": their values change nothing" + why);
    size_t k = 0;
    while (at[k] == earlier[k]) ++k;  // two points differ in some index
    r.fail(dims[k].text_items[at[k]], both + ": this value changes nothing" + why);
  }
}

class Expander {
 public:
  explicit Expander(const Expansion& e) : e_(e) {}

  // One point's scene document, every setting but the seed applied. Its seeds differ only in
  // protocol.seed, so each point's texts are parsed once, not once per run: parsing was most
  // of the time an ensemble of 10^4 seeds took to expand.
  struct PointDocument {
    YAML::Node ensemble, root;  // root: the scene, inside `ensemble` for an inline one
    std::vector<Substitution> substitutions;
  };

  // `seed` is the point's first run's (none: the base scene's), set before the aspect ratio is
  // derived, in the order the README gives; `context` (that run) goes into every error raised.
  PointDocument point(const std::vector<size_t>& at, std::optional<uint64_t> seed,
                      const std::string& context) const {
    PointDocument doc;
    doc.ensemble = YAML::Load(e_.text);  // both texts parsed once already
    doc.root = e_.inline_scene ? locate(doc.ensemble, {"scene"}) : YAML::Load(e_.base_text);
    detail::Sources sources{e_.base_file, "scene", {}, context, base_text()};
    const auto apply = [&](const Setting& s, const YAML::Node& value) {
      const Substitution where{s.key, e_.source, s.line, s.key_line, e_.text};
      detail::set_scene_value(doc.root, where, value);
      sources.substitutions.push_back(where);
    };
    for (const auto& s : e_.set) apply(s, locate(doc.ensemble, s.locate));
    const Dimension* aspect = nullptr;
    for (size_t k = 0; k < e_.dims.size(); ++k) {
      if (e_.dims[k].key == "aspect_ratio") aspect = &e_.dims[k];
      else apply(e_.dims[k].values[at[k]], locate(doc.ensemble, e_.dims[k].values[at[k]].locate));
    }
    if (seed) apply({"protocol.seed", e_.seeds_line, e_.seeds_line, {}}, YAML::Node(*seed));
    if (aspect) {
      const size_t j = at[0];  // aspect_ratio is always the first dimension
      const Scene geometry = detail::parse_scene_geometry(doc.root, sources);
      const double target = aspect->aspect[j];
      const int line = aspect->aspect_lines[j];  // the derived key is written nowhere else
      if (aspect->at == AspectAt::kFixedWidth) {
        const double layers = std::round(target * geometry.width / lattice_row_height(geometry));
        apply({"particles.layers", line, line, {}},
              YAML::Node(std::max<int64_t>(1, static_cast<int64_t>(layers))));
      } else {
        apply({"width", line, line, {}},
              YAML::Node(detail::format_number(width_for_aspect(geometry, target))));
        // The count as the base scene gives it, also when it gives layers: kept as layers, the
        // count would follow the new width, and neither N nor S0 be the ones asked for.
        apply({"particles.count", line, line, {}}, YAML::Node(geometry.particles.count));
      }
    }
    doc.substitutions = std::move(sources.substitutions);
    return doc;
  }

  // The validated scene of one run of the point: its seed set in place of the one before (the
  // seed's substitution is already among the point's). `context` goes into every error raised.
  Scene scene(PointDocument& doc, std::optional<uint64_t> seed, const std::string& context) const {
    if (seed)
      detail::set_scene_value(doc.root, {"protocol.seed", e_.source, e_.seeds_line, e_.seeds_line, e_.text},
                              YAML::Node(*seed));
    return detail::parse_scene_node(doc.root,
                                    {e_.base_file, "scene", doc.substitutions, context, base_text()});
  }

 private:
  // The text the base scene's nodes were parsed from.
  [[nodiscard]] std::string_view base_text() const { return e_.inline_scene ? e_.text : e_.base_text; }

  const Expansion& e_;
};

// The hash of FALLENS_VERSION "\n" yaml_text, then "\n---\n" scene_yaml for each run, taken piece
// by piece: the whole text of 10^4 runs would be 30 MB.
std::string fingerprint_of(const EnsemblePlan& plan) {
  uint64_t h = stable_hash64(plan.yaml_text, stable_hash64(FALLENS_VERSION "\n"));
  for (const PlannedRun& run : plan.runs) h = stable_hash64(run.scene_yaml, stable_hash64("\n---\n", h));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016" PRIx64, h);
  return std::string(hex) + ":" + std::to_string(plan.runs.size());
}

}  // namespace

EnsemblePlan parse_ensemble_text(const std::string& text, const std::string& source_name,
                                 const std::string& base_dir) {
  const YAML::Node doc = detail::load_yaml(text, source_name);
  const Reader r({source_name, "ensemble", {}, "", text});
  const Item root{"", YAML::Node(), doc};
  // Checked before the keys: a scene file given as an ensemble would otherwise be reported as
  // a list of unknown keys.
  if (!names_a_base_scene(doc))
    r.fail(root, "missing key 'scene' or 'scene_file': an ensemble names its base scene (is "
                 "this a scene file?)");
  const Fields f(r, root, kEnsembleKeys);
  EnsemblePlan plan;
  plan.source = source_name;
  plan.yaml_text = text;
  plan.name = detail::valid_utf8(std::filesystem::path(source_name).stem().string());  // any bytes
  const Item* name_item = f.get("name");
  if (name_item) {
    plan.name = r.string(*name_item);
    if (plan.name.empty()) r.fail(*name_item, "must not be empty");
  }

  Expansion e;
  e.source = source_name;
  e.text = text;
  const std::string base_keys[] = {"scene", "scene_file"};
  const Item* base = f.one_of(base_keys);
  if (base->key.Scalar() == "scene_file") {
    const std::filesystem::path path = r.string(*base);
    e.base_file = (path.is_absolute() ? path : std::filesystem::path(base_dir) / path)
                      .lexically_normal()
                      .string();
    e.base_text =
        detail::read_text_file(e.base_file, "scene", source_name, r.line(*base), base->path);
    (void)detail::load_yaml(e.base_text, e.base_file);  // syntax errors name the scene file
    e.inline_scene = false;
    plan.scene_file = e.base_file;
  } else {
    // A file name under `scene:` would otherwise surface only when a setting descends into it.
    if (base->value.IsDefined() && !base->value.IsNull() && !base->value.IsMap())
      r.fail(*base, "must be the scene itself, a mapping, got " + detail::describe(base->value) +
                        "; to name a scene file, write scene_file: instead");
    e.base_file = source_name;
  }

  if (const Item* seeds = f.get("seeds")) {
    e.seeds = read_seeds(r, *seeds);
    e.seeds_line = r.line(*seeds);
  }

  if (const Item* aspect = f.get("aspect_ratio")) e.dims.push_back(read_aspect(r, *aspect));
  if (const Item* sweep = f.get("sweep")) {
    const auto entries = r.elements(*sweep);
    for (size_t k = 0; k < entries.size(); ++k) {
      Dimension dim = read_sweep_entry(r, entries[k], k);
      for (const auto& other : e.dims) {
        if (other.key == dim.key) r.fail(dim.key_item, "'" + dim.key + "' is swept twice");
        if (other.key == "aspect_ratio" && conflicts_with_aspect(dim.key, other.at))
          r.fail(dim.key_item,
                 "'" + dim.key + "' is what aspect_ratio sets; sweep one or the other");
        // Sweeps apply in order, so a wider key after a narrower one would wipe it out, and
        // so would another spelling of the same quantity.
        if (other.key != "aspect_ratio" && detail::same_quantity(dim.key, other.key))
          r.fail(dim.key_item, "'" + dim.key + "' and the swept '" + other.key +
                                   "' are the same quantity; sweep one of them");
        if (other.key != "aspect_ratio" && covers(dim.key, other.key))
          r.fail(dim.key_item, "'" + dim.key + "' would replace the swept '" + other.key +
                                   "'; list the wider key first");
      }
      e.dims.push_back(std::move(dim));
    }
  }

  if (const Item* set = f.get("set")) {
    for (const auto& entry : r.any_entries(*set)) {
      const std::string key = checked_key(r, entry, entry.key.Scalar());
      refuse_seed_inside(r, key, entry);
      require_apart_from_set(r, entry, key, e.set);
      // `set` applies before the sweeps: a swept key at or around it would replace it.
      for (const auto& dim : e.dims)
        if ((dim.key != "aspect_ratio" && replaces(dim.key, key)) ||
            (dim.key == "aspect_ratio" && conflicts_with_aspect(key, dim.at)))
          r.fail(entry, "'" + key + "' is also set by the sweep of '" + dim.key + "'");
      e.set.push_back({key, r.line(entry), r.line(entry), {"set", key}});
    }
  }

  bool zip = false;
  if (const Item* combine = f.get("combine")) {
    const std::string how = r.string(*combine);
    zip = how == "zip";
    if (!zip && how != "product")
      r.fail(*combine, "must be product or zip, got '" + detail::shown(how) + "'");
  }
  plan.points = 1;
  for (size_t k = 0; k < e.dims.size(); ++k) {
    const auto n = static_cast<int64_t>(e.dims[k].texts.size());
    if (zip && k > 0 && n != plan.points)
      r.fail(e.dims[k].values_item, "zip needs equally long value lists: " + std::to_string(plan.points) + " in " +
                                        e.dims[0].values_item.path + ", " + std::to_string(n) + " here");
    if (!zip && plan.points > kMaxRuns / n)
      r.fail(root, "the sweep has more than " + std::to_string(kMaxRuns) + " points");
    plan.points = zip ? n : plan.points * n;
    plan.sweep_keys.push_back(e.dims[k].key);
  }
  require_distinct_points(r, e.dims, plan.points, zip);
  plan.seeds_per_point = e.seeds.empty() ? 1 : static_cast<int64_t>(e.seeds.size());
  if (plan.points * plan.seeds_per_point > kMaxRuns)
    r.fail(root, "expands to " + std::to_string(plan.points * plan.seeds_per_point) +
                     " runs, more than " + std::to_string(kMaxRuns));

  if (const Item* target = f.get("target_standard_error")) {
    const Fields t(r, *target, kTargetKeys);
    const Item* quantity = t.get("quantity");
    if (!quantity) r.fail(*target, "missing key 'quantity'");
    const Item* value = t.get("value");
    if (!value) r.fail(*target, "missing key 'value'");
    plan.target = StandardErrorTarget{r.string(*quantity), r.number(*value, Range::kPositive)};
    // The runner stops a point once the standard error of the mean of this headline quantity
    // reaches the value; only these two are headline numbers of every run.
    if (plan.target->quantity != "gamma" && plan.target->quantity != "K_mu_w")
      r.fail(*quantity, "must be gamma or K_mu_w, got '" + detail::shown(plan.target->quantity) + "'");
  }
  plan.output = plan.name + ".h5";
  if (const Item* output = f.get("output")) {
    plan.output = r.string(*output);
    if (plan.output.empty()) r.fail(*output, "must not be empty");
  } else if (name_item && plan.name.find('/') != std::string::npos) {
    // The default output is NAME.h5 in the working directory; a name must not make it a path.
    r.fail(*name_item, "must not contain '/' when it names the output (NAME.h5 in the working "
                       "directory); give output: for a file elsewhere");
  }

  const Expander expand(e);
  for (int64_t point = 0; point < plan.points; ++point) {
    const auto at = point_indices(e.dims, point, zip);
    std::vector<std::pair<std::string, std::string>> values;
    for (size_t k = 0; k < e.dims.size(); ++k) values.emplace_back(e.dims[k].key, e.dims[k].texts[at[k]]);
    const PointLabel label = point_label(e.dims, at);
    std::optional<Expander::PointDocument> doc;
    for (int64_t s = 0; s < plan.seeds_per_point; ++s) {
      PlannedRun run;
      run.index = point * plan.seeds_per_point + s;
      run.point = point;
      run.values = values;
      const std::optional<uint64_t> seed =
          e.seeds.empty() ? std::nullopt : std::optional(e.seeds[static_cast<size_t>(s)]);
      // The label needs the seed, which an unseeded ensemble only knows from the scene.
      const std::string context = " (run " + std::to_string(run.index) + ": " + label.shown +
                                  (seed ? "seed=" + std::to_string(*seed) : "base seed") + ")";
      if (!doc) doc = expand.point(at, seed, context);
      run.scene = expand.scene(*doc, seed, context);
      run.seed = run.scene.protocol.seed;
      run.label = label.text + "seed=" + std::to_string(run.seed);
      run.scene_yaml = scene_to_yaml(run.scene);
      run.expected_cost = static_cast<double>(run.scene.particles.count) *
                          (run.scene.protocol.t_relax + run.scene.protocol.t_end);
      plan.runs.push_back(std::move(run));
    }
  }
  require_distinct_scenes(r, e.dims, plan, zip);
  // Gamma and K mu_w come from the top's fit: without it every run's is NaN, and the target
  // would never be reached (each point would run all its seeds while seeming to aim lower).
  if (plan.target)
    for (const PlannedRun& run : plan.runs) {
      if (!run.scene.measure.top.enabled)
        r.fail(*f.get("target_standard_error"),
               "needs measure.top in every run's scene (" + plan.target->quantity + " is fitted to the top), "
               "and run " + std::to_string(run.index) + " (" + run.label + ") does not measure it");
      if (!run.scene.protocol.remove_piston)
        r.fail(*f.get("target_standard_error"),
               "needs a fall in every run (" + plan.target->quantity + " is fitted to it), and run " +
                   std::to_string(run.index) + " (" + run.label + ") keeps its piston (protocol.remove_piston: false)");
    }
  plan.fingerprint = fingerprint_of(plan);
  return plan;
}

EnsemblePlan load_ensemble_file(const std::string& path) {
  const std::string text = detail::read_text_file(path, "ensemble", path, 0, "file");
  return parse_ensemble_text(text, path, std::filesystem::path(path).parent_path().string());
}

std::string format_plan(const EnsemblePlan& plan) {
  std::vector<std::string> header{"index", "point"};
  header.insert(header.end(), plan.sweep_keys.begin(), plan.sweep_keys.end());
  header.insert(header.end(), {"seed", "N"});
  std::vector<std::vector<std::string>> rows{header};
  for (const auto& run : plan.runs) {
    std::vector<std::string> row{std::to_string(run.index), std::to_string(run.point)};
    for (const auto& v : run.values) row.push_back(v.second);
    row.push_back(std::to_string(run.seed));
    row.push_back(std::to_string(run.scene.particles.count));
    rows.push_back(std::move(row));
  }
  std::vector<size_t> width(header.size(), 0);
  for (const auto& row : rows)
    for (size_t k = 0; k < row.size(); ++k) width[k] = std::max(width[k], row[k].size());

  std::string out = "ensemble " + plan.name + " (" + plan.source + "): " +
                    std::to_string(plan.points) + " points x " +
                    std::to_string(plan.seeds_per_point) + " seeds -> " + plan.output + "\n";
  if (plan.target)
    out += "target standard error of " + plan.target->quantity + ": " +
           detail::format_number(plan.target->value) + "\n";
  for (const auto& row : rows) {
    std::string line;
    for (size_t k = 0; k < row.size(); ++k)
      line += row[k] + (k + 1 < row.size() ? std::string(width[k] - row[k].size() + 2, ' ') : "");
    out += line + "\n";
  }
  return out + "total: " + std::to_string(plan.runs.size()) + " runs\n";
}

std::vector<int64_t> shard_indices(int64_t total, int shard, int shards) {
  if (shards < 1 || shard < 0 || shard >= shards)
    throw std::invalid_argument("shard " + std::to_string(shard) + " of " +
                                std::to_string(shards) + ": need 0 <= shard < shards");
  std::vector<int64_t> out;
  for (int64_t i = shard; i < total; i += shards) out.push_back(i);
  return out;
}

bool is_ensemble_text(const std::string& yaml_text) {
  try {
    return names_a_base_scene(YAML::Load(yaml_text));
  } catch (const YAML::Exception&) {
    return false;
  }
}

bool is_ensemble_file(const std::string& path) {
  try {
    return is_ensemble_text(detail::read_text_file(path, "ensemble", path, 0, "file"));
  } catch (const ConfigError&) {
    return false;
  }
}

}  // namespace fallens
