#include "fallens/run_io.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "sample_run_result.hpp"
#include "same_bits.hpp"

namespace fallens {
namespace {

namespace fs = std::filesystem;
using testing::full_sample_run;
using testing::minimal_sample_run;
using testing::sample_scene;
using testing::sample_scene_yaml;

// Bit for bit, so NaN equals NaN (a lost NaN or a -0.0 turned 0.0 shows).
bool same(double a, double b) { return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b); }

void expect_same(const std::vector<double>& a, const std::vector<double>& b,
                 const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_TRUE(same(a[i], b[i])) << what << "[" << i << "]: " << a[i] << " vs " << b[i];
}

void expect_same(const Table& a, const Table& b, const std::string& what) {
  EXPECT_EQ(a.rows, b.rows) << what;
  EXPECT_EQ(a.cols, b.cols) << what;
  expect_same(a.data, b.data, what);
}

#define EXPECT_SAME(a, b, field) EXPECT_TRUE(same((a).field, (b).field)) << #field
#define EXPECT_SAME_ARRAY(a, b, field) expect_same((a).field, (b).field, #field)

// Every field of RunResult: a field added there needs a line here.
void expect_equal(const RunResult& a, const RunResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_SAME(a, b, end_time);
  EXPECT_EQ(a.pair_collisions, b.pair_collisions);
  EXPECT_EQ(a.wall_collisions, b.wall_collisions);
  EXPECT_EQ(a.piston_collisions, b.piston_collisions);
  EXPECT_EQ(a.shell_crossings, b.shell_crossings);
  EXPECT_EQ(a.stale_events, b.stale_events);
  EXPECT_EQ(a.tc_collisions, b.tc_collisions);
  EXPECT_SAME(a, b, tc_fraction);
  EXPECT_SAME(a, b, max_overlap);
  EXPECT_SAME(a, b, energy_residual);
  EXPECT_SAME(a, b, v_rms_t0);
  EXPECT_SAME(a, b, v_rms_relaxed);
  EXPECT_SAME(a, b, wall_seconds);
  EXPECT_SAME(a, b, cpu_seconds);
  EXPECT_EQ(a.particles, b.particles);

  EXPECT_SAME_ARRAY(a, b, packing.times);
  EXPECT_SAME_ARRAY(a, b, packing.heights);
  EXPECT_SAME_ARRAY(a, b, packing.fraction);

  EXPECT_SAME_ARRAY(a, b, pressure.segment_bottoms);
  EXPECT_SAME(a, b, pressure.segment_height);
  EXPECT_SAME_ARRAY(a, b, pressure.profile_times);
  EXPECT_SAME(a, b, pressure.window);
  EXPECT_SAME_ARRAY(a, b, pressure.left_profile);
  EXPECT_SAME_ARRAY(a, b, pressure.right_profile);
  EXPECT_SAME(a, b, pressure.series_dt);
  EXPECT_SAME_ARRAY(a, b, pressure.left_series);
  EXPECT_SAME_ARRAY(a, b, pressure.right_series);
  EXPECT_SAME_ARRAY(a, b, pressure.total_series);

  EXPECT_SAME_ARRAY(a, b, top.t);
  EXPECT_SAME_ARRAY(a, b, top.h_top);
  EXPECT_SAME_ARRAY(a, b, top.h_bottom);
  EXPECT_SAME_ARRAY(a, b, top.h_cm);

  ASSERT_EQ(a.cracks.size(), b.cracks.size());
  for (size_t i = 0; i < a.cracks.size(); ++i) {
    SCOPED_TRACE("crack " + std::to_string(i));
    EXPECT_SAME(a.cracks[i], b.cracks[i], t_open);
    EXPECT_SAME(a.cracks[i], b.cracks[i], height);
    EXPECT_SAME(a.cracks[i], b.cracks[i], relative_height);
    EXPECT_SAME(a.cracks[i], b.cracks[i], mass_below);
    EXPECT_SAME(a.cracks[i], b.cracks[i], t_close);
    EXPECT_EQ(a.cracks[i].stable, b.cracks[i].stable);
    EXPECT_EQ(a.cracks[i].predicted_stable, b.cracks[i].predicted_stable);
    EXPECT_EQ(a.cracks[i].lasting, b.cracks[i].lasting);
    EXPECT_SAME_ARRAY(a.cracks[i], b.cracks[i], t);
    EXPECT_SAME_ARRAY(a.cracks[i], b.cracks[i], width);
  }

  EXPECT_SAME_ARRAY(a, b, blocks.t);
  EXPECT_SAME_ARRAY(a, b, blocks.gamma);
  EXPECT_SAME_ARRAY(a, b, blocks.product);
  EXPECT_SAME_ARRAY(a, b, blocks.product_residual);

  EXPECT_SAME_ARRAY(a, b, energy.t);
  EXPECT_SAME_ARRAY(a, b, energy.kinetic);
  EXPECT_SAME_ARRAY(a, b, energy.rotational);
  EXPECT_SAME_ARRAY(a, b, energy.potential);
  EXPECT_SAME_ARRAY(a, b, energy.dissipated);
  EXPECT_SAME(a, b, energy.max_residual);

  EXPECT_SAME_ARRAY(a, b, snapshots.times);
  ASSERT_EQ(a.snapshots.positions.size(), b.snapshots.positions.size());
  for (size_t k = 0; k < a.snapshots.positions.size(); ++k)
    expect_same(a.snapshots.positions[k], b.snapshots.positions[k],
                "snapshot " + std::to_string(k));

  EXPECT_SAME(a, b, fall.gamma);
  EXPECT_SAME(a, b, fall.gamma_stderr);
  EXPECT_SAME(a, b, fall.K_mu_w);
  EXPECT_SAME(a, b, fall.K_mu_w_stderr);
  EXPECT_SAME(a, b, fall.S0);
  EXPECT_SAME(a, b, fall.h0);
  EXPECT_SAME(a, b, fall.t_fit_end);
  EXPECT_EQ(a.fall.points, b.fall.points);
  EXPECT_SAME(a, b, fall.gamma_half);
  EXPECT_SAME(a, b, fall.rms_residual);
}

class RunIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("fallens-run-io-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> files() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    return names;
  }

  // runs.h5 holding `r` as runs/000000, with the sample scene.
  void write_sample_file(const RunResult& r) const {
    h5::File f = h5::File::create(path("runs.h5"));
    h5::Group g = f.root().create_group("runs/000000");
    write_run(g, r, sample_scene_yaml());
  }

  fs::path dir_;
};

TEST_F(RunIo, FullRunRoundTripsExactly) {
  const RunResult r = full_sample_run(sample_scene());
  write_sample_file(r);
  const h5::File f = h5::File::open_read(path("runs.h5"));
  const h5::Group g = f.root().open_group("runs/000000");
  expect_equal(read_run(g), r);
  EXPECT_EQ(read_scene_yaml(g), sample_scene_yaml());
  EXPECT_EQ(g.children(),
            (std::vector<std::string>{"blocks", "cracks", "energy", "packing", "pressure", "scene",
                                      "snapshots", "timing", "top"}));
}

// Each indicator under its own name, read raw as h5py and the tools read it: a round trip
// through the one visitor that writes and reads them cannot see two names swapped.
TEST_F(RunIo, IndicatorsAreStoredUnderTheirOwnNames) {
  const RunResult r = full_sample_run(sample_scene());
  write_sample_file(r);
  const h5::File f = h5::File::open_read(path("runs.h5"));
  const h5::Group g = f.root().open_group("runs/000000");
  EXPECT_EQ(g.attr_string("status"), r.status);
  EXPECT_EQ(g.attr_string("message"), r.message);
  const std::pair<const char*, int64_t> counts[] = {
      {"pair_collisions", r.pair_collisions}, {"wall_collisions", r.wall_collisions},
      {"piston_collisions", r.piston_collisions}, {"shell_crossings", r.shell_crossings},
      {"stale_events", r.stale_events}, {"tc_collisions", r.tc_collisions},
      {"particles", r.particles}, {"fall_points", r.fall.points}};
  for (const auto& [name, value] : counts) EXPECT_EQ(g.attr_int(name), value) << name;
  const std::pair<const char*, double> reals[] = {
      {"end_time", r.end_time}, {"tc_fraction", r.tc_fraction}, {"max_overlap", r.max_overlap},
      {"energy_residual", r.energy_residual}, {"v_rms_t0", r.v_rms_t0}, {"v_rms_relaxed", r.v_rms_relaxed},
      {"fall_gamma", r.fall.gamma}, {"fall_gamma_stderr", r.fall.gamma_stderr}, {"fall_K_mu_w", r.fall.K_mu_w},
      {"fall_K_mu_w_stderr", r.fall.K_mu_w_stderr}, {"fall_S0", r.fall.S0}, {"fall_h0", r.fall.h0},
      {"fall_t_fit_end", r.fall.t_fit_end}, {"fall_gamma_half", r.fall.gamma_half},
      {"fall_rms_residual", r.fall.rms_residual}};
  for (const auto& [name, value] : reals) EXPECT_TRUE(same_bits(g.attr_double(name), value)) << name;
  // Values that two fields share would hide a swap between them.
  std::set<double> distinct;
  for (const auto& [name, value] : reals) distinct.insert(value);
  for (const auto& [name, value] : counts) distinct.insert(static_cast<double>(value));
  EXPECT_EQ(distinct.size(), std::size(reals) + std::size(counts));
  const h5::Group timing = g.open_group("timing");
  EXPECT_EQ(timing.attr_double("wall_seconds"), r.wall_seconds);
  EXPECT_EQ(timing.attr_double("cpu_seconds"), r.cpu_seconds);
}

// A run file of fallens 0.2 has no cracks/mass_below: it still reads, with NaN there.
TEST_F(RunIo, ARunWithoutMassBelowReadsWithNaN) {
  const RunResult r = full_sample_run(sample_scene());
  write_sample_file(r);
  {
    h5::File f = h5::File::open_rw(path("runs.h5"));
    h5::Group cracks = f.root().open_group("runs/000000/cracks");
    cracks.remove("mass_below");
  }
  const h5::File f = h5::File::open_read(path("runs.h5"));
  const RunResult back = read_run(f.root().open_group("runs/000000"));
  ASSERT_EQ(back.cracks.size(), r.cracks.size());
  for (const Crack& c : back.cracks) EXPECT_TRUE(std::isnan(c.mass_below));
  EXPECT_EQ(back.cracks[0].relative_height, r.cracks[0].relative_height);
}

// A run file of fallens 0.4 has no fall_gamma_half / fall_rms_residual: it reads, with NaN.
TEST_F(RunIo, ARunWithoutTheFitWindowIndicatorsReadsWithNaN) {
  const RunResult r = full_sample_run(sample_scene());
  ASSERT_TRUE(std::isfinite(r.fall.gamma_half) && std::isfinite(r.fall.rms_residual));
  write_sample_file(r);
  {
    h5::File f = h5::File::open_rw(path("runs.h5"));
    const h5::Group run = f.root().open_group("runs/000000");
    ASSERT_GE(H5Adelete(run.raw_id(), "fall_gamma_half"), 0);
    ASSERT_GE(H5Adelete(run.raw_id(), "fall_rms_residual"), 0);
  }
  const h5::File f = h5::File::open_read(path("runs.h5"));
  const RunResult back = read_run(f.root().open_group("runs/000000"));
  EXPECT_TRUE(std::isnan(back.fall.gamma_half));
  EXPECT_TRUE(std::isnan(back.fall.rms_residual));
  EXPECT_EQ(back.fall.gamma, r.fall.gamma);
}

// The indicators and timing alone (what the ensemble's target needs) match the full read,
// without series.
TEST_F(RunIo, IndicatorsReadAloneMatchTheFullRun) {
  const RunResult r = full_sample_run(sample_scene());
  write_sample_file(r);
  const h5::File f = h5::File::open_read(path("runs.h5"));
  const RunResult i = read_run_indicators(f.root().open_group("runs/000000"));
  EXPECT_EQ(i.status, r.status);
  EXPECT_EQ(i.fall.gamma, r.fall.gamma);
  EXPECT_EQ(i.fall.K_mu_w, r.fall.K_mu_w);
  EXPECT_EQ(i.pair_collisions, r.pair_collisions);
  EXPECT_EQ(i.cpu_seconds, 12.25);  // what a run left out by a target cost
  EXPECT_EQ(i.wall_seconds, 12.5);
  EXPECT_FALSE(r.top.t.empty());
  EXPECT_TRUE(i.top.t.empty());
  EXPECT_TRUE(i.cracks.empty());
}

// Holds what the scene asked for and nothing it did not.
TEST_F(RunIo, MinimalRunHoldsOnlyTheAlwaysPresentParts) {
  const RunResult r = minimal_sample_run();
  {
    h5::File f = h5::File::create(path("run.h5"));
    h5::Group g = f.root().create_group("run");
    write_run(g, r, "name: minimal\n");
  }
  const h5::File f = h5::File::open_read(path("run.h5"));
  const h5::Group g = f.root().open_group("run");
  EXPECT_EQ(g.children(), (std::vector<std::string>{"scene", "timing"}));
  expect_equal(read_run(g), r);
  EXPECT_TRUE(std::isnan(g.attr_double("energy_residual")));
  EXPECT_EQ(g.attr_string("status"), "event_rate_runaway");
  EXPECT_EQ(g.attr_int("fall_points"), 0);
}

// Reproducibility comparisons skip timing/, so everything machine-dependent must be there and
// nowhere else.
TEST_F(RunIo, MachineDependentValuesLiveOnlyUnderTiming) {
  {
    h5::File f = h5::File::create(path("run.h5"));
    h5::Group g = f.root().create_group("run");
    write_run(g, minimal_sample_run(), "");
  }
  const h5::File f = h5::File::open_read(path("run.h5"));
  const h5::Group run = f.root().open_group("run");
  const h5::Group timing = run.open_group("timing");
  EXPECT_EQ(timing.attr_double("wall_seconds"), 12.5);
  EXPECT_EQ(timing.attr_double("cpu_seconds"), 12.25);
  EXPECT_FALSE(run.has_attr("wall_seconds"));
  EXPECT_FALSE(run.has_attr("cpu_seconds"));
  EXPECT_TRUE(timing.children().empty());
}

TEST_F(RunIo, MalformedResultsAreRejected) {
  h5::File f = h5::File::create(path("run.h5"));
  RunResult bad_crack = minimal_sample_run();
  bad_crack.cracks.resize(1);
  bad_crack.cracks[0].t = {0.01, 0.02};
  bad_crack.cracks[0].width = {0.0};
  h5::Group g1 = f.root().create_group("a");
  EXPECT_THROW(write_run(g1, bad_crack, ""), std::invalid_argument);

  RunResult bad_snapshot = full_sample_run(sample_scene());
  bad_snapshot.snapshots.positions[2].cols = 4;
  h5::Group g2 = f.root().create_group("b");
  EXPECT_THROW(write_run(g2, bad_snapshot, ""), std::invalid_argument);

  RunResult missing_snapshot = full_sample_run(sample_scene());
  missing_snapshot.snapshots.positions.pop_back();
  h5::Group g3 = f.root().create_group("c");
  EXPECT_THROW(write_run(g3, missing_snapshot, ""), std::invalid_argument);
}

TEST_F(RunIo, RunFileInfoDescribesTheInitialLattice) {
  const Scene scene = sample_scene();
  const RunFileInfo info = run_file_info(scene, "someone");
  EXPECT_EQ(info.author, "someone");
  EXPECT_EQ(info.width, scene.width);
  EXPECT_EQ(info.diameter, scene.particles.diameter);
  EXPECT_EQ(info.gravity, scene.gravity);
  // 20 triangular layers at spacing s: (20 - 1) s sqrt(3)/2 between the lowest and highest
  // centres, plus (s + d)/2 below and above them.
  const double d = scene.particles.diameter, s = scene.protocol.lattice_spacing * d;
  EXPECT_NEAR(info.height, 19.0 * s * std::sqrt(3.0) / 2.0 + 0.5 * (s + d), 1e-12);
}

// The H5MD attribute /h5md/version, read with the C API (the wrapper reads scalars only).
std::vector<int> h5md_version(const h5::Group& h5md) {
  const hid_t a = H5Aopen(h5md.raw_id(), "version", H5P_DEFAULT);
  if (a < 0) return {};
  const hid_t space = H5Aget_space(a);
  std::vector<int> v(static_cast<size_t>(H5Sget_simple_extent_npoints(space)));
  if (H5Aread(a, H5T_NATIVE_INT, v.data()) < 0) v.clear();
  H5Sclose(space);
  H5Aclose(a);
  return v;
}

TEST_F(RunIo, RunFileIsH5mdAndReadsBack) {
  const Scene scene = sample_scene();
  const RunResult r = full_sample_run(scene);
  const std::string file = path("run.h5");
  write_run_file(file, r, sample_scene_yaml(), run_file_info(scene, "fallens test suite"));

  EXPECT_TRUE(h5::is_valid_hdf5(file));
  EXPECT_EQ(files(), std::vector<std::string>{"run.h5"});  // no partial file left behind
  expect_equal(read_run_file(file), r);

  const h5::File f = h5::File::open_read(file);
  const h5::Group root = f.root();
  EXPECT_EQ(root.children(),
            (std::vector<std::string>{"h5md", "observables", "parameters", "particles", "run"}));
  const h5::Group h5md = root.open_group("h5md");
  EXPECT_EQ(h5md_version(h5md), (std::vector<int>{1, 1}));
  EXPECT_EQ(h5md.open_group("author").attr_string("name"), "fallens test suite");
  EXPECT_EQ(h5md.open_group("creator").attr_string("name"), "fallens");
  EXPECT_FALSE(h5md.open_group("creator").attr_string("version").empty());

  EXPECT_EQ(root.read_string("parameters/scene"), sample_scene_yaml());
  EXPECT_EQ(root.open_group("parameters").attr_double("gravity"), scene.gravity);
  const h5::Group box = root.open_group("particles/pile/box");
  EXPECT_EQ(box.attr_int("dimension"), 2);
  const auto edges = box.read_doubles("edges");
  ASSERT_EQ(edges.size(), 2u);
  EXPECT_EQ(edges[0], scene.width);
  EXPECT_GT(edges[1], 0.0);

  // The H5MD elements share the run group's datasets: same contents under both names.
  EXPECT_EQ(root.read_doubles("particles/pile/position/time"), r.snapshots.times);
  EXPECT_EQ(root.read_int64s("particles/pile/velocity/step"),
            (std::vector<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(root.read_matrix("particles/pile/spin/value").cols,
            static_cast<size_t>(r.particles));
  EXPECT_EQ(root.read_doubles("observables/h_top/value"), r.top.h_top);
  EXPECT_EQ(root.read_doubles("observables/h_bottom/time"), r.top.t);
  EXPECT_EQ(root.read_doubles("observables/kinetic_energy/value"), r.energy.kinetic);
  const auto pressure_t = root.read_doubles("observables/pressure_total/time");
  ASSERT_EQ(pressure_t.size(), r.pressure.total_series.size());
  EXPECT_DOUBLE_EQ(pressure_t.front(), r.pressure.series_dt);
}

TEST_F(RunIo, H5dumpReadsTheRunFile) {
  if (std::system("command -v h5dump > /dev/null 2>&1") != 0) GTEST_SKIP() << "no h5dump";
  const Scene scene = sample_scene();
  const std::string file = path("run.h5");
  write_run_file(file, full_sample_run(scene), sample_scene_yaml(), run_file_info(scene, "t"));
  EXPECT_EQ(std::system(("h5dump -H '" + file + "' > /dev/null 2>&1").c_str()), 0);
}

TEST_F(RunIo, MinimalRunFileHasNoParticleOrObservableData) {
  const std::string file = path("run.h5");
  write_run_file(file, minimal_sample_run(), "", run_file_info(sample_scene(), ""));
  expect_equal(read_run_file(file), minimal_sample_run());
  const h5::File f = h5::File::open_read(file);
  EXPECT_EQ(f.root().open_group("particles/pile").children(), std::vector<std::string>{"box"});
  EXPECT_FALSE(f.root().has("observables"));
  EXPECT_EQ(f.root().open_group("h5md/author").attr_string("name"), "");
}

TEST_F(RunIo, NonexistentDirectoryThrowsNamingThePathBeforeCreatingAnything) {
  const std::string file = (dir_ / "missing" / "run.h5").string();
  try {
    write_run_file(file, minimal_sample_run(), "", RunFileInfo{});
    FAIL() << "no exception";
  } catch (const h5::Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write output '" + file + "': directory '" + (dir_ / "missing").string() + "' does not exist");
  }
  EXPECT_TRUE(files().empty());
}

TEST_F(RunIo, FailedWriteLeavesNeitherFileNorPartial) {
  RunResult bad = full_sample_run(sample_scene());
  bad.snapshots.positions.back().rows -= 1;
  EXPECT_THROW(write_run_file(path("run.h5"), bad, "", RunFileInfo{}), std::invalid_argument);
  EXPECT_TRUE(files().empty());
}

}  // namespace
}  // namespace fallens
