#pragma once
// One run in HDF5: the run group (a single-run file's /run, an ensemble file's /runs/NNNNNN) and
// the single-run H5MD 1.1 file that `fallens run` writes. The layout is in README.md, "HDF5 layout".
//
// A run group holds what the scene asked for and nothing it did not: a measurement whose
// RunResult part is empty is not written, and reads back empty. Everything that depends on the
// machine (wall and CPU time) lives under the run group's timing/ and only there, so comparing
// two runs means comparing their groups without timing/ (tools/compare_runs.py).
#include <string>

#include "fallens/h5_file.hpp"
#include "fallens/run_result.hpp"
#include "fallens/scene.hpp"

namespace fallens {

// Writes r and the scene text into `group`, which should be empty. Throws h5::Error (from the
// wrapper, naming object and file) on any HDF5 failure, and if a snapshot is not an [N x 5] table
// with the same N as the others.
void write_run(h5::Group& group, const RunResult& r, const std::string& scene_yaml);
// Exact inverse of write_run: every field, bit for bit (NaN included).
RunResult read_run(const h5::Group& group);
// Only the status and scalar indicators (the run group's attributes, fall_gamma among them)
// and the timing (CPU seconds): what a reader that decides on runs, or counts their cost,
// needs, without their series.
RunResult read_run_indicators(const h5::Group& group);
std::string read_scene_yaml(const h5::Group& group);

// What a run file holds besides the RunResult: H5MD metadata and the geometry a reader needs to
// draw the pile. run_file_info() fills it from the scene.
struct RunFileInfo {
  std::string author = "unknown";  // /h5md/author name: the person responsible for the run
  double width = 0.0;     // m, L: the box edge along x
  double height = 0.0;    // m, box edge along y: top of the initial lattice (a placeholder, the
                          // box is open upwards and the pile falls below y = 0)
  double diameter = 0.0;  // m, particle diameter
  double gravity = 0.0;   // m/s^2, for the continuum curve h_top(0) - Gamma g t^2 / 2
};
RunFileInfo run_file_info(const Scene& scene, std::string author);

// An H5MD 1.1 file at `path` with the run group at /run, written under a temporary name and
// renamed when complete (h5::AtomicFile): a run killed while writing never leaves a file that
// looks whole under `path`. Throws h5::Error naming `path` before creating anything if its
// directory does not exist or is not writable.
void write_run_file(const std::string& path, const RunResult& r, const std::string& scene_yaml,
                    const RunFileInfo& info);
RunResult read_run_file(const std::string& path);

}  // namespace fallens
