#include "fallens/scene_yaml.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string_view>

#include "fallens/config_error.hpp"
#include "fallens/initial_state.hpp"
#include "yaml_reader.hpp"

namespace fallens {

namespace {

using detail::Fields;
using detail::Item;
using detail::Range;
using detail::Reader;

constexpr std::string_view kRootKeys[] = {"name",     "particles", "width",  "width_d",
                                          "gravity",  "contacts",  "walls",  "piston",
                                          "protocol", "stability", "measure"};
constexpr std::string_view kParticleKeys[] = {"diameter", "density", "count", "layers"};
constexpr std::string_view kContactKeys[] = {"eps", "mu", "beta0", "eps_w", "mu_w", "beta0w"};
constexpr std::string_view kPistonKeys[] = {"eps", "mu", "beta0"};
constexpr std::string_view kWallKeys[] = {"eps_w",    "mu_w",   "beta0w",
                                          "segments", "strips", "random"};
constexpr std::string_view kWallsKeys[] = {"eps_w",  "mu_w",   "beta0w", "segments",
                                           "strips", "random", "left",   "right"};
constexpr std::string_view kSegmentKeys[] = {"from", "from_d", "from_h0", "to",    "to_d",
                                             "to_h0", "eps_w", "mu_w",    "beta0w"};
constexpr std::string_view kStripKeys[] = {"y_s",      "y_s_d", "y_s_h0", "width", "width_d",
                                           "width_h0", "eps_w", "mu_w",   "beta0w"};
constexpr std::string_view kRandomKeys[] = {"amplitude", "correlation_length",
                                            "correlation_length_d", "correlation_length_h0",
                                            "mean", "seed"};
constexpr std::string_view kProtocolKeys[] = {"lattice_spacing", "lattice_spacing_d", "v0",
                                              "t_relax", "t_end", "remove_piston",
                                              "v_rms_at_removal", "seed"};
constexpr std::string_view kStabilityKeys[] = {"t_c", "overlap_tolerance", "overlap_tolerance_d",
                                               "max_rate_per_particle", "max_events"};
constexpr std::string_view kMeasureKeys[] = {"packing", "pressure", "top",
                                             "cracks",  "energy",   "snapshots"};
constexpr std::string_view kPackingKeys[] = {"times", "bin_height", "bin_height_d"};
constexpr std::string_view kPressureKeys[] = {"segment_layers", "window", "profile_times",
                                              "series_dt"};
constexpr std::string_view kDtKeys[] = {"dt"};
constexpr std::string_view kCrackKeys[] = {"dt", "bin_height", "bin_height_d", "bond_gap",
                                           "bond_gap_d", "min_gap", "min_gap_d"};
constexpr std::string_view kTimesKeys[] = {"times"};

// Sanity bounds: beyond them a value is a typo, not an experiment (and would exhaust memory).
constexpr int64_t kMaxParticles = 100'000'000;
constexpr int64_t kMaxLayers = 1'000'000;
// WallFrictionMap::add_band rebuilds the whole map, so a map of n bands costs O(n^3) to build;
// this bound keeps the build under a few tens of milliseconds.
constexpr int64_t kMaxBands = 400;

// The top-level section `key`, or an empty one (a null node, read as an empty mapping).
Item section(const Fields& top, std::string_view key) {
  if (const Item* item = top.get(key)) return *item;
  return {std::string(key), YAML::Node(), YAML::Node()};
}

// ---- lengths in m, d or h0 ----

enum class Unit { kMetre, kDiameter, kPileHeight };

struct Scale {
  double d;   // m per d
  double h0;  // m per h0
};

struct Length {
  const Item* item;
  Unit unit;
  double value;  // as written, in `unit`
  [[nodiscard]] double metres(const Scale& s) const {
    return unit == Unit::kMetre ? value : value * (unit == Unit::kDiameter ? s.d : s.h0);
  }
  [[nodiscard]] double diameters(const Scale& s) const {
    return unit == Unit::kDiameter ? value : metres(s) / s.d;
  }
};

// The length `stem` given as `stem` (m), `stem_d` or, if `with_h0`, `stem_h0`.
std::optional<Length> find_length(const Fields& f, const std::string& stem, bool with_h0,
                                  Range range) {
  std::vector<std::string> keys{stem, stem + "_d"};
  if (with_h0) keys.push_back(stem + "_h0");
  const Item* item = f.one_of(keys);
  if (!item) return std::nullopt;
  const std::string& key = item->key.Scalar();
  const Unit unit = key == stem ? Unit::kMetre
                    : key == keys[1] ? Unit::kDiameter
                                     : Unit::kPileHeight;
  return Length{item, unit, f.reader().number(*item, range)};
}

std::string missing_length(const std::string& stem, bool with_h0) {
  return "missing key '" + stem + "' (or " + stem + "_d" + (with_h0 ? ", " + stem + "_h0" : "") +
         ")";
}

// At least one diameter: the container width and the lattice spacing.
void require_diameter(const Reader& r, const Length& length, const Scale& scale,
                      std::string_view why) {
  const std::string bound =
      length.unit == Unit::kDiameter ? "1" : "d = " + detail::format_number(scale.d) + " m";
  r.require(*length.item, length.diameters(scale) >= 1.0,
            "must be >= " + bound + " (" + std::string(why) + ")");
}

// L > d (a particle as wide as the box touches both walls at once and time stops), and at most
// kMaxWidth d: the cell grid takes about 8 bytes per d of width, however few the particles.
constexpr double kMaxWidth = 1e7;
void require_width(const Reader& r, const Length& length, const Scale& scale) {
  const bool in_d = length.unit == Unit::kDiameter;
  const double w = length.diameters(scale);
  r.require(*length.item, w > 1.0,
            "must be > " + (in_d ? std::string("1") : "d = " + detail::format_number(scale.d) + " m") +
                " (the container must be wider than a particle)");
  r.require(*length.item, w <= kMaxWidth,
            "must be <= " + (in_d ? detail::format_number(kMaxWidth)
                                  : detail::format_number(kMaxWidth * scale.d) + " m = " + detail::format_number(kMaxWidth) + " d") +
                " (the cell grid takes about 8 bytes per d of width)");
}

// k t_end / 5 for k = first .. 4, computed as k (t_end / 5): for t_end = 0.1 s that gives the
// paper's 0.02, 0.04, 0.06, 0.08 s exactly (t_end * 0.2 would give 0.020000000000000004).
std::vector<double> fifths(double t_end, int first) {
  std::vector<double> out;
  for (int k = first; k < 5; ++k) out.push_back(k * (t_end / 5.0));
  return out;
}

// ---- contact coefficients ----

ContactCoefficients read_coefficients(const Fields& f, ContactCoefficients c, std::string_view eps,
                                      std::string_view mu, std::string_view beta0) {
  c.eps = f.number(eps, c.eps, Range::kUnit);
  c.mu = f.number(mu, c.mu, Range::kNonNegative);
  c.beta0 = f.number(beta0, c.beta0, Range::kSigned);
  return c;
}

// ---- wall maps ----

struct WallContext {
  Scale scale;
  WallSpan span;
  uint64_t seed;  // protocol.seed, the default of random maps
};

// "[lo, hi" in units of d, four digits: a message for people, not a round trip.
std::string span_text(double lo, double hi, const Scale& s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "[%.4g, %.4g", lo / s.d, hi / s.d);
  return buf;
}

void require_on_wall(const Reader& r, const Item& at, double lo, double hi, const WallContext& w) {
  if (lo >= w.span.lo && hi <= w.span.hi) return;
  r.fail(at, "must lie within the walls' span " + span_text(w.span.lo, w.span.hi, w.scale) +
                 "] d (free fall below the piston top to h0 + 10 d), got " +
                 span_text(lo, hi, w.scale) + ") d");
}

void require_band_count(const Reader& r, const Item& at, double bands) {
  if (bands > static_cast<double>(kMaxBands))
    r.fail(at, "gives " + detail::format_number(bands) + " bands on one wall, more than the " +
                   std::to_string(kMaxBands) + " a map may hold");
}

void add_random(const Reader& r, const Item& item, const ContactCoefficients& base, unsigned lane,
                const WallContext& w, std::vector<FrictionBand>& bands) {
  const Fields f(r, item, kRandomKeys);
  const Item* amplitude_item = f.get("amplitude");
  if (!amplitude_item) r.fail(item, "missing key 'amplitude'");
  const double amplitude = r.number(*amplitude_item, Range::kNonNegative);
  const auto length = find_length(f, "correlation_length", true, Range::kPositive);
  if (!length) r.fail(item, missing_length("correlation_length", true));
  const double mean = f.number("mean", base.mu, Range::kNonNegative);
  const Item* seed_item = f.get("seed");
  const uint64_t seed = seed_item ? r.unsigned_integer(*seed_item) : w.seed;
  const double l = length->metres(w.scale);
  const double k_lo = std::floor(w.span.lo / l), k_hi = std::ceil(w.span.hi / l);
  require_band_count(r, *length->item, static_cast<double>(bands.size()) + (k_hi - k_lo));
  for (auto k = static_cast<int64_t>(k_lo); k < static_cast<int64_t>(k_hi); ++k) {
    const double lo = std::max(w.span.lo, static_cast<double>(k) * l);
    const double hi = std::min(w.span.hi, static_cast<double>(k + 1) * l);
    if (!(hi > lo)) continue;
    const double u = philox_uniform(seed, RandomStream::kWallHeterogeneity,
                                    static_cast<uint64_t>(k), lane);
    ContactCoefficients c = base;
    c.mu = std::max(0.0, mean + amplitude * (2.0 * u - 1.0));
    bands.push_back({lo, hi, c});
  }
}

void add_segments(const Reader& r, const Item& list, const ContactCoefficients& base,
                  const WallContext& w, std::vector<FrictionBand>& bands) {
  for (const auto& e : r.elements(list)) {
    const Fields f(r, e, kSegmentKeys);
    const auto from = find_length(f, "from", true, Range::kAny);
    if (!from) r.fail(e, missing_length("from", true));
    const auto to = find_length(f, "to", true, Range::kAny);
    if (!to) r.fail(e, missing_length("to", true));
    const double lo = from->metres(w.scale), hi = to->metres(w.scale);
    r.require(*to->item, hi > lo,
              [&] { return "must be above " + from->item->key.Scalar() + " = " + detail::shown(from->item->value.Scalar()); });
    require_on_wall(r, e, lo, hi, w);
    bands.push_back({lo, hi, read_coefficients(f, base, "eps_w", "mu_w", "beta0w")});
  }
  require_band_count(r, list, static_cast<double>(bands.size()));
}

void add_strips(const Reader& r, const Item& list, const ContactCoefficients& base,
                const WallContext& w, std::vector<FrictionBand>& bands) {
  for (const auto& e : r.elements(list)) {
    const Fields f(r, e, kStripKeys);
    const auto centre = find_length(f, "y_s", true, Range::kAny);
    if (!centre) r.fail(e, missing_length("y_s", true));
    const auto width = find_length(f, "width", true, Range::kPositive);
    if (!width) r.fail(e, missing_length("width", true));
    const double y = centre->metres(w.scale), half = 0.5 * width->metres(w.scale);
    require_on_wall(r, e, y - half, y + half, w);
    bands.push_back({y - half, y + half, read_coefficients(f, base, "eps_w", "mu_w", "beta0w")});
  }
  require_band_count(r, list, static_cast<double>(bands.size()));
}

// The map rebuilt from its intervals that differ from the base. add_band can leave intervals
// equal to the base (a band with the base's values, or one painted over); the emitted form
// lists only the others, so without this a map and its round trip would differ in edges.
WallFrictionMap canonical(const WallFrictionMap& map) {
  const auto values = map.values();
  if (std::none_of(values.begin(), values.end(), [&](const auto& c) { return c == map.base(); }))
    return map;
  WallFrictionMap out(map.base());
  const auto edges = map.edges();
  for (size_t k = 0; k < values.size(); ++k)
    if (!(values[k] == map.base())) out.add_band({edges[k], edges[k + 1], values[k]});
  return out;
}

// One wall: the shared `walls` entries, each replaced by the wall's own where it has one.
WallFrictionMap read_wall(const Reader& r, const Fields& shared, const std::string& side,
                          unsigned lane, const ContactCoefficients& contacts_base,
                          const WallContext& w) {
  std::optional<Fields> own;
  if (const Item* item = shared.get(side)) own.emplace(r, *item, kWallKeys);
  const auto pick = [&](std::string_view key) -> const Item* {
    if (own)
      if (const Item* item = own->get(key)) return item;
    return shared.get(key);
  };
  ContactCoefficients base = contacts_base;
  if (const Item* i = pick("eps_w")) base.eps = r.number(*i, Range::kUnit);
  if (const Item* i = pick("mu_w")) base.mu = r.number(*i, Range::kNonNegative);
  if (const Item* i = pick("beta0w")) base.beta0 = r.number(*i, Range::kSigned);
  std::vector<FrictionBand> bands;
  if (const Item* i = pick("random")) add_random(r, *i, base, lane, w, bands);
  if (const Item* i = pick("segments")) add_segments(r, *i, base, w, bands);
  if (const Item* i = pick("strips")) add_strips(r, *i, base, w, bands);
  WallFrictionMap map(base);
  for (const auto& b : bands) map.add_band(b);
  WallFrictionMap out = canonical(map);
  // A band painted inside another cuts it in three, and the stored scene lists the pieces: a
  // map within the bound as written could exceed it as stored, and its run not be rerun.
  const auto values = out.values();
  const auto pieces = std::count_if(values.begin(), values.end(), [&](const auto& c) { return !(c == base); });
  if (pieces > kMaxBands) {
    const Item* last = pick("strips") ? pick("strips") : pick("segments") ? pick("segments") : pick("random");
    r.fail(*last, "paints " + std::to_string(pieces) + " bands on one wall once overlapping bands cut each other, more "
                  "than the " + std::to_string(kMaxBands) + " a map may hold (a stored scene lists each piece)");
  }
  return out;
}

// ---- measurements ----

std::vector<double> read_times(const Reader& r, const Fields& f, std::string_view key,
                               std::vector<double> fallback, const ProtocolSpec& p) {
  const Item* item = f.get(key);
  if (!item) return fallback;
  const auto elements = r.elements(*item);
  if (elements.empty()) r.fail(*item, "must list at least one time");
  std::vector<double> times;
  for (const auto& e : elements) {
    const double t = r.number(e);
    r.require(e, t >= -p.t_relax && t <= p.t_end, [&] {
      return "must be within [-t_relax, t_end] = [" + detail::format_number(-p.t_relax) + ", " +
             detail::format_number(p.t_end) + "] s";
    });
    if (!times.empty())
      r.require(e, t > times.back(),
                [&] { return "must be later than the time before it, " + detail::format_number(times.back()); });
    times.push_back(t);
  }
  return times;
}

// A length the measurement stores in units of d.
double read_diameters(const Fields& f, const std::string& stem, double fallback, const Scale& s) {
  const auto length = find_length(f, stem, false, Range::kPositive);
  if (!length) return fallback;
  const double in_d = length->diameters(s);
  // A finite length in metres can overflow in diameters (1e308 m / 1.5e-3 m), and an infinite
  // one is stored as a scene that no longer reads back.
  f.reader().require(*length->item, std::isfinite(in_d),
                     "must be a finite number of diameters once divided by d = " + detail::format_number(s.d) + " m");
  return in_d;
}

void enable_all(MeasurementSpec& m) {
  m.packing.enabled = m.pressure.enabled = m.top.enabled = m.cracks.enabled = m.energy.enabled =
      m.snapshots.enabled = true;
}

// A measurement's entry, or nothing if it is left out: not listed, or listed as `false`, which
// lets an ensemble drop one its base scene lists (set: {measure.snapshots: false}). A mapping,
// even empty (`top:` or `top: {}`), or `true` turns it on.
std::optional<Item> listed(const Reader& r, const Fields& f, std::string_view name) {
  const Item* i = f.get(name);
  if (!i) return std::nullopt;
  // In a scene file `top:` reads as on; set by an ensemble, `null` more likely means off.
  if (i->value.IsNull() && r.substituted(*i))
    r.fail(*i, "null would turn it on with its defaults: give false to leave it out, or {} to keep it on");
  if (!i->value.IsScalar()) return *i;
  bool on = false;
  if (!YAML::convert<bool>::decode(i->value, on))
    r.fail(*i, "must be a mapping of its settings, true or false, got " + detail::describe(i->value));
  if (!on) return std::nullopt;
  return Item{i->path, i->key, YAML::Node()};  // on with its defaults
}

MeasurementSpec read_measure(const Reader& r, const Item& item, const ProtocolSpec& p,
                             const Scale& scale) {
  MeasurementSpec m;
  // Defaults that follow the run's length, equal to the paper's for t_end = 0.1 s.
  m.packing.times = m.snapshots.times = fifths(p.t_end, 0);
  m.pressure.profile_times = fifths(p.t_end, 1);
  m.pressure.window = p.t_end / 10.0;
  m.pressure.series_dt = std::min(m.pressure.series_dt, p.t_end / 10.0);  // >= 10 samples
  if (item.value.IsScalar()) {
    if (item.value.Scalar() != "all")
      r.fail(item, "must be 'all' or a mapping of measurements, got " + detail::describe(item.value));
    enable_all(m);
    return m;
  }
  const Fields f(r, item, kMeasureKeys);
  if (const auto i = listed(r, f, "packing")) {
    const Fields g(r, *i, kPackingKeys);
    m.packing.enabled = true;
    m.packing.times = read_times(r, g, "times", m.packing.times, p);
    m.packing.bin_height = read_diameters(g, "bin_height", m.packing.bin_height, scale);
  }
  if (const auto i = listed(r, f, "pressure")) {
    const Fields g(r, *i, kPressureKeys);
    m.pressure.enabled = true;
    m.pressure.segment_layers = g.number("segment_layers", m.pressure.segment_layers, Range::kPositive);
    // Wall contacts happen at the particles' centres, which sit on the lattice rows: segments
    // lower than a row would alternate between one row's contacts and none.
    if (const Item* k = g.get("segment_layers"))
      r.require(*k, m.pressure.segment_layers >= 1.0,
                "must be >= 1 (a segment lower than a lattice row holds one row's wall contacts or none)");
    m.pressure.window = g.number("window", m.pressure.window, Range::kPositive);
    m.pressure.profile_times = read_times(r, g, "profile_times", m.pressure.profile_times, p);
    // A window reaching before -t_relax would divide its impulse by time never simulated.
    const Item* w = g.get("window");
    const Item& window_item = w ? *w : (g.get("profile_times") ? *g.get("profile_times") : *i);
    for (const double t : m.pressure.profile_times)
      if (t - m.pressure.window < -p.t_relax - 1e-12 * m.pressure.window)
        r.fail(window_item, "the window of " + detail::format_number(m.pressure.window) + " s ending at profile time " +
                                detail::format_number(t) + " s starts before -t_relax = " +
                                detail::format_number(0.0 - p.t_relax) + " s");
    m.pressure.series_dt = g.number("series_dt", m.pressure.series_dt, Range::kPositive);
    if (const Item* dt = g.get("series_dt"))  // a step longer than the fall leaves the series empty
      r.require(*dt, m.pressure.series_dt <= p.t_end, "must be <= t_end = " + detail::format_number(p.t_end) + " s");
  }
  if (const auto i = listed(r, f, "top")) {
    const Fields g(r, *i, kDtKeys);
    m.top.enabled = true;
    m.top.dt = g.number("dt", m.top.dt, Range::kPositive);
  }
  if (const auto i = listed(r, f, "cracks")) {
    const Fields g(r, *i, kCrackKeys);
    m.cracks.enabled = true;
    m.cracks.dt = g.number("dt", m.cracks.dt, Range::kPositive);
    m.cracks.bin_height = read_diameters(g, "bin_height", m.cracks.bin_height, scale);
    m.cracks.bond_gap = read_diameters(g, "bond_gap", m.cracks.bond_gap, scale);
    m.cracks.min_gap = read_diameters(g, "min_gap", m.cracks.min_gap, scale);
  }
  if (const auto i = listed(r, f, "energy")) {
    const Fields g(r, *i, kDtKeys);
    m.energy.enabled = true;
    m.energy.dt = g.number("dt", m.energy.dt, Range::kPositive);
  }
  if (const auto i = listed(r, f, "snapshots")) {
    const Fields g(r, *i, kTimesKeys);
    m.snapshots.enabled = true;
    m.snapshots.times = read_times(r, g, "times", m.snapshots.times, p);
  }
  return m;
}

// ---- what the measurements store ----

// Beyond this the measurements of one run would hold more doubles than a run should keep in
// memory and write: 8e8 bytes, and the run copies its results once more on their way to the file.
constexpr double kMaxStoredValues = 1e8;

// What one measurement would store, and the keys to name when that is too much: the first of
// `blame` the document gives. They are looked up only then, since looking costs more than the
// rest of a scene's validation (each run of an ensemble is validated).
struct StoredSize {
  double values;
  std::vector<std::string> blame;
  std::string_view what, advice;
};

// The entry at a dotted path below `map`, if the document has one there. (Recursion, not a
// loop: assigning a YAML::Node would overwrite the node it refers to, not rebind it.)
std::optional<Item> entry_at(const Reader& r, const Item& map, std::string_view path) {
  if (!map.value.IsMap()) return std::nullopt;  // `measure: all`
  const size_t dot = std::min(path.find('.'), path.size());
  for (const Item& e : r.any_entries(map))
    if (e.key.Scalar() == path.substr(0, dot))
      return dot == path.size() ? std::optional<Item>(e) : entry_at(r, e, path.substr(dot + 1));
  return std::nullopt;
}

// The first of `paths` the document gives: the key that makes a measurement large, or, when
// only defaults do, the measurement itself. The last path, `measure`, is always there.
Item blamed(const Reader& r, const Item& root, std::span<const std::string> paths) {
  for (const auto& path : paths)
    if (auto at = entry_at(r, root, path)) return *at;
  return Item{"measure", YAML::Node(), YAML::Node()};  // not reached: measure is given
}

// Sample counts as the observers take them: regular times 0, dt, ... up to t_end, series
// intervals of series_dt covering [0, t_end).
double regular_samples(double t_end, double dt) { return std::floor(t_end / dt) + 1.0; }

std::vector<StoredSize> stored_sizes(const Scene& s) {
  const MeasurementSpec& m = s.measure;
  const double t_end = s.protocol.t_end;
  std::vector<StoredSize> out;
  if (m.pressure.enabled) {
    const auto segments = static_cast<double>(wall_segments(s, m.pressure.segment_layers).count);
    const double samples = std::ceil(t_end / m.pressure.series_dt);
    const auto profiles = static_cast<double>(m.pressure.profile_times.size());
    // Per wall a series per segment and a profile per time; the total series; the bottoms.
    const double values = (2.0 * segments + 1.0) * samples + (2.0 * profiles + 1.0) * segments;
    // The culprit: a long fall (the wall below the piston, g t_end^2 / 2 deep, outgrows the
    // pile), else fine sampling in time, else fine segments. The file may leave the culprit at
    // its default; then the first key it gives, in one order for all three culprits, is named.
    const WallSpan span = wall_span(s);
    const char* culprit = -span.lo > span.hi    ? "protocol.t_end"
                          : samples >= segments ? "measure.pressure.series_dt"
                                                : "measure.pressure.segment_layers";
    out.push_back({values,
                   {culprit, "measure.pressure.series_dt", "protocol.t_end", "measure.pressure.segment_layers",
                    "measure.pressure", "measure"},
                   "the wall-pressure series", "raise series_dt or segment_layers, or shorten protocol.t_end"});
  }
  if (m.packing.enabled) {
    const WallSpan span = wall_span(s);  // where the particles can be, up to the flyers
    const double bins = (span.hi - span.lo) / (m.packing.bin_height * s.particles.diameter) + 2.0;
    out.push_back({static_cast<double>(m.packing.times.size()) * bins,
                   {"measure.packing.bin_height", "measure.packing.bin_height_d", "measure.packing.times",
                    "measure.packing", "measure"},
                   "the packing profiles", "raise bin_height or list fewer times"});
  }
  // Five columns each (t, h_top, h_bottom, h_cm, v_cm; t and four energies); a block analysis
  // stores its time, product, residual and at least one block's Gamma.
  const auto series = [&](bool enabled, double dt, double columns, std::string_view name,
                          std::string_view what) {
    if (!enabled) return;
    const std::string entry = "measure." + std::string(name);
    out.push_back({columns * regular_samples(t_end, dt),
                   {entry + ".dt", "protocol.t_end", entry, "measure"}, what,
                   "raise dt or shorten protocol.t_end"});
  };
  series(m.top.enabled, m.top.dt, 5.0, "top", "the top-of-pile series");
  series(m.energy.enabled, m.energy.dt, 5.0, "energy", "the energy series");
  series(m.cracks.enabled, m.cracks.dt, 4.0, "cracks", "the block analyses");
  if (m.snapshots.enabled)  // position and velocity (2 each) and spin per particle
    out.push_back({5.0 * static_cast<double>(s.particles.count) * static_cast<double>(m.snapshots.times.size()),
                   {"measure.snapshots.times", "particles.count", "particles.layers", "measure.snapshots",
                    "measure"},
                   "the snapshots", "list fewer times, or take fewer particles"});
  return out;
}

// Two significant digits, or as many more as it takes not to read as the limit itself.
std::string values_text(double values) {
  char buf[32];
  for (int digits = 2; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, values);
    if (std::strtod(buf, nullptr) != kMaxStoredValues) break;
  }
  return buf;
}

// Refuses, before any run, a scene whose measurements would exhaust memory (a sampling step of
// 1e-15 s is a typo, not an experiment), naming the key of the largest one.
void require_storable(const Reader& r, const Item& root, const Scene& s) {
  const std::vector<StoredSize> sizes = stored_sizes(s);
  double total = 0.0;
  const StoredSize* largest = nullptr;
  for (const auto& size : sizes) {
    total += size.values;
    if (!largest || !(size.values <= largest->values)) largest = &size;
  }
  if (total <= kMaxStoredValues) return;  // also when nothing is measured; NaN fails
  const std::string limit = " (limit " + detail::format_number(kMaxStoredValues) + "); ";
  const Item at = blamed(r, root, largest->blame);
  if (!(largest->values <= kMaxStoredValues))
    r.fail(at, std::string(largest->what) + " would hold " + values_text(largest->values) +
                            " values" + limit + std::string(largest->advice));
  r.fail(at, "the measurements would hold " + values_text(total) + " values in all" + limit +
                          "the most, " + values_text(largest->values) + ", in " + std::string(largest->what) +
                          ": " + std::string(largest->advice));
}

// Geometry and protocol come first: counts given as layers and heights given in h0 depend
// on them.
Scene read_geometry(const Reader& r, const Fields& top) {
  Scene s;
  const Fields particles(r, section(top, "particles"), kParticleKeys);
  s.particles.diameter = particles.number("diameter", s.particles.diameter, Range::kPositive);
  s.particles.density = particles.number("density", s.particles.density, Range::kPositive);
  // Plausible grains and materials. Far outside them the arithmetic fails before the physics
  // does (a reduced mass m^2 / 2m overflows near 1e300 kg/m^3, subnormal masses lose their
  // digits, collision times of 1e-20 m grains fall below the clock's resolution), and such runs
  // ended in a watchdog stop instead of a result.
  if (const Item* d = particles.get("diameter"))
    r.require(*d, s.particles.diameter >= 1e-6 && s.particles.diameter <= 10.0,
              "must be in [1e-6, 10] m (grains from a micron to ten metres)");
  if (const Item* rho = particles.get("density"))
    r.require(*rho, s.particles.density >= 1e-3 && s.particles.density <= 1e6,
              "must be in [1e-3, 1e6] kg/m^3 (plausible materials; it sets the unit of mass only)");
  const double d = s.particles.diameter;
  const Scale scale{d, 0.0};

  s.width = 20.2 * d;  // the paper's L, for whatever d
  if (const auto w = find_length(top, "width", false, Range::kAny)) {
    s.width = w->metres(scale);
    require_width(r, *w, scale);
  }
  s.gravity = top.number("gravity", s.gravity, Range::kNonNegative);
  // Upper bounds where the run would otherwise hang or fail in its arithmetic, not its physics:
  // the number of events grows with v0 and sqrt(g) (v0 = 1e10 m/s needs ~1e11 events, and at
  // 1e300 velocities and times overflow: a NaN v_rms, a time_stuck stop), and the clock's
  // resolution, t * 2.2e-16, must stay far below the collision times of a dense pile.
  if (const Item* g = top.get("gravity"))
    r.require(*g, s.gravity <= 1e4, "must be <= 1e4 m/s^2 (about 1000 g; beyond it the runs' events and arithmetic run away)");

  const Fields protocol(r, section(top, "protocol"), kProtocolKeys);
  ProtocolSpec& p = s.protocol;
  if (const auto sp = find_length(protocol, "lattice_spacing", false, Range::kAny)) {
    p.lattice_spacing = sp->diameters(scale);
    require_diameter(r, *sp, scale, "closer lattice sites would overlap");
    r.require(*sp->item, p.lattice_spacing <= 1e3,
              "must be <= " + std::string(sp->unit == Unit::kDiameter ? "1000" : detail::format_number(1e3 * d) + " m = 1000 d") +
                  " (a starting lattice, not a gas; far beyond it the pile's height overflows)");
  }
  p.v0 = protocol.number("v0", p.v0, Range::kNonNegative);
  if (const Item* v = protocol.get("v0"))
    r.require(*v, p.v0 <= 1e3, "must be <= 1e3 m/s (the events of a run grow with v0; beyond it they and its arithmetic run away)");
  p.t_relax = protocol.number("t_relax", p.t_relax, Range::kNonNegative);
  p.t_end = protocol.number("t_end", p.t_end, Range::kPositive);
  for (const char* key : {"t_relax", "t_end"})
    if (const Item* t = protocol.get(key))
      r.require(*t, r.number(*t, Range::kAny) <= 1e4,
                "must be <= 1e4 s (the clock resolves t * 2.2e-16 s, which must stay far below a dense pile's collision times)");
  p.remove_piston = protocol.boolean("remove_piston", p.remove_piston);
  p.v_rms_at_removal = protocol.number("v_rms_at_removal", p.v_rms_at_removal, Range::kNonNegative);
  if (const Item* v = protocol.get("v_rms_at_removal"))  // one factor cannot set a pile at rest moving
    if (p.v_rms_at_removal > 0.0 && p.v0 == 0.0 && (p.t_relax == 0.0 || s.gravity == 0.0))
      r.fail(*v, "needs a pile that moves at t = 0: v0 > 0, or a relaxation (t_relax > 0) under gravity");
  if (const Item* i = protocol.get("seed")) p.seed = r.unsigned_integer(*i);

  const std::string count_keys[] = {"count", "layers"};
  if (const Item* i = particles.one_of(count_keys)) {
    const int64_t n = r.integer(*i);
    r.require(*i, n >= 1, "must be >= 1");
    if (i->key.Scalar() == "count") {
      r.require(*i, n <= kMaxParticles, "must be <= " + std::to_string(kMaxParticles));
      s.particles.count = n;
    } else {
      r.require(*i, n <= kMaxLayers, "must be <= " + std::to_string(kMaxLayers));
      s.particles.count = lattice_count(s.width, d, p.lattice_spacing, n);
      if (s.particles.count > kMaxParticles)
        r.fail(*i, "gives " + std::to_string(s.particles.count) + " particles, more than the " +
                       std::to_string(kMaxParticles) + " count allows");
    }
  }
  return s;
}

}  // namespace

namespace detail {

Scene parse_scene_geometry(const YAML::Node& root, const Sources& sources) {
  const Reader r(sources);
  return read_geometry(r, Fields(r, Item{"", YAML::Node(), root}, kRootKeys));
}

Scene parse_scene_node(const YAML::Node& root, const Sources& sources) {
  const Reader r(sources);
  const Fields top(r, Item{"", YAML::Node(), root}, kRootKeys);
  Scene s = read_geometry(r, top);
  const ProtocolSpec& p = s.protocol;
  const Scale scale{s.particles.diameter, initial_pile_height(s)};

  if (const Item* i = top.get("name")) {
    s.name = r.string(*i);
    if (s.name.empty()) r.fail(*i, "must not be empty");
  } else if (const auto stem = std::filesystem::path(sources.file).stem().string(); !stem.empty()) {
    s.name = detail::valid_utf8(stem);  // a file name may hold any bytes
  }

  const Fields contacts(r, section(top, "contacts"), kContactKeys);
  s.pair = read_coefficients(contacts, s.pair, "eps", "mu", "beta0");
  const ContactCoefficients wall_base =
      read_coefficients(contacts, s.left_wall.base(), "eps_w", "mu_w", "beta0w");

  const WallContext walls_context{scale, wall_span(s), p.seed};
  const Fields walls(r, section(top, "walls"), kWallsKeys);
  s.left_wall = read_wall(r, walls, "left", 0, wall_base, walls_context);
  s.right_wall = read_wall(r, walls, "right", 1, wall_base, walls_context);

  const Fields piston(r, section(top, "piston"), kPistonKeys);
  s.piston = read_coefficients(piston, s.piston, "eps", "mu", "beta0");

  const Fields stability(r, section(top, "stability"), kStabilityKeys);
  StabilitySpec& st = s.stability;
  st.t_c = stability.number("t_c", st.t_c, Range::kNonNegative);
  st.overlap_tolerance = read_diameters(stability, "overlap_tolerance", st.overlap_tolerance, scale);
  st.max_rate_per_particle =
      stability.number("max_rate_per_particle", st.max_rate_per_particle, Range::kPositive);
  if (const Item* i = stability.get("max_events")) {
    st.max_events = r.integer(*i);
    r.require(*i, st.max_events >= 0, "must be >= 0");
  }

  if (const Item* i = top.get("measure")) {
    s.measure = read_measure(r, *i, p, scale);
    require_storable(r, Item{"", YAML::Node(), root}, s);
  }
  return s;
}

// Other spellings of one quantity: the unit suffixes of a length, and count against layers.
static std::vector<std::string> spellings(const std::string& key) {
  if (key == "count" || key == "layers") return {"count", "layers"};
  std::string stem = key;
  for (const std::string suffix : {"_h0", "_d"})
    if (stem.size() > suffix.size() && stem.ends_with(suffix)) {
      stem.resize(stem.size() - suffix.size());
      break;
    }
  return {stem, stem + "_d", stem + "_h0"};
}

bool same_quantity(const std::string& a, const std::string& b) {
  const size_t dot_a = a.rfind('.'), dot_b = b.rfind('.');
  const std::string parent_a = dot_a == std::string::npos ? "" : a.substr(0, dot_a);
  const std::string parent_b = dot_b == std::string::npos ? "" : b.substr(0, dot_b);
  if (a == b || parent_a != parent_b) return false;
  const auto others = spellings(dot_a == std::string::npos ? a : a.substr(dot_a + 1));
  const std::string last_b = dot_b == std::string::npos ? b : b.substr(dot_b + 1);
  return std::find(others.begin(), others.end(), last_b) != others.end();
}

void set_scene_value(YAML::Node& root, const Substitution& where, const YAML::Node& value) {
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = where.path.find('.', start);
    parts.push_back(where.path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  YAML::Node node;
  node.reset(root);  // reset rebinds; operator= would overwrite the root's content
  std::string prefix;
  for (size_t k = 0; k < parts.size(); ++k) {
    // `measure: all` reads as every measurement listed: a setting below it refines or drops one
    // (`measure.snapshots: false` over a base scene's `measure: all` was refused).
    if (k == 1 && parts[0] == "measure" && node.IsScalar() && node.Scalar() == "all") {
      YAML::Node every(YAML::NodeType::Map);
      for (const std::string_view key : kMeasureKeys) every[std::string(key)] = YAML::Node(YAML::NodeType::Map);
      node = every;
    }
    // `top: true` reads as `top: {}` (listed): a setting below it refines it.
    bool on = false;
    if (k == 2 && parts[0] == "measure" && node.IsScalar() && YAML::convert<bool>::decode(node, on) && on)
      node = YAML::Node(YAML::NodeType::Map);
    if (node.IsDefined() && !node.IsNull() && !node.IsMap())
      throw ConfigError(where.file, where.key_line, where.path,  // the key goes too deep, or no scene mapping
                        "cannot set it: '" + (prefix.empty() ? std::string("the scene") : prefix) +
                            "' is " + describe(node) + ", not a mapping");
    if (k + 1 == parts.size()) break;
    YAML::Node next = node[parts[k]];
    node.reset(next);
    prefix = child_path(prefix, parts[k]);
  }
  for (const auto& other : spellings(parts.back()))
    if (other != parts.back()) node.remove(other);
  node[parts.back()] = value;
}

}  // namespace detail

Scene parse_scene_text(const std::string& yaml_text, const std::string& source_name) {
  return detail::parse_scene_node(detail::load_yaml(yaml_text, source_name),
                                  {source_name, "scene", {}, "", yaml_text});
}

Scene load_scene_file(const std::string& path) {
  return parse_scene_text(detail::read_text_file(path, "scene", path, 0, "file"), path);
}

// ---- emission ----

namespace {

// The shortest text that reads back as `v`, with a '.' in a mantissa before an exponent: YAML
// 1.1 readers (PyYAML, for later analysis of the stored scene) take "1e-06" for a string.
std::string num(double v) {
  std::string text = detail::format_number(v);
  if (const size_t e = text.find('e'); e != std::string::npos && text.find('.') == std::string::npos)
    text.insert(e, ".0");
  return text;
}

// `s` as a YAML double-quoted scalar that reads back exactly (yaml-cpp's emitter wrote
// noncharacters such as U+FFFE and U+10FFFF as U+FFFD). What YAML 1.2 would not read as it is
// in a document is escaped: C0 controls, DEL and C1 controls (line breaks and NEL included, so
// that the scalar stays on one line), U+FEFF, U+FFFE and U+FFFF, and '"' and '\\'. A byte that
// is no UTF-8 character (a Scene built in code may hold one; a parsed one cannot) is written as
// U+FFFD, so the text stays UTF-8 and nothing it holds can end the scalar.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  char escape[12];
  for (size_t at = 0; at < s.size();) {
    uint32_t code = 0;
    const size_t n = detail::utf8_character(s, at, &code);
    if (n == 0) {
      out += "\\uFFFD";
      ++at;
      continue;
    }
    if (code == '"' || code == '\\') {
      out += '\\';
      out += static_cast<char>(code);
    } else if (code < 0x20 || (code >= 0x7F && code <= 0x9F)) {
      std::snprintf(escape, sizeof escape, "\\x%02X", static_cast<unsigned>(code));
      out += escape;
    } else if (code == 0xFEFF || code == 0xFFFE || code == 0xFFFF) {
      std::snprintf(escape, sizeof escape, "\\u%04X", static_cast<unsigned>(code));
      out += escape;
    } else {
      out.append(s, at, n);
    }
    at += n;
  }
  return out + "\"";
}

std::string list(const std::vector<double>& values) {
  std::string out = "[";
  for (size_t k = 0; k < values.size(); ++k) out += (k ? ", " : "") + num(values[k]);
  return out + "]";
}

std::string coefficients(const ContactCoefficients& c, std::string_view eps, std::string_view mu,
                         std::string_view beta0) {
  return std::string(eps) + ": " + num(c.eps) + ", " + std::string(mu) + ": " + num(c.mu) + ", " +
         std::string(beta0) + ": " + num(c.beta0);
}

std::string wall_yaml(const WallFrictionMap& map) {
  std::string out = "    eps_w: " + num(map.base().eps) + "\n    mu_w: " + num(map.base().mu) +
        "\n    beta0w: " + num(map.base().beta0) + "\n";
  const auto edges = map.edges();
  const auto values = map.values();
  bool header = false;
  for (size_t k = 0; k < values.size(); ++k) {
    if (values[k] == map.base()) continue;
    if (!header) out += "    segments:\n";
    header = true;
    out += "      - {from: " + num(edges[k]) + ", to: " + num(edges[k + 1]) + ", " +
           coefficients(values[k], "eps_w", "mu_w", "beta0w") + "}\n";
  }
  return out;
}

}  // namespace

std::string scene_to_yaml(const Scene& s) {
  std::string y;
  y += "# fallens scene (canonical form): SI units, keys ending in _d in particle diameters\n";
  y += "name: " + quoted(s.name) + "\n";
  y += "particles:\n";
  y += "  diameter: " + num(s.particles.diameter) + "\n";
  y += "  density: " + num(s.particles.density) + "\n";
  y += "  count: " + std::to_string(s.particles.count) + "\n";
  y += "width: " + num(s.width) + "\n";
  y += "gravity: " + num(s.gravity) + "\n";
  y += "contacts: {" + coefficients(s.pair, "eps", "mu", "beta0") + "}\n";
  y += "walls:\n  left:\n" + wall_yaml(s.left_wall) + "  right:\n" + wall_yaml(s.right_wall);
  y += "piston: {" + coefficients(s.piston, "eps", "mu", "beta0") + "}\n";
  const ProtocolSpec& p = s.protocol;
  y += "protocol:\n";
  y += "  lattice_spacing_d: " + num(p.lattice_spacing) + "\n";
  y += "  v0: " + num(p.v0) + "\n";
  y += "  t_relax: " + num(p.t_relax) + "\n";
  y += "  t_end: " + num(p.t_end) + "\n";
  y += std::string("  remove_piston: ") + (p.remove_piston ? "true" : "false") + "\n";
  y += "  v_rms_at_removal: " + num(p.v_rms_at_removal) + "\n";
  y += "  seed: " + std::to_string(p.seed) + "\n";
  const StabilitySpec& st = s.stability;
  y += "stability:\n";
  y += "  t_c: " + num(st.t_c) + "\n";
  y += "  overlap_tolerance_d: " + num(st.overlap_tolerance) + "\n";
  y += "  max_rate_per_particle: " + num(st.max_rate_per_particle) + "\n";
  y += "  max_events: " + std::to_string(st.max_events) + "\n";
  const MeasurementSpec& m = s.measure;
  std::string measure;
  if (m.packing.enabled)
    measure += "  packing: {times: " + list(m.packing.times) +
               ", bin_height_d: " + num(m.packing.bin_height) + "}\n";
  if (m.pressure.enabled)
    measure += "  pressure: {segment_layers: " + num(m.pressure.segment_layers) +
               ", window: " + num(m.pressure.window) +
               ", profile_times: " + list(m.pressure.profile_times) +
               ", series_dt: " + num(m.pressure.series_dt) + "}\n";
  if (m.top.enabled) measure += "  top: {dt: " + num(m.top.dt) + "}\n";
  if (m.cracks.enabled)
    measure += "  cracks: {dt: " + num(m.cracks.dt) + ", bin_height_d: " +
               num(m.cracks.bin_height) + ", bond_gap_d: " +
               num(m.cracks.bond_gap) + ", min_gap_d: " + num(m.cracks.min_gap) + "}\n";
  if (m.energy.enabled) measure += "  energy: {dt: " + num(m.energy.dt) + "}\n";
  if (m.snapshots.enabled) measure += "  snapshots: {times: " + list(m.snapshots.times) + "}\n";
  // An absent `measure` means none; an empty mapping would read the same but says less.
  if (!measure.empty()) y += "measure:\n" + measure;
  return y;
}

}  // namespace fallens
