#pragma once
// Ensemble files: one base scene and what varies, expanded into a flat, reproducible list of
// runs (DESIGN 3). Every run's scene goes through the same parser and validation as a scene
// file, so an invalid swept value is reported like any other error: FILE:LINE: KEY: REASON.
//
// Schema (keys other than the base scene are optional):
//
//   name: wall-roughness            # default: the file name without its extension
//   scene_file: ../scenes/duran1996.yaml   # the base scene, relative to this file, or
//   # scene: {particles: {...}, ...}       # an inline scene mapping; exactly one of the two
//   set:                            # fixed changes to the base, by dotted scene key
//     protocol.t_end: 0.08
//   seeds: {count: 8, base: 100}    # seeds base .. base + count - 1 (base defaults to 1), or a
//                                   # list: [1, 5, 9]; none: one run per point, the base's seed
//   aspect_ratio:                   # S0 = h0 / L in [0.01, 1000], the first sweep dimension
//     values: [1, 2, 3.5, 5]
//     at: fixed_width               # or fixed_count
//   sweep:                          # further dimensions, in order
//     - key: contacts.mu_w          # any dotted scene key, exactly as in the scene schema
//       values: [0, 0.25, 0.5, 1.0] # scalars, or whole mappings and lists (key: walls)
//       labels: [...]               # optional: one name per value for labels and tables
//   combine: product                # product (default; the last dimension varies fastest)
//                                   # or zip (all dimensions equally long, taken together)
//   target_standard_error: {quantity: gamma, value: 0.01}   # for the ensemble engine
//   output: wall-roughness.h5       # default: NAME.h5
//
// Setting a key replaces its whole value and drops the other spellings of the same quantity
// (width_d replaces width, layers replaces count); a sweep value mapping replaces the mapping it
// lands on (key: walls with value {} gives uniform walls). Keys are set in the order: set, the
// sweeps as listed, the seed, and last the value aspect_ratio derives from the scene the others
// leave. A key that a later setting would wipe out (set walls.mu_w, then sweep walls; sweep
// width, then width_d) is an error, as is sweeping a key twice or a key aspect_ratio sets. The
// entries of `set` may not overlap at all (contacts and contacts.eps, width and width_d): a
// mapping's order would decide between them.
//
// Points are known by their labels (KEY=TEXT per dimension, TEXT a label or the value as YAML),
// so two points may not share one, and a label is one line. A seed range may not pass 2^64-1.
// A name that gives the default output NAME.h5 may not contain '/'.
//
// aspect_ratio at fixed_width: particles.layers = max(1, round(S0 L / row height)), row height
// s sqrt(3)/2 d (h0 = layers * row height, see scene.hpp). At fixed_count: width = n s d
// with the whole n >= 1 whose S0 = h0(n) / (n s d) is closest to the value (the lattice then
// fills its rows exactly, as in the paper's L = 20.2 d = 20 s).
//
// Runs: for each point (in order) and each seed, one run; index = point * seeds_per_point +
// seed_index. The seed sets protocol.seed (which also seeds random wall maps), so a run
// depends only on the file and its index, never on how many ranks run it.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fallens/scene.hpp"

namespace fallens {

struct PlannedRun {
  int64_t index = 0;
  int64_t point = 0;
  std::string label;  // e.g. "contacts.mu_w=0.5, seed=3"; the seed always comes last
  std::vector<std::pair<std::string, std::string>> values;  // (sweep key, value) per dimension
  uint64_t seed = 0;
  Scene scene;
  std::string scene_yaml;  // scene_to_yaml(scene): what the run stores to be reproduced alone
  double expected_cost = 0.0;  // ~ N (t_relax + t_end), for longest-first scheduling
};

struct StandardErrorTarget {
  std::string quantity;  // e.g. "gamma"
  double value = 0.0;    // > 0
};

struct EnsemblePlan {
  std::string name;
  std::string source;  // the ensemble file (or source name)
  std::string scene_file;  // the base scene's file as resolved, "" for an inline scene
  std::vector<PlannedRun> runs;
  int64_t points = 0;
  int64_t seeds_per_point = 0;
  std::vector<std::string> sweep_keys;  // one per dimension; "aspect_ratio" for that one
  std::optional<StandardErrorTarget> target;
  std::string output;     // NAME.h5 unless the file says otherwise
  std::string yaml_text;  // the ensemble file as read
  // What the ensemble computes, as "<16 hex digits>:<runs>": stable_hash64 of the fallens
  // version (whose physics made the results), the ensemble file and every run's scene (so an
  // edited base scene file is another ensemble). Checkpoints, outputs and shards of another
  // fingerprint are refused; the same on every machine and compiler.
  std::string fingerprint;
};

// Reads, expands and validates an ensemble file. Throws ConfigError.
[[nodiscard]] EnsemblePlan load_ensemble_file(const std::string& path);
// The same from text; a scene_file is looked up relative to `base_dir`.
[[nodiscard]] EnsemblePlan parse_ensemble_text(const std::string& text,
                                               const std::string& source_name,
                                               const std::string& base_dir);

// The run table: index, point, one column per sweep key, seed and N; the last line is exactly
// "total: N runs".
[[nodiscard]] std::string format_plan(const EnsemblePlan& plan);

// The run indices of shard `shard` of `shards` (index % shards == shard): a stable split that
// covers every index exactly once. Throws std::invalid_argument unless 0 <= shard < shards.
[[nodiscard]] std::vector<int64_t> shard_indices(int64_t total, int shard, int shards);

// An ensemble has `scene:` or `scene_file:` at its top level; a scene file has neither. Text
// that is not valid YAML is not an ensemble (reading it as a scene reports the error).
[[nodiscard]] bool is_ensemble_text(const std::string& yaml_text);
// The same for a file; an unreadable file is not an ensemble either.
[[nodiscard]] bool is_ensemble_file(const std::string& path);

}  // namespace fallens
