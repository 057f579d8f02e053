#pragma once
// One run of a scene: build the initial lattice, run the engine through relaxation and fall with
// the observers the scene's MeasurementSpec enables (and no others), and gather a RunResult.
// Numerical trouble never throws: a watchdog stop is a status, an exception is status
// "exception" with its message, and whatever was measured up to then is kept.
#include <cstdint>
#include <functional>

#include "fallens/run_result.hpp"
#include "fallens/scene.hpp"

namespace fallens {

struct RunProgress {
  double time = 0.0;                  // s, simulated time reached
  double t_start = 0.0, t_end = 0.0;  // s, -t_relax and t_end
  int64_t collisions = 0;             // so far
  double wall_seconds = 0.0;          // so far
};

struct RunOptions {
  // Called after each 1% of simulated time [t_start, t_end]. The run then advances in 100
  // steps, which changes nothing in the result (events are processed in the same order).
  std::function<void(const RunProgress&)> progress;
  // Asked by the engine every few ms (once per watchdog block of at most 2^14 events): true
  // ends the run there, between two events, with status "interrupted", keeping what was
  // measured up to then, e.g. when the user presses Ctrl-C.
  std::function<bool()> stop_requested;
};

RunResult run_scene(const Scene& scene, const RunOptions& options = {});

}  // namespace fallens
