#include "fallens/run_io.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "fallens/initial_state.hpp"
#include "h5_handle.hpp"

#ifndef FALLENS_VERSION
#error "FALLENS_VERSION (the version in /h5md/creator) is defined by cmake/run_io.cmake"
#endif

namespace fallens {
namespace {

// ------------------------------------------------------------------- field-by-field parts
//
// Each part of a RunResult is described once, by a function naming its fields to a visitor.
// Writing, reading and "is anything there" are three visitors over that one description, so a
// field added to a part is added in one place and cannot be written without being read back.
// Vectors and tables become datasets; scalars become attributes of the part's group.

class Writer {
 public:
  explicit Writer(h5::Group& g) : g_(g) {}
  void vec(const char* name, const std::vector<double>& v) { g_.write(name, v); }
  void table(const char* name, const Table& t) { g_.write_matrix(name, t.data, t.rows, t.cols); }
  void real(const char* name, double x) { g_.set_attr(name, x); }
  void later_real(const char* name, double x) { g_.set_attr(name, x); }
  void count(const char* name, int64_t n) { g_.set_attr(name, n); }
  void text(const char* name, const std::string& s) { g_.set_attr(name, s); }

 private:
  h5::Group& g_;
};

class Reader {
 public:
  explicit Reader(const h5::Group& g) : g_(g) {}
  void vec(const char* name, std::vector<double>& v) { v = g_.read_doubles(name); }
  void table(const char* name, Table& t) {
    h5::Group::Matrix m = g_.read_matrix(name);
    t.rows = m.rows;
    t.cols = m.cols;
    t.data = std::move(m.data);
  }
  void real(const char* name, double& x) { x = g_.attr_double(name); }
  // An indicator added after the first files were written: NaN in those.
  void later_real(const char* name, double& x) { x = g_.attr_double_or_nan(name); }
  template <std::integral T>
  void count(const char* name, T& n) {
    const int64_t v = g_.attr_int(name);
    if (!std::in_range<T>(v))
      throw h5::Error("h5: attribute '" + std::string(name) + "' of '" + g_.path() + "' in '" +
                      g_.file_path() + "' is " + std::to_string(v) + ", out of range");
    n = static_cast<T>(v);
  }
  void text(const char* name, std::string& s) { s = g_.attr_string(name); }

 private:
  const h5::Group& g_;
};

// A part is present when any of its arrays holds data: an observer the scene did not ask for
// leaves all of them empty. Scalars alone do not count (a default is not a measurement).
struct Presence {
  bool any = false;
  void vec(const char*, const std::vector<double>& v) { any = any || !v.empty(); }
  void table(const char*, const Table& t) { any = any || !t.empty(); }
  void real(const char*, double) {}
};

// P is the part's type, const when writing.
template <class P, class T>
concept PartOf = std::same_as<std::remove_const_t<P>, T>;

template <class Io, PartOf<PackingResult> P>
void fields(Io& io, P& p) {
  io.vec("times", p.times);
  io.vec("heights", p.heights);
  io.table("fraction", p.fraction);
}

template <class Io, PartOf<PressureResult> P>
void fields(Io& io, P& p) {
  io.vec("segment_bottoms", p.segment_bottoms);
  io.real("segment_height", p.segment_height);
  io.vec("profile_times", p.profile_times);
  io.real("window", p.window);
  io.table("left_profile", p.left_profile);
  io.table("right_profile", p.right_profile);
  io.real("series_dt", p.series_dt);
  io.table("left_series", p.left_series);
  io.table("right_series", p.right_series);
  io.vec("total_series", p.total_series);
}

template <class Io, PartOf<TopResult> P>
void fields(Io& io, P& p) {
  io.vec("t", p.t);
  io.vec("h_top", p.h_top);
  io.vec("h_bottom", p.h_bottom);
  io.vec("h_cm", p.h_cm);
  io.vec("v_cm", p.v_cm);
}

template <class Io, PartOf<BlockAccelerations> P>
void fields(Io& io, P& p) {
  io.vec("t", p.t);
  io.table("gamma", p.gamma);
  io.vec("product", p.product);
  io.vec("product_residual", p.product_residual);
}

template <class Io, PartOf<EnergyResult> P>
void fields(Io& io, P& p) {
  io.vec("t", p.t);
  io.vec("kinetic", p.kinetic);
  io.vec("rotational", p.rotational);
  io.vec("potential", p.potential);
  io.vec("dissipated", p.dissipated);
  io.real("max_residual", p.max_residual);
}

// The measurements stored field by field, each in the subgroup of its name. Cracks and snapshots
// need a layout of their own (below).
template <class R, class F>
void plain_parts(R& r, F&& part) {
  part("packing", r.packing);
  part("pressure", r.pressure);
  part("top", r.top);
  part("blocks", r.blocks);
  part("energy", r.energy);
}

template <class P>
bool present(const P& p) {
  Presence seen;
  fields(seen, p);
  return seen.any;
}

// Status and scalar indicators, always written, as attributes of the run group.
template <class Io, PartOf<RunResult> R>
void indicators(Io& io, R& r) {
  io.text("status", r.status);
  io.text("message", r.message);
  io.real("end_time", r.end_time);
  io.count("pair_collisions", r.pair_collisions);
  io.count("wall_collisions", r.wall_collisions);
  io.count("piston_collisions", r.piston_collisions);
  io.count("shell_crossings", r.shell_crossings);
  io.count("stale_events", r.stale_events);
  io.count("tc_collisions", r.tc_collisions);
  io.real("tc_fraction", r.tc_fraction);
  io.real("max_overlap", r.max_overlap);
  io.real("energy_residual", r.energy_residual);
  io.real("v_rms_t0", r.v_rms_t0);
  io.real("v_rms_relaxed", r.v_rms_relaxed);
  io.count("particles", r.particles);
  io.real("fall_gamma", r.fall.gamma);
  io.real("fall_gamma_stderr", r.fall.gamma_stderr);
  io.real("fall_K_mu_w", r.fall.K_mu_w);
  io.real("fall_K_mu_w_stderr", r.fall.K_mu_w_stderr);
  io.real("fall_S0", r.fall.S0);
  io.real("fall_h0", r.fall.h0);
  io.real("fall_t_fit_end", r.fall.t_fit_end);
  io.count("fall_points", r.fall.points);
  io.later_real("fall_gamma_half", r.fall.gamma_half);
  io.later_real("fall_rms_residual", r.fall.rms_residual);
}

// Machine-dependent values: the only thing two runs of one scene and seed may differ in.
template <class Io, PartOf<RunResult> R>
void timing(Io& io, R& r) {
  io.real("wall_seconds", r.wall_seconds);
  io.real("cpu_seconds", r.cpu_seconds);
}

[[noreturn]] void bad_layout(const h5::Group& g, const std::string& what) {
  throw h5::Error("h5: unexpected layout of '" + g.path() + "' in '" + g.file_path() + "': " +
                  what);
}

// ------------------------------------------------------------------- HDF5 beyond the wrapper
//
// The wrapper covers the run group; H5MD also needs rank-3 datasets, array and fixed-length
// string attributes, and hard links. These use the HDF5 C API on the wrapper's ids.

using Hid = h5::Handle;

// HDF5's reason is read first: naming the object (H5Iget_name) is an HDF5 call, which clears
// the error stack, so `what` is built after it.
template <class What>
[[noreturn]] void fail(const h5::Group& g, What&& what) {
  const std::string reason = h5::last_error_reason();
  throw h5::Error("h5: cannot " + what() + " in '" + g.file_path() + "'" + (reason.empty() ? "" : ": " + reason));
}

std::string below(const h5::Group& g, const std::string& name) {
  const std::string base = g.path();
  return base == "/" ? "/" + name : base + "/" + name;
}

using Dims3 = std::array<hsize_t, 3>;

void write_rank3(h5::Group& g, const std::string& name, const std::vector<double>& data,
                 const Dims3& dims) {
  Hid space(H5Screate_simple(3, dims.data(), nullptr), H5Sclose);
  Hid d(H5Dcreate2(g.raw_id(), name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                   H5P_DEFAULT, H5P_DEFAULT),
        H5Dclose);
  if (!space || !d) fail(g, [&] { return "create dataset '" + below(g, name) + "'"; });
  if (!data.empty() &&
      H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    fail(g, [&] { return "write dataset '" + below(g, name) + "'"; });
}

std::vector<double> read_rank3(const h5::Group& g, const std::string& name, Dims3& dims) {
  Hid d(H5Dopen2(g.raw_id(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) fail(g, [&] { return "open dataset '" + below(g, name) + "'"; });
  Hid space(H5Dget_space(d.get()), H5Sclose);
  Hid type(H5Dget_type(d.get()), H5Tclose);
  if (H5Sget_simple_extent_ndims(space.get()) != 3 || H5Tget_class(type.get()) != H5T_FLOAT)
    bad_layout(g, "'" + name + "' is not a rank-3 float dataset");
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  std::vector<double> out(dims[0] * dims[1] * dims[2]);
  if (!out.empty() &&
      H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(g, [&] { return "read dataset '" + below(g, name) + "'"; });
  return out;
}

void put_attr(const h5::Group& g, const std::string& name, hid_t file_type, hid_t mem_type,
              hid_t space, const void* data) {
  Hid a(H5Acreate2(g.raw_id(), name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose);
  if (!a || H5Awrite(a.get(), mem_type, data) < 0)
    fail(g, [&] { return "write attribute '" + name + "' of '" + g.path() + "'"; });
}

void int_array_attr(const h5::Group& g, const std::string& name, const std::vector<int>& v) {
  const hsize_t n = v.size();
  Hid space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  put_attr(g, name, H5T_STD_I32LE, H5T_NATIVE_INT, space.get(), v.data());
}

// H5MD 1.1 asks for fixed-length strings in its metadata and box attributes; the wrapper writes
// variable-length ones. A scalar attribute if `array` is false, else one of rank 1.
void fixed_string_attr(const h5::Group& g, const std::string& name,
                       const std::vector<std::string>& values, bool array) {
  size_t width = 1;  // room for the terminator, also of an empty string
  for (const auto& s : values) width = std::max(width, s.size() + 1);
  std::string packed(width * values.size(), '\0');
  for (size_t i = 0; i < values.size(); ++i) values[i].copy(packed.data() + i * width, width - 1);
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!type || H5Tset_size(type.get(), width) < 0 ||
      H5Tset_strpad(type.get(), H5T_STR_NULLTERM) < 0 ||
      H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0)
    fail(g, [&] { return "make a string type for attribute '" + name + "'"; });
  const hsize_t n = values.size();
  Hid space(array ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_SCALAR), H5Sclose);
  put_attr(g, name, type.get(), type.get(), space.get(), packed.data());
}

// Another name for an existing object (both absolute paths): the H5MD view of the file shares
// the run group's datasets instead of storing them twice.
void hard_link(h5::Group& root, const std::string& target, const std::string& link) {
  Hid lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  if (!lcpl || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0 ||
      H5Lcreate_hard(root.raw_id(), target.c_str(), root.raw_id(), link.c_str(), lcpl.get(),
                     H5P_DEFAULT) < 0)
    fail(root, [&] { return "link '" + link + "' to '" + target + "'"; });
}

// ------------------------------------------------------------------- cracks

// One row per crack as one column dataset per field (h5py reads each as an array), and the width
// series of all cracks concatenated in crack order: crack i's samples are
// [series_start[i], series_start[i + 1]) of series_t and series_width.
void write_cracks(h5::Group& run, const std::vector<Crack>& cracks) {
  std::vector<double> t_open, height, relative_height, mass_below, t_close, series_t, series_width;
  std::vector<int64_t> stable, predicted_stable, lasting, series_start{0};
  for (size_t i = 0; i < cracks.size(); ++i) {
    const Crack& c = cracks[i];
    if (c.t.size() != c.width.size())
      throw std::invalid_argument("crack " + std::to_string(i) + " has " +
                                  std::to_string(c.t.size()) + " times but " +
                                  std::to_string(c.width.size()) + " widths");
    t_open.push_back(c.t_open);
    height.push_back(c.height);
    relative_height.push_back(c.relative_height);
    mass_below.push_back(c.mass_below);
    t_close.push_back(c.t_close);
    stable.push_back(c.stable ? 1 : 0);
    predicted_stable.push_back(c.predicted_stable ? 1 : 0);
    lasting.push_back(c.lasting ? 1 : 0);
    series_t.insert(series_t.end(), c.t.begin(), c.t.end());
    series_width.insert(series_width.end(), c.width.begin(), c.width.end());
    series_start.push_back(static_cast<int64_t>(series_t.size()));
  }
  h5::Group g = run.create_group("cracks");
  g.write("t_open", t_open);
  g.write("height", height);
  g.write("relative_height", relative_height);
  g.write("mass_below", mass_below);
  g.write("t_close", t_close);
  g.write("stable", stable);
  g.write("predicted_stable", predicted_stable);
  g.write("lasting", lasting);
  g.write("series_start", series_start);
  g.write("series_t", series_t);
  g.write("series_width", series_width);
}

std::vector<Crack> read_cracks(const h5::Group& g) {
  const auto t_open = g.read_doubles("t_open"), height = g.read_doubles("height");
  const auto relative_height = g.read_doubles("relative_height");
  // Files of fallens 0.2 have no mass_below: NaN, and their predicted_stable used the height.
  const auto mass_below = g.has("mass_below") ? g.read_doubles("mass_below")
                                              : std::vector<double>(t_open.size(), std::nan(""));
  const auto t_close = g.read_doubles("t_close");
  const auto stable = g.read_int64s("stable"), start = g.read_int64s("series_start");
  const auto predicted_stable = g.read_int64s("predicted_stable");
  const auto lasting = g.read_int64s("lasting");
  const auto series_t = g.read_doubles("series_t"), series_width = g.read_doubles("series_width");
  const size_t n = t_open.size();
  if (height.size() != n || relative_height.size() != n || mass_below.size() != n || t_close.size() != n ||
      stable.size() != n || predicted_stable.size() != n || lasting.size() != n || start.size() != n + 1 ||
      series_t.size() != series_width.size())
    bad_layout(g, "crack columns of different lengths");
  std::vector<Crack> cracks(n);
  for (size_t i = 0; i < n; ++i) {
    const int64_t lo = start[i], hi = start[i + 1];
    if (lo < 0 || hi < lo || static_cast<size_t>(hi) > series_t.size())
      bad_layout(g, "series_start is not an ascending index into series_t");
    Crack& c = cracks[i];
    c.t_open = t_open[i];
    c.height = height[i];
    c.relative_height = relative_height[i];
    c.mass_below = mass_below[i];
    c.t_close = t_close[i];
    c.stable = stable[i] != 0;
    c.predicted_stable = predicted_stable[i] != 0;
    c.lasting = lasting[i] != 0;
    c.t.assign(series_t.begin() + lo, series_t.begin() + hi);
    c.width.assign(series_width.begin() + lo, series_width.begin() + hi);
  }
  return cracks;
}

// ------------------------------------------------------------------- snapshots

// Columns of a snapshot table.
enum SnapshotColumn : size_t { kX, kY, kVx, kVy, kW, kSnapshotColumns };

// H5MD's particle layout: time [S], position and velocity [S][N][2], spin [S][N], so that the
// file's /particles elements can be hard links to these datasets.
void write_snapshots(h5::Group& run, const Snapshots& s) {
  const size_t samples = s.times.size();
  if (s.positions.size() != samples)
    throw std::invalid_argument(std::to_string(samples) + " snapshot times but " +
                                std::to_string(s.positions.size()) + " snapshots");
  const size_t n = samples > 0 ? s.positions.front().rows : 0;
  std::vector<double> position, velocity, spin;
  position.reserve(samples * n * 2);
  velocity.reserve(samples * n * 2);
  spin.reserve(samples * n);
  for (size_t k = 0; k < samples; ++k) {
    const Table& p = s.positions[k];
    if (p.rows != n || p.cols != kSnapshotColumns || p.data.size() != n * kSnapshotColumns)
      throw std::invalid_argument("snapshot " + std::to_string(k) + " is " +
                                  std::to_string(p.rows) + " x " + std::to_string(p.cols) +
                                  ", expected " + std::to_string(n) + " x 5 (x, y, vx, vy, w)");
    for (size_t i = 0; i < n; ++i) {
      position.insert(position.end(), {p.at(i, kX), p.at(i, kY)});
      velocity.insert(velocity.end(), {p.at(i, kVx), p.at(i, kVy)});
      spin.push_back(p.at(i, kW));
    }
  }
  h5::Group g = run.create_group("snapshots");
  g.write("time", s.times);
  write_rank3(g, "position", position, {samples, n, 2});
  write_rank3(g, "velocity", velocity, {samples, n, 2});
  g.write_matrix("spin", spin, samples, n);
}

Snapshots read_snapshots(const h5::Group& g) {
  Snapshots s;
  s.times = g.read_doubles("time");
  Dims3 pd{}, vd{};
  const auto position = read_rank3(g, "position", pd);
  const auto velocity = read_rank3(g, "velocity", vd);
  const h5::Group::Matrix spin = g.read_matrix("spin");
  const size_t samples = s.times.size(), n = pd[1];
  if (pd != vd || pd[0] != samples || pd[2] != 2 || spin.rows != samples || spin.cols != n)
    bad_layout(g, "time, position, velocity and spin disagree in shape");
  s.positions.resize(samples);
  for (size_t k = 0; k < samples; ++k) {
    Table& p = s.positions[k];
    p.rows = n;
    p.cols = kSnapshotColumns;
    p.data.resize(n * kSnapshotColumns);
    for (size_t i = 0; i < n; ++i) {
      const size_t at = (k * n + i) * 2;
      double* row = &p.data[i * kSnapshotColumns];
      row[kX] = position[at];
      row[kY] = position[at + 1];
      row[kVx] = velocity[at];
      row[kVy] = velocity[at + 1];
      row[kW] = spin.data[k * n + i];
    }
  }
  return s;
}

bool present(const Snapshots& s) { return !s.times.empty() || !s.positions.empty(); }

// ------------------------------------------------------------------- the H5MD view

// One time axis shared by several H5MD elements. H5MD wants an integer step per sample; an
// event-driven run has no integration step, so step is the sample index. The first element on
// the axis stores it, the others link to it.
struct TimeAxis {
  std::string time;  // absolute path of the time dataset
  size_t samples = 0;
  std::string step = {};  // absolute path of the step dataset, once written
};

// A time-dependent element at `path` whose time and value are existing datasets. Written only if
// value has one entry per sample, which H5MD requires; /run holds the data either way.
void element(h5::Group& root, const std::string& path, TimeAxis& axis, const std::string& value,
             size_t value_samples) {
  if (value_samples != axis.samples || axis.samples == 0) return;
  if (axis.step.empty()) {
    std::vector<int64_t> step(axis.samples);
    for (size_t k = 0; k < step.size(); ++k) step[k] = static_cast<int64_t>(k);
    root.write(path + "/step", step);
    axis.step = path + "/step";
  } else {
    hard_link(root, axis.step, path + "/step");
  }
  if (axis.time != path + "/time") hard_link(root, axis.time, path + "/time");
  hard_link(root, value, path + "/value");
}

void write_h5md_metadata(h5::Group& root, const std::string& author) {
  h5::Group h5md = root.create_group("h5md");
  int_array_attr(h5md, "version", {1, 1});
  fixed_string_attr(h5md.create_group("author"), "name", {author}, false);
  const h5::Group creator = h5md.create_group("creator");
  fixed_string_attr(creator, "name", {"fallens"}, false);
  fixed_string_attr(creator, "version", {FALLENS_VERSION}, false);
}

void write_particles(h5::Group& root, const RunResult& r, const RunFileInfo& info) {
  h5::Group box = root.create_group("particles/pile/box");
  box.set_attr("dimension", 2);
  // Walls and the open top are no periodic images: "none" in H5MD's terms, edges a placeholder.
  fixed_string_attr(box, "boundary", {"none", "none"}, true);
  box.write("edges", std::vector<double>{info.width, info.height});
  if (!present(r.snapshots)) return;
  TimeAxis axis{"/run/snapshots/time", r.snapshots.times.size()};
  element(root, "/particles/pile/position", axis, "/run/snapshots/position", axis.samples);
  element(root, "/particles/pile/velocity", axis, "/run/snapshots/velocity", axis.samples);
  element(root, "/particles/pile/spin", axis, "/run/snapshots/spin", axis.samples);
}

void write_observables(h5::Group& root, const RunResult& r) {
  if (present(r.top)) {
    TimeAxis axis{"/run/top/t", r.top.t.size()};
    element(root, "/observables/h_top", axis, "/run/top/h_top", r.top.h_top.size());
    element(root, "/observables/h_bottom", axis, "/run/top/h_bottom", r.top.h_bottom.size());
  }
  const PressureResult& p = r.pressure;
  if (present(p) && !p.total_series.empty() && p.series_dt > 0.0) {
    // The run group stores the series by its spacing; H5MD wants explicit times. Sample k covers
    // [k dt, (k + 1) dt) from t = 0 and is dated by its end, like the profiles' windows.
    std::vector<double> t(p.total_series.size());
    for (size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k + 1) * p.series_dt;
    root.write("/observables/pressure_total/time", t);
    TimeAxis axis{"/observables/pressure_total/time", t.size()};
    element(root, "/observables/pressure_total", axis, "/run/pressure/total_series", t.size());
  }
  if (present(r.energy)) {
    const EnergyResult& e = r.energy;
    TimeAxis axis{"/run/energy/t", e.t.size()};
    element(root, "/observables/kinetic_energy", axis, "/run/energy/kinetic", e.kinetic.size());
    element(root, "/observables/rotational_energy", axis, "/run/energy/rotational",
            e.rotational.size());
    element(root, "/observables/potential_energy", axis, "/run/energy/potential",
            e.potential.size());
    element(root, "/observables/dissipated_energy", axis, "/run/energy/dissipated",
            e.dissipated.size());
  }
}

}  // namespace

// ------------------------------------------------------------------- public API

void write_run(h5::Group& group, const RunResult& r, const std::string& scene_yaml) {
  Writer w(group);
  indicators(w, r);
  group.write_string("scene", scene_yaml);
  h5::Group timing_group = group.create_group("timing");
  Writer tw(timing_group);
  timing(tw, r);
  plain_parts(r, [&](const char* name, const auto& part) {
    if (!present(part)) return;
    h5::Group g = group.create_group(name);
    Writer pw(g);
    fields(pw, part);
  });
  if (!r.cracks.empty()) write_cracks(group, r.cracks);
  if (present(r.snapshots)) write_snapshots(group, r.snapshots);
}

RunResult read_run(const h5::Group& group) {
  RunResult r;
  Reader rd(group);
  indicators(rd, r);
  const h5::Group timing_group = group.open_group("timing");
  Reader tr(timing_group);
  timing(tr, r);
  plain_parts(r, [&](const char* name, auto& part) {
    if (!group.has(name)) return;
    const h5::Group g = group.open_group(name);
    Reader pr(g);
    fields(pr, part);
  });
  if (group.has("cracks")) r.cracks = read_cracks(group.open_group("cracks"));
  if (group.has("snapshots")) r.snapshots = read_snapshots(group.open_group("snapshots"));
  return r;
}

RunResult read_run_indicators(const h5::Group& group) {
  RunResult r;
  Reader rd(group);
  indicators(rd, r);
  const h5::Group timing_group = group.open_group("timing");
  Reader tr(timing_group);
  timing(tr, r);
  return r;
}

std::string read_scene_yaml(const h5::Group& group) { return group.read_string("scene"); }

RunFileInfo run_file_info(const Scene& scene, std::string author) {
  RunFileInfo info;
  info.author = std::move(author);
  info.width = scene.width;
  info.diameter = scene.particles.diameter;
  info.gravity = scene.gravity;
  // The lattice the run starts from, so the box height is exactly where its top row ends.
  const ParticleArrays initial = build_initial_state(scene);
  if (initial.size() > 0)
    info.height = *std::max_element(initial.y.begin(), initial.y.end()) + scene.radius();
  return info;
}

void write_run_file(const std::string& path, const RunResult& r, const std::string& scene_yaml,
                    const RunFileInfo& info) {
  h5::AtomicFile out(path);
  {
    h5::Group root = out.file().root();
    write_h5md_metadata(root, info.author);
    h5::Group run = root.create_group("run");
    write_run(run, r, scene_yaml);
    // H5MD leaves /parameters to the application: the scene (the run group's own dataset under a
    // second name) and what a plotter needs that the scene text would otherwise have to tell.
    h5::Group parameters = root.create_group("parameters");
    parameters.set_attr("diameter", info.diameter);
    parameters.set_attr("gravity", info.gravity);
    hard_link(root, "/run/scene", "/parameters/scene");
    write_particles(root, r, info);
    write_observables(root, r);
  }
  out.commit();
}

RunResult read_run_file(const std::string& path) {
  const h5::File f = h5::File::open_read(path);
  return read_run(f.root().open_group("run"));
}

}  // namespace fallens
