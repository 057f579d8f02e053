#pragma once
// Scene files: YAML in, one validated Scene out (DESIGN 4: config parsed once into plain
// structs). A scene file is read once, at the edge; nothing downstream sees YAML.
//
// Schema. Every key is optional; an absent key keeps the paper's value (Fig. 3b), listed here.
// Units: a plain key is SI (m, s, kg/m^3, m/s, m/s^2). A length `k` may instead be written
// `k_d` in units of the particle diameter d, and a height on the walls also `k_h0` in units of
// the initial pile height h0; give one spelling only.
//
//   name: duran1996               # default: the file name without its extension
//   particles:
//     diameter: 1.5e-3            # d, m, in [1e-6, 10]
//     density: 2700               # kg/m^3, in [1e-3, 1e6] (sets the mass unit only)
//     count: 1562                 # N >= 1; or `layers: 81`, whole lattice rows (not both)
//   width_d: 20.2                 # container width L (or `width:` in m), d < L <= 1e7 d; 20.2 d for
//                                 # whatever d when absent
//   gravity: 9.81                 # m/s^2, in [0, 1e4]
//   contacts:                     # paper II B 1: eps in [0, 1], mu >= 0, beta0 in [-1, 1]
//     eps: 0.99                   # particle-particle
//     mu: 0.5
//     beta0: 0.2
//     eps_w: 0.98                 # particle-wall, both lateral walls
//     mu_w: 1.0
//     beta0w: 0.2
//   walls:                        # optional maps; keys here apply to both walls
//     mu_w: 1.0                   # eps_w / mu_w / beta0w: the wall's base (over contacts.*)
//     random:                     # heterogeneous mu_w, piecewise constant
//       amplitude: 0.5            # mu_w = max(0, mean + amplitude (2u - 1)), u in [0, 1)
//       correlation_length_d: 5   # patch length
//       mean: 1.0                 # default: the wall's base mu_w
//       seed: 7                   # default: protocol.seed
//     segments:                   # [from, to) with their own coefficients
//       - {from_d: 0, to_d: 20, mu_w: 0.5}
//     strips:                     # engraved strips: centred on y_s, `width` high
//       - {y_s_h0: 0.25, width_d: 2, mu_w: 3.0}
//     left: {...}                 # per wall, the same keys; each replaces the shared one
//     right: {...}
//   piston: {eps: 1, mu: 0, beta0: -1}  # only used after t = 0 if remove_piston is false
//   protocol:
//     lattice_spacing_d: 1.01     # s in [d, 1000 d] (closer sites would overlap)
//     v0: 0.06                    # m/s, in [0, 1e3]: velocity components uniform in [-v0, v0]
//     t_relax: 0.05               # s, in [0, 1e4]
//     t_end: 0.1                  # s, in (0, 1e4]
//     remove_piston: true
//     v_rms_at_removal: 0         # m/s, >= 0; > 0 rescales all velocities at t = 0 to this rms
//     seed: 1                     # unsigned 64-bit integer
//   stability:
//     t_c: 1e-6                   # s, >= 0; TC model duration, 0 = off
//     overlap_tolerance_d: 1e-6   # > 0
//     max_rate_per_particle: 1e6  # > 0, events per particle per time unit (Scene::time_unit)
//     max_events: 0               # >= 0, 0 = no limit
//   measure: all                  # everything with its defaults, or a mapping in which a
//                                 # present entry (even `top: {}`) is on and an absent one off:
//     packing: {times: [0, 0.02, 0.04, 0.06, 0.08], bin_height_d: 2}
//     pressure: {segment_layers: 6, window: 0.01, profile_times: [0.02, 0.04, 0.06, 0.08],
//                series_dt: 1e-4}
//     top: {dt: 5e-4}
//     cracks: {dt: 1e-3, bin_height_d: 1, bond_gap_d: 0.2, min_gap_d: 1}
//     energy: {dt: 1e-3}
//     snapshots: {times: [0, 0.02, 0.04, 0.06, 0.08]}
//
// Geometry. Heights on the walls are measured from the piston top (y = 0, the frame of
// WallFrictionMap). h0 = layers * row height (a partly filled top row by its fill, scene.hpp),
// with row height s d sqrt(3)/2 (s d when odd rows do not fit: the particles then stack in
// columns). The walls a map may cover span from
// -(g t_end^2/2 + v0 t_end), as deep as a free particle can fall by t_end (0 if the piston
// stays), to h0 + 10 d; segments and strips must lie within it, random patches fill it. Random
// patch k covers [k l, (k+1) l) with l the correlation length, its u being
// philox_uniform(seed, kWallHeterogeneity, k as a two's-complement uint64, lane 0 left / 1
// right): a patch's value depends on its height alone, not on t_end or h0. Maps are painted in
// the order random, segments, strips; a later band wins where bands overlap.
//
// Measurement times scale with t_end so that the defaults are the paper's for t_end = 0.1 s:
// packing and snapshot times t_end * {0, 0.2, 0.4, 0.6, 0.8}, pressure profile times
// t_end * {0.2, 0.4, 0.6, 0.8} and window t_end / 10. Listed times must increase strictly and
// lie within [-t_relax, t_end]. segment_layers is >= 1 (a segment lower than a lattice row
// would hold one row's contacts or none). What the measurements would store is estimated from
// the scene before any run (the pressure series over every segment of wall_segments, the
// packing profiles over the wall span, ...), and more than 1e8 values in all is refused at the
// key that makes it large. particles.layers may give no more particles than count allows. A
// file holds one YAML document; values echoed in messages are cut after 60 characters, with
// bytes that are neither printable ASCII nor UTF-8 escaped.
//
// Errors are fallens::ConfigError, what() = "FILE:LINE: KEY: REASON".
#include <string>

#include "fallens/scene.hpp"

namespace fallens {

// Reads and validates a scene file. Throws ConfigError (a missing file is "PATH:0: file: ...").
[[nodiscard]] Scene load_scene_file(const std::string& path);
// The same from text; `source_name` stands for the file in error messages and the default name.
[[nodiscard]] Scene parse_scene_text(const std::string& yaml_text, const std::string& source_name);
// A scene file that parses back to an identical Scene: every value explicit, lengths in the
// unit the Scene stores, wall maps as the segments of their flattened bands.
[[nodiscard]] std::string scene_to_yaml(const Scene& scene);

// wall_span (scene.hpp) is the part of the walls a friction map may cover.

}  // namespace fallens
