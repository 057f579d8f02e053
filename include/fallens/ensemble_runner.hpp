#pragma once
// The ensemble engine: one MPI rank hands out independent runs of an EnsemblePlan, each with its
// scene, and gathers their results; every rank (rank 0 in a worker thread beside its MPI loop)
// simulates.
// Each finished run is checkpointed at once as its own HDF5 file in OUTPUT.d/, so a killed job
// loses only the runs in flight; the final file is assembled from the checkpoints by rank 0.
#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

#include "fallens/ensemble_plan.hpp"

namespace fallens {

// Exit codes shared by the CLI and the batch scripts.
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 2,        // bad input: YAML, geometry, unwritable output
  kExitRunsFailed = 3,   // some runs failed (the file holds them), or a merge lacks runs
  kExitInterrupted = 130,
  kExitTerminated = 143,
};
// The exit code of a run or ensemble stopped by `signal` (SIGINT or SIGTERM): 128 + the signal.
int exit_code_for_signal(int signal);

struct EnsembleOptions {
  std::string output;    // final HDF5 file
  bool resume = false;   // reuse checkpoints in OUTPUT.d/
  int shard = 0, shards = 1;
  bool progress_tty = false;  // a live progress line instead of one log line per run
};

// Only rank 0 reads and expands the ensemble; the other ranks learn here whether it has a plan
// (`error`: why not, "" if it has one). Returns kExitUsage on every rank, rank 0 having said
// why, or kExitOk on every rank.
int share_plan_verdict(const std::string& error, MPI_Comm comm);

// Rank 0: runs the plan (or its shard) on all ranks of `comm`, handing the others each run's
// scene; returns the process exit code, which every rank returns.
int run_ensemble(const EnsemblePlan& plan, const EnsembleOptions& options, MPI_Comm comm);

// The other ranks: simulate the runs rank 0 hands out, until it has no more; returns the exit
// code rank 0 returns. They read no ensemble file and hold no plan.
int serve_ensemble(MPI_Comm comm);

// Combines shard files of one ensemble into `output`, as if the ensemble had run unsharded.
// Returns kExitRunsFailed if some run failed or the shards lack runs (the file says complete = 0).
int merge_shards(const std::string& output, const std::vector<std::string>& shards);

}  // namespace fallens
