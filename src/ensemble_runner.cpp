#include "fallens/ensemble_runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>

#include "fallens/background_writer.hpp"
#include "fallens/ensemble_summary.hpp"
#include "fallens/file_seal.hpp"
#include "fallens/h5_file.hpp"
#include "fallens/run.hpp"
#include "fallens/run_io.hpp"
#include "fallens/scene_yaml.hpp"
#include "fallens/signal_disposition.hpp"
#include "fallens/summary_io.hpp"

namespace fs = std::filesystem;

namespace fallens {
namespace {

// Message tags between rank 0 and the workers.
enum Tag : int { kRequest = 1, kAssign = 2, kResult = 3 };
constexpr int64_t kStop = -1;

// Debian's HDF5 is not thread-safe: rank 0's worker thread and its MPI loop take turns.
std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

std::atomic<int> g_signal{0};
extern "C" void on_stop_signal(int sig) { g_signal.store(sig); }

std::string run_name(int64_t index) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(index));
  return buf;
}

// One finished run as the bytes of a complete HDF5 file holding /runs/NNNNNN.
struct RunImage {
  int64_t index = 0;
  std::string status;
  double cpu_seconds = 0.0;
  double gamma = 0.0, K_mu_w = 0.0;  // the headline quantities, for target_standard_error
  std::vector<unsigned char> bytes;
  // The checkpoint's seal (file_seal.hpp), made where the image is, so that rank 0's loop, which
  // every run passes through, does not read each image once more.
  std::string seal;
};

// What a rank gets to simulate a run: its identity and its canonical scene, not an index into
// the plan. A worker then needs neither the ensemble's files nor the plan, which every rank
// used to expand and hold (10^5 runs of the paper's scene: 12 s and 317 MB on each rank). Every
// run, rank 0's own too, is simulated from this text, which is also what the run's file stores:
// a run's result cannot depend on the rank that ran it. Reading it costs about 0.4 ms a run.
struct AssignedRun {
  int64_t index = 0, point = 0;
  uint64_t seed = 0;
  std::string label, scene_yaml;
};

AssignedRun assigned(const PlannedRun& run) { return {run.index, run.point, run.seed, run.label, run.scene_yaml}; }

// An assignment message: index, point, seed, the label's length, the label, then the scene.
std::vector<char> assignment_message(const AssignedRun& run) {
  const uint64_t label_size = run.label.size();
  std::vector<char> out(4 * sizeof(uint64_t) + run.label.size() + run.scene_yaml.size());
  char* at = out.data();
  for (const uint64_t field : {static_cast<uint64_t>(run.index), static_cast<uint64_t>(run.point), run.seed, label_size}) {
    std::memcpy(at, &field, sizeof field);
    at += sizeof field;
  }
  std::memcpy(at, run.label.data(), run.label.size());
  std::memcpy(at + run.label.size(), run.scene_yaml.data(), run.scene_yaml.size());
  return out;
}

AssignedRun assigned_run(const std::vector<char>& message) {
  uint64_t fields[4];
  std::memcpy(fields, message.data(), sizeof fields);
  const char* text = message.data() + sizeof fields;
  const size_t text_size = message.size() - sizeof fields;
  return {static_cast<int64_t>(fields[0]), static_cast<int64_t>(fields[1]), fields[2], std::string(text, fields[3]),
          std::string(text + fields[3], text_size - fields[3])};
}

std::vector<unsigned char> image_of(const AssignedRun& run, const RunResult& result) {
  std::lock_guard lock(hdf5_mutex());
  h5::File mem = h5::File::create_in_memory("run-" + run_name(run.index));
  h5::Group g = mem.root().create_group("runs/" + run_name(run.index));
  write_run(g, result, run.scene_yaml);
  g.set_attr("index", run.index);
  g.set_attr("point", run.point);
  g.set_attr_unsigned("seed", run.seed);  // seeds go up to 2^64 - 1
  g.set_attr("label", run.label);
  return mem.image();
}

RunImage compute_run(const AssignedRun& run) {
  RunResult result;
  try {
    result = run_scene(parse_scene_text(run.scene_yaml, "run " + run_name(run.index)));
  } catch (const std::exception& e) {  // run_scene reports numerical failures itself
    result.status = "exception";
    result.message = e.what();
  }
  const auto sealed = [](RunImage image) {
    image.seal = seal_for(image.bytes);
    return image;
  };
  try {
    return sealed({run.index, result.status, result.cpu_seconds, result.fall.gamma, result.fall.K_mu_w,
                   image_of(run, result), {}});
  } catch (const std::exception& e) {
    // Storing the result failed (memory ran out for its image, an HDF5 error): the run is kept
    // as failed, with the reason, so that its rank still returns a result and the others go on.
    RunResult failed;
    failed.status = "exception";
    failed.message = std::string("cannot store the run's result: ") + e.what();
    failed.cpu_seconds = result.cpu_seconds;
    return sealed({run.index, failed.status, failed.cpu_seconds, failed.fall.gamma, failed.fall.K_mu_w,
                   image_of(run, failed), {}});
  }
}

// A worker rank that cannot even store a failed run (out of memory) cannot go on, and the master
// would wait for its result forever: the job is stopped, its checkpoints kept for --resume.
[[noreturn]] void abort_job(MPI_Comm comm, const std::exception& e) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::fprintf(stderr, "fallens: rank %d: %s; stopping the job (resume with --resume)\n", rank, e.what());
  MPI_Abort(comm, kExitUsage);
  std::_Exit(kExitUsage);  // MPI_Abort does not return; this says so to the compiler
}

// Checkpoints: OUTPUT.d/run-NNNNNN.h5, each written under a temporary name and renamed, so a
// checkpoint that exists is whole.
fs::path checkpoint_dir(const std::string& output) { return fs::path(output + ".d"); }
fs::path checkpoint_path(const fs::path& dir, int64_t index) { return dir / ("run-" + run_name(index) + ".h5"); }

// Writes `parts`, one after the other, to `path` whole or not at all: to "<path>.partial", renamed
// once closed. On failure (a full disk) the temporary goes and the error names `what`, the path
// and the reason.
void write_whole(const fs::path& path, std::initializer_list<std::string_view> parts, const std::string& what) {
  const fs::path tmp = path.string() + ".partial";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    for (std::string_view bytes : parts) f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.close();
    if (!f) {
      const int err = errno;
      fs::remove(tmp);
      throw std::runtime_error("cannot write " + what + "'" + path.string() + "': " +
                               (err != 0 ? std::generic_category().message(err) : "write failed"));
    }
  }
  fs::rename(tmp, path);
}

// Sealed like every HDF5 file fallens writes (file_seal.hpp), so that --resume removes a
// checkpoint damaged on disk (its run counts as not done) instead of copying it into the result.
void write_checkpoint(const fs::path& dir, const RunImage& image) {
  const std::string_view bytes(reinterpret_cast<const char*>(image.bytes.data()), image.bytes.size());
  write_whole(checkpoint_path(dir, image.index), {bytes, image.seal}, "checkpoint ");
}

std::set<int64_t> existing_checkpoints(const fs::path& dir, const std::vector<int64_t>& wanted) {
  std::set<int64_t> found;
  std::lock_guard lock(hdf5_mutex());
  for (int64_t index : wanted) {
    const fs::path p = checkpoint_path(dir, index);
    if (!fs::exists(p)) continue;
    try {
      (void)h5::File::open_read(p.string());
      found.insert(index);
    } catch (const h5::Error& e) {
      // A checkpoint is written whole and sealed, then renamed: one whose seal is intact, or
      // that cannot even be read, failed to open for a passing reason (too many open files, an
      // I/O error) and holds a finished run, so the job stops and keeps it.
      const SealState seal = check_seal(p.string());
      if (seal == SealState::intact || seal == SealState::unreadable)
        throw std::runtime_error("cannot read checkpoint '" + p.string() + "' (" + e.what() +
                                 "); it is kept: resume again once it reads");
      // A damaged seal, or none. Removed, so that the run counts as not done everywhere
      // (assembling, the target's bookkeeping): run again, or left out by the target.
      std::fprintf(stderr, "[fallens] removed a checkpoint that cannot be used; its run is not done: %s\n", e.what());
      std::error_code ignored;  // one that cannot be removed is replaced when its run is stored
      fs::remove(p, ignored);
    }
  }
  return found;
}

struct PlanInfo {  // what the final file needs to know of the plan
  std::string name, yaml_text, fingerprint;
  int64_t planned_runs = 0;
  std::vector<std::string> point_labels;
  std::string shard;  // "I/N" or ""
  std::string target_quantity;  // target_standard_error, "" if none
  double target_value = 0.0;
  int64_t merged_files = 0;  // fallens merge: how many shard files; 0 for an ensemble's own output
};

double target_quantity_of(const RunImage& image, const std::string& quantity) {
  const double v = quantity == "K_mu_w" ? image.K_mu_w : image.gamma;  // the plan allows only these two
  return image.status == "ok" && std::isfinite(v) ? v : std::nan("");
}

// The status, CPU seconds and headline quantities of run `index` in an ensemble, checkpoint or
// shard file.
RunImage headline_of(const std::string& path, int64_t index) {
  std::lock_guard lock(hdf5_mutex());
  h5::File f = h5::File::open_read(path);
  const RunResult r = read_run_indicators(f.root().open_group("runs").open_group(run_name(index)));
  RunImage image;
  image.index = index;
  image.status = r.status;
  image.cpu_seconds = r.cpu_seconds;
  image.gamma = r.fall.gamma;
  image.K_mu_w = r.fall.K_mu_w;
  return image;
}

// Where target_standard_error stops a point whose runs, in seed order, are `indices`, given the
// target quantity of those that have finished (NaN if failed): its first run left out
// (INT64_MAX if it keeps them all), or -1 while target_cut finds no qualifying prefix.
int64_t first_left_out(const std::vector<int64_t>& indices, const std::map<int64_t, double>& finished,
                       double target) {
  std::vector<TargetRun> runs;
  for (int64_t i : indices) {
    const auto it = finished.find(i);
    runs.push_back(it == finished.end() ? TargetRun{} : TargetRun{true, it->second});
  }
  const int64_t k = target_cut(runs, target);
  if (k < 0) return -1;
  return k < static_cast<int64_t>(indices.size()) ? indices[static_cast<size_t>(k)] : INT64_MAX;
}

// What an existing output is, read before anything replaces it: --resume continues only this
// ensemble's own file, and merge never replaces a file that holds an ensemble's own runs.
struct ExistingOutput {
  enum class Kind { absent, damaged, not_hdf5, not_ensemble, ensemble } kind = Kind::absent;
  std::string ensemble, fingerprint, shard;  // shard "I/N", or "" for a whole ensemble's file
  bool holds_runs = false, merged = false, complete = false;
  int64_t runs = 0, failed_runs = 0;
};

// Throws h5::Error when the file looks like HDF5 but does not read as one.
ExistingOutput existing_output(const std::string& path) {
  std::lock_guard lock(hdf5_mutex());
  ExistingOutput out;
  if (!fs::exists(path)) return out;
  using Kind = ExistingOutput::Kind;
  // The seal first: a damaged file may no longer look like HDF5 at all.
  if (h5::seal_is_broken(path)) {
    out.kind = Kind::damaged;
    return out;
  }
  if (!h5::is_valid_hdf5(path)) {
    out.kind = Kind::not_hdf5;
    return out;
  }
  const h5::File f = h5::File::open_read(path);
  const h5::Group root = f.root();
  if (!root.has("ensemble")) {
    out.kind = Kind::not_ensemble;
    return out;
  }
  out.kind = Kind::ensemble;
  out.ensemble = root.has_attr("ensemble") ? root.attr_string("ensemble") : "";
  out.fingerprint = root.open_group("ensemble").attr_string("fingerprint");
  out.shard = root.has_attr("shard") ? root.attr_string("shard") : "";
  out.merged = root.has_attr("merged_files");
  out.complete = root.has_attr("complete") && root.attr_int("complete") == 1;
  out.holds_runs = root.has("runs");
  out.runs = out.holds_runs ? static_cast<int64_t>(root.open_group("runs").children().size()) : 0;
  out.failed_runs = root.has_attr("failed_runs") ? root.attr_int("failed_runs") : 0;
  return out;
}

PlanInfo plan_info(const EnsemblePlan& plan, const EnsembleOptions& opt) {
  PlanInfo info{plan.name, plan.yaml_text, plan.fingerprint,
                static_cast<int64_t>(plan.runs.size()), {}, "", "", 0.0};
  info.point_labels.assign(static_cast<size_t>(plan.points), "");
  for (const auto& r : plan.runs) {
    std::string label = r.label;
    const auto seed_at = label.rfind("seed=");
    if (seed_at != std::string::npos) label = label.substr(0, seed_at > 2 ? seed_at - 2 : 0);
    info.point_labels[static_cast<size_t>(r.point)] = label.empty() ? "base" : label;
  }
  if (opt.shards > 1) info.shard = std::to_string(opt.shard) + "/" + std::to_string(opt.shards);
  if (plan.target) {
    info.target_quantity = plan.target->quantity;
    info.target_value = plan.target->value;
  }
  return info;
}

// The final file: /runs/NNNNNN copied from the sources (checkpoints or shard files) in index
// order, the plan, and /summary recomputed from the per-run data; left_out_cpu holds the CPU
// seconds of the runs that target_standard_error left out of the file, which /summary counts
// in the CPU spent. Returns the failed count.
int64_t assemble(const std::string& output, const PlanInfo& info,
                 const std::vector<std::pair<int64_t, std::string>>& sources,
                 const std::vector<double>& left_out_cpu, bool complete) {
  std::lock_guard lock(hdf5_mutex());
  // The file is the runs' files copied whole plus a summary far smaller than them.
  uintmax_t bytes = 0;
  std::set<std::string> files;  // a shard holds many runs
  for (const auto& source : sources)
    if (files.insert(source.second).second) bytes += fs::file_size(source.second);
  bytes += std::max<uintmax_t>(64 * 1024, bytes / 20);
  h5::require_free_space(output, bytes);
  h5::AtomicFile out(output);
  h5::Group root = out.file().root();
  root.set_attr("creator", "fallens");
  root.set_attr("creator_version", FALLENS_VERSION);
  root.set_attr("ensemble", info.name);
  root.set_attr("complete", static_cast<int64_t>(complete));
  root.set_attr("planned_runs", info.planned_runs);
  root.set_attr("runs_present", static_cast<int64_t>(sources.size()));
  if (!info.shard.empty()) root.set_attr("shard", info.shard);
  // So that an incomplete merge is told to take the missing shards, not to --resume.
  if (info.merged_files > 0) root.set_attr("merged_files", info.merged_files);
  h5::Group ens = root.create_group("ensemble");
  ens.write_string("yaml", info.yaml_text);
  ens.set_attr("fingerprint", info.fingerprint);
  if (!info.target_quantity.empty()) {  // for fallens merge, which applies it across shards
    ens.set_attr("target_quantity", info.target_quantity);
    ens.set_attr("target_value", info.target_value);
  }
  std::string labels;
  for (const auto& l : info.point_labels) labels += l + "\n";
  ens.write_string("point_labels", labels);

  h5::Group runs = root.create_group("runs");
  std::vector<RunResult> results;
  std::vector<RunRecord> records;
  results.reserve(sources.size());
  int64_t failed = 0;
  for (const auto& [index, path] : sources) {
    h5::File src = h5::File::open_read(path);
    const std::string name = run_name(index);
    const h5::Group source_runs = src.root().open_group("runs");
    // Read from the source, not the copy: a run that does not read is named in its own file,
    // not in the output's temporary one.
    const h5::Group g = source_runs.open_group(name);
    results.push_back(read_run(g));
    records.push_back(RunRecord{index, g.attr_int("point"), nullptr});
    source_runs.copy_to(name, runs, name);
    failed += results.back().status != "ok";
  }
  for (size_t k = 0; k < records.size(); ++k) records[k].result = &results[k];
  std::vector<PointInfo> points;
  for (size_t p = 0; p < info.point_labels.size(); ++p)
    points.push_back(PointInfo{static_cast<int64_t>(p), info.point_labels[p]});
  const EnsembleSummary summary = summarize(records, points, {}, left_out_cpu);
  h5::Group sg = root.create_group("summary");
  write_summary(sg, summary);
  root.set_attr("failed_runs", failed);
  out.commit();
  std::cout << format_summary(summary) << std::flush;
  return failed;
}

// ------------------------------------------------------------------------------ workers

// A result message: a fixed header with what rank 0 needs for bookkeeping, then the file image,
// so rank 0 never has to open the image (it only writes the bytes as the checkpoint).
struct ResultHeader {
  int64_t index;
  double cpu_seconds, gamma, K_mu_w;
  char status[32];
  int64_t image_bytes;
  char seal[kSealSize];
};

// A result travels as whole blocks of 4 kB: MPI counts in int, so a count of bytes would end a
// run's file at 2 GiB (a big pile with snapshots), a count of blocks at 8 TiB.
constexpr size_t kResultBlock = 4096;

MPI_Datatype result_block_type() {
  static const MPI_Datatype type = [] {
    MPI_Datatype t;
    MPI_Type_contiguous(static_cast<int>(kResultBlock), MPI_BYTE, &t);
    MPI_Type_commit(&t);
    return t;
  }();
  return type;
}

std::vector<unsigned char> pack(const RunImage& image) {
  ResultHeader h{image.index, image.cpu_seconds, image.gamma, image.K_mu_w, {},
                 static_cast<int64_t>(image.bytes.size()), {}};
  std::snprintf(h.status, sizeof h.status, "%s", image.status.c_str());
  image.seal.copy(h.seal, sizeof h.seal);
  const size_t used = sizeof h + image.bytes.size();
  std::vector<unsigned char> out((used + kResultBlock - 1) / kResultBlock * kResultBlock);
  std::memcpy(out.data(), &h, sizeof h);
  std::memcpy(out.data() + sizeof h, image.bytes.data(), image.bytes.size());
  return out;
}

RunImage unpack(const std::vector<unsigned char>& message) {
  ResultHeader h;
  std::memcpy(&h, message.data(), sizeof h);
  RunImage image{h.index, h.status, h.cpu_seconds, h.gamma, h.K_mu_w, {}, std::string(h.seal, sizeof h.seal)};
  const auto begin = message.begin() + sizeof h;
  image.bytes.assign(begin, begin + h.image_bytes);
  return image;
}

void worker_loop(MPI_Comm comm) {
  MPI_Send(nullptr, 0, MPI_BYTE, 0, kRequest, comm);
  while (true) {
    MPI_Status st;
    MPI_Probe(0, kAssign, comm, &st);
    int size = 0;
    MPI_Get_count(&st, MPI_CHAR, &size);
    std::vector<char> assignment(static_cast<size_t>(size));
    MPI_Recv(assignment.data(), size, MPI_CHAR, 0, kAssign, comm, MPI_STATUS_IGNORE);
    if (assignment.empty()) return;  // kStop
    std::vector<unsigned char> message;
    try {
      message = pack(compute_run(assigned_run(assignment)));
    } catch (const std::exception& e) {
      abort_job(comm, e);
    }
    MPI_Send(message.data(), static_cast<int>(message.size() / kResultBlock), result_block_type(), 0, kResult, comm);
  }
}

// --------------------------------------------------------------------------------- master

class Master {
 public:
  Master(const EnsemblePlan& plan, const EnsembleOptions& opt, MPI_Comm comm)
      : plan_(plan), opt_(opt), comm_(comm), dir_(checkpoint_dir(opt.output)) {
    MPI_Comm_size(comm, &ranks_);
  }

  int run() {
    const std::vector<int64_t> wanted = shard_indices(static_cast<int64_t>(plan_.runs.size()), opt_.shard, opt_.shards);
    const PlanInfo info = plan_info(plan_, opt_);
    if (const std::optional<HeldRuns> held = opt_.resume ? runs_if_complete(info) : std::nullopt) {
      std::cout << "fallens: " << opt_.output << " is already complete (" << held->runs << " of "
                << wanted.size() << " planned runs" << failed_note(held->failed) << ")\n";
      release_workers();
      // Failed runs would fail the same way again (a run depends on its scene and seed alone):
      // the exit says so, as the job that wrote the file did.
      return held->failed > 0 ? kExitRunsFailed : kExitOk;
    }
    // Checked after the above, which only reads a complete output (it may lie in a read-only
    // archive), and before any run starts.
    h5::require_writable(opt_.output);
    prepare_checkpoints(info);
    const std::set<int64_t> done = opt_.resume ? existing_checkpoints(dir_, wanted) : std::set<int64_t>{};
    for (int64_t i : wanted) {
      point_runs_[plan_.runs[static_cast<size_t>(i)].point].push_back(i);
      if (!done.count(i)) pending_.push_back(i);
    }
    // A shard sees every N-th seed only, so the target, decided on a point's seeds in order,
    // is left to fallens merge: a shard runs all its runs.
    apply_target_ = plan_.target.has_value() && opt_.shards <= 1;
    if (plan_.target && !apply_target_)
      std::fprintf(stderr, "[fallens] target_standard_error is applied by fallens merge, across the shards\n");
    if (apply_target_)
      for (int64_t i : done) apply_target(headline_of(checkpoint_path(dir_, i).string(), i));
    // Longest expected first, so the last runs to finish are short ones.
    std::stable_sort(pending_.begin(), pending_.end(), [&](int64_t a, int64_t b) {
      return plan_.runs[a].expected_cost > plan_.runs[b].expected_cost;
    });
    total_ = static_cast<int64_t>(wanted.size());
    finished_ = static_cast<int64_t>(done.size());
    if (!done.empty()) std::cout << "fallens: resuming, " << done.size() << " of " << total_ << " runs already done\n";
    handle_unless_ignored(SIGINT, on_stop_signal);
    handle_unless_ignored(SIGTERM, on_stop_signal);
    start_ = std::chrono::steady_clock::now();
    resumed_ = finished_;
    serving_ = true;
    std::thread local([this] { local_worker(); });
    bool stopped = false;
    try {
      stopped = serve();
    } catch (...) {
      // A checkpoint that cannot be written (a full disk), or rank 0's own run failing: the
      // caller aborts the job, which ends the worker thread too; a joinable thread must not be
      // destroyed. The runs that arrived are written first (after a failed write, none is).
      local.detach();
      writer_.close();
      throw;
    }
    if (stopped) {
      // Stop handing out work, keep what has arrived; runs in flight are abandoned (resume redoes them).
      local.detach();
      const int sig = g_signal.load();
      drain_local();  // rank 0's own runs that finished since the loop last looked
      write_arrived_runs();
      finish(info, wanted, false);
      std::cerr << "\nfallens: stopped by signal " << sig << "; " << finished_runs() << " of " << total_
                << " runs kept (resume with --resume)\n";
      std::cout.flush();
      std::_Exit(exit_code_for_signal(sig));
    }
    local.join();
    finish_assignments();
    drain_local();
    write_arrived_runs();
    serving_ = false;  // every worker has been sent kStop and waits for the exit code
    served_ = true;
    if (opt_.progress_tty && finished_ != total_) std::fputc('\n', stderr);  // a target skipped runs
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double span = std::max(elapsed, 1e-9);  // a divisor, for a job over in no time
    // The master's own cost: receiving and bookkeeping, not its worker thread; then what
    // writing the checkpoints took, off the master's loop.
    std::fprintf(stderr, "[fallens] %lld runs in %.3f s (%.3g runs/s); rank 0 master busy %.1f%% of the time, "
                 "its checkpoint writer %.1f%%\n",
                 (long long)(finished_ - resumed_), elapsed, (finished_ - resumed_) / span,
                 100.0 * master_busy_ / span, 100.0 * writer_.busy_seconds() / span);
    const int64_t failed = finish(info, wanted, true);
    if (failed > 0) {
      std::cerr << "fallens: " << failed << " of " << total_ << " runs failed (see /runs/*/status)\n";
      return kExitRunsFailed;
    }
    return kExitOk;
  }

  [[nodiscard]] bool serving() const { return serving_; }
  [[nodiscard]] bool served() const { return served_; }
  [[nodiscard]] const fs::path& checkpoints() const { return dir_; }
  // Runs whose checkpoints are on disk: those found on resuming and those written since.
  [[nodiscard]] int64_t finished_runs() const { return resumed_ + writer_.written(); }
  void release_workers() {
    for (int r = 1; r < ranks_; ++r) {
      MPI_Recv(nullptr, 0, MPI_BYTE, r, kRequest, comm_, MPI_STATUS_IGNORE);
      MPI_Send(nullptr, 0, MPI_CHAR, r, kAssign, comm_);  // kStop
    }
  }


 private:
  struct HeldRuns {
    int64_t runs = 0, failed = 0;
  };

  static std::string failed_note(int64_t failed) {
    return failed > 0 ? "; " + std::to_string(failed) + " failed, see /runs/*/status" : "";
  }

  // The runs the output holds if it is this ensemble's (and shard's) complete file (fewer than
  // planned when target_standard_error left some out), else nothing. --resume promises to
  // continue, never to replace: an existing output that is anything else is refused.
  std::optional<HeldRuns> runs_if_complete(const PlanInfo& info) {
    const ExistingOutput have = existing_output(opt_.output);
    const auto refuse = [&](const std::string& what) {
      return std::runtime_error(opt_.output + " " + what + ": --resume would replace it; remove it or choose another output");
    };
    switch (have.kind) {
      case ExistingOutput::Kind::absent: return std::nullopt;
      case ExistingOutput::Kind::damaged: throw refuse("is damaged (" + std::string(kBrokenSealReason) + ")");
      case ExistingOutput::Kind::not_hdf5: throw refuse("is not an HDF5 file");
      case ExistingOutput::Kind::not_ensemble: throw refuse("is not a fallens ensemble file");
      case ExistingOutput::Kind::ensemble: break;
    }
    if (have.fingerprint != info.fingerprint) throw refuse("holds a different ensemble");
    if (have.shard != info.shard)
      throw refuse(have.shard.empty() ? "holds the whole ensemble, not shard " + info.shard : "holds shard " + have.shard);
    if (!have.complete) return std::nullopt;
    return HeldRuns{have.runs, have.failed_runs};
  }

  void prepare_checkpoints(const PlanInfo& info) {
    const fs::path stamp = dir_ / "fingerprint";
    // The shard too: a shard finishing removes the directory, which must not hold another's runs.
    const std::string shard = "shard " + std::to_string(opt_.shard) + "/" + std::to_string(opt_.shards);
    const std::string want = info.fingerprint + " " + shard;
    if (fs::exists(dir_) && !fs::is_directory(dir_))
      throw std::runtime_error("'" + dir_.string() +
                               "' is not a directory, but fallens keeps the runs of an unfinished ensemble "
                               "there: remove it or choose another output");
    if (fs::is_directory(dir_) && fs::is_empty(dir_)) fs::remove(dir_);  // holds nothing to keep
    if (fs::exists(dir_)) {
      if (!fs::exists(stamp))
        throw std::runtime_error("'" + dir_.string() +
                                 "' holds files that are not an ensemble's checkpoints (it has no "
                                 "fingerprint): remove it or choose another output");
      // Whose checkpoints they are first: advising --resume for another ensemble's (this one
      // edited since) led only to the next refusal (found by review).
      std::ifstream in(stamp);
      std::string have;
      std::getline(in, have);
      if (have != want) {
        const size_t space = have.find(' ');
        if (space != std::string::npos && have.substr(0, space) == info.fingerprint)
          throw std::runtime_error("'" + dir_.string() + "' holds the checkpoints of " + have.substr(space + 1) +
                                   " of this ensemble, not of " + shard + ": give each shard its own output");
        throw std::runtime_error("'" + dir_.string() + "' holds checkpoints of a different ensemble (or of this one before "
                                 "it or its scene file changed); remove it or choose another output");
      }
      if (!opt_.resume)
        throw std::runtime_error("'" + dir_.string() + "' holds checkpoints of an unfinished ensemble: pass --resume to continue it, or remove the directory");
      return;
    }
    fs::create_directories(dir_);
    // Whole or not at all, and without it no directory: a stamp cut short by a full disk would
    // make the directory read as another ensemble's on --resume.
    try {
      write_whole(stamp, {want + "\n"}, "");
    } catch (...) {
      fs::remove_all(dir_);
      throw;
    }
  }

  // Next run to hand out, or kStop.
  int64_t take_next() {
    std::lock_guard lock(queue_mutex_);
    if (pending_.empty() || g_signal.load() != 0) return kStop;
    const int64_t i = pending_.front();
    pending_.pop_front();
    ++in_flight_;
    return i;
  }

  void local_worker() {
    for (int64_t i = take_next(); i != kStop; i = take_next()) {
      try {
        RunImage image = compute_run(assigned(plan_.runs[static_cast<size_t>(i)]));
        std::lock_guard lock(queue_mutex_);
        local_results_.push_back(std::move(image));
      } catch (const std::exception& e) {
        // Escaping the thread would end rank 0 without a word, and only the main thread may
        // call MPI (MPI_THREAD_FUNNELED): the master loop raises it.
        std::lock_guard lock(queue_mutex_);
        local_error_ = "rank 0: " + std::string(e.what());
        return;
      }
    }
  }

  void drain_local() {
    std::vector<RunImage> ready;
    {
      std::lock_guard lock(queue_mutex_);
      ready.swap(local_results_);
    }
    for (auto& image : ready) store(std::move(image));
  }

  // A run is kept once its checkpoint is on disk; the writer does that off this loop, and a
  // failure there (a full disk) stops the job at the loop's next turn.
  void store(RunImage image) {
    {
      std::lock_guard lock(queue_mutex_);
      --in_flight_;
    }
    ++finished_;
    failed_ += image.status != "ok";
    report(image);
    apply_target(image);
    const size_t bytes = image.bytes.size();
    writer_.push([this, image = std::move(image)] { write_checkpoint(dir_, image); }, bytes);
  }
  void raise_write_failure() const {
    if (const std::optional<std::string> failed = writer_.failure()) throw std::runtime_error(*failed);
  }
  // Before the checkpoints are assembled: every run that arrived is on disk, or the job stops.
  void write_arrived_runs() {
    writer_.close();
    raise_write_failure();
  }

  // target_standard_error: a sweep point stops where target_cut says, decided on its runs in
  // seed order; its runs not yet started are not started, and those that ran beyond the cut
  // anyway (in flight, or finished early) are left out of the file, so that the file depends
  // on the plan alone and not on which runs finished first.
  void apply_target(const RunImage& image) {
    if (!apply_target_) return;
    headline_[image.index] = target_quantity_of(image, plan_.target->quantity);
    const int64_t point = plan_.runs[static_cast<size_t>(image.index)].point;
    if (cut_.count(point)) return;
    const std::vector<int64_t>& indices = point_runs_[point];
    const int64_t cut = first_left_out(indices, headline_, plan_.target->value);
    if (cut < 0) return;
    cut_[point] = cut;
    const auto kept = std::lower_bound(indices.begin(), indices.end(), cut) - indices.begin();
    std::lock_guard lock(queue_mutex_);
    const auto before = pending_.size();
    std::erase_if(pending_, [&](int64_t i) { return plan_.runs[static_cast<size_t>(i)].point == point; });
    skipped_ += static_cast<int64_t>(before - pending_.size());
    std::fprintf(stderr, "[fallens] point %lld: its pilot runs ask for %lld runs for a %s standard error of %.3g; %zu runs skipped\n",
                 (long long)point, (long long)kept, plan_.target->quantity.c_str(), plan_.target->value,
                 before - pending_.size());
  }
  [[nodiscard]] bool beyond_target(int64_t index) const {
    const auto it = cut_.find(plan_.runs[static_cast<size_t>(index)].point);
    return it != cut_.end() && index >= it->second;
  }
  // The MPI side of rank 0: answer requests, collect results, sleep briefly when idle so the
  // worker thread keeps the core.
  // Hands out the runs and stores what comes back until every run is done (false) or a signal
  // came (true). A signal after the last run is too late to stop anything: the file is whole.
  bool serve() {
    int active = ranks_ - 1;
    while (active > 0 || local_running()) {
      bool busy = false;
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm_, &flag, &st);
      const auto t_busy = std::chrono::steady_clock::now();
      if (flag) {
        busy = true;
        if (st.MPI_TAG == kResult) {
          int blocks = 0;
          MPI_Get_count(&st, result_block_type(), &blocks);
          std::vector<unsigned char> bytes(static_cast<size_t>(blocks) * kResultBlock);
          MPI_Recv(bytes.data(), blocks, result_block_type(), st.MPI_SOURCE, kResult, comm_, MPI_STATUS_IGNORE);
          store(unpack(bytes));
        } else {
          MPI_Recv(nullptr, 0, MPI_BYTE, st.MPI_SOURCE, kRequest, comm_, MPI_STATUS_IGNORE);
        }
        const int64_t next = take_next();
        send_assignment(st.MPI_SOURCE, next == kStop ? std::vector<char>{}
                                                     : assignment_message(assigned(plan_.runs[static_cast<size_t>(next)])));
        if (next == kStop) --active;
      }
      {
        std::lock_guard lock(queue_mutex_);
        busy = busy || !local_results_.empty();
        if (!local_error_.empty()) throw std::runtime_error(local_error_ + "; stopping the job");
      }
      drain_local();
      raise_write_failure();
      if (busy) master_busy_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_busy).count();
      if (g_signal.load() != 0) return true;
      if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

  // Without waiting: a blocking send of an assignment (~1 kB, a scene) took 1 ms, the worker's
  // time to take it, and kept rank 0's loop 44 % busy on one worker and 99.7 % on seven (2000
  // tiny runs; 8-byte indices had not). A rank's previous assignment has arrived by the time it
  // asks for the next, so the wait before reusing its buffer returns at once.
  void send_assignment(int rank, std::vector<char> assignment) {
    auto& [request, buffer] = assignments_.try_emplace(rank, MPI_REQUEST_NULL, std::vector<char>{}).first->second;
    MPI_Wait(&request, MPI_STATUS_IGNORE);
    buffer = std::move(assignment);
    MPI_Isend(buffer.data(), static_cast<int>(buffer.size()), MPI_CHAR, rank, kAssign, comm_, &request);
  }
  void finish_assignments() {
    for (auto& [rank, sent] : assignments_) MPI_Wait(&sent.first, MPI_STATUS_IGNORE);
  }

  bool local_running() {
    std::lock_guard lock(queue_mutex_);
    return !pending_.empty() || in_flight_ > 0;
  }

  void report(const RunImage& image) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = (finished_ - resumed_) / std::max(elapsed, 1e-9);
    const double eta = rate > 0 ? static_cast<double>(total_ - finished_) / rate : 0.0;
    if (opt_.progress_tty) {
      std::fprintf(stderr, "\r[fallens] %lld/%lld runs, %lld failed, %.2f runs/s, ETA %.0f s   ",
                   (long long)finished_, (long long)total_, (long long)failed_, rate, eta);
      if (finished_ == total_) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(stderr, "[fallens] run %lld %s (%s) %lld/%lld, cpu %.2f s, ETA %.0f s\n",
                   (long long)image.index, image.status.c_str(),
                   plan_.runs[static_cast<size_t>(image.index)].label.c_str(), (long long)finished_,
                   (long long)total_, image.cpu_seconds, eta);
    }
  }

  int64_t finish(const PlanInfo& info, const std::vector<int64_t>& wanted, bool all_done) {
    std::vector<std::pair<int64_t, std::string>> sources;
    std::vector<double> left_out_cpu;  // their CPU was spent all the same (by this or an earlier job)
    for (int64_t i : wanted) {
      const fs::path p = checkpoint_path(dir_, i);
      if (!fs::exists(p)) continue;
      if (beyond_target(i)) left_out_cpu.push_back(headline_of(p.string(), i).cpu_seconds);
      else sources.emplace_back(i, p.string());
    }
    std::sort(sources.begin(), sources.end());
    const auto left_out = static_cast<int64_t>(left_out_cpu.size());
    if (left_out > 0)
      std::fprintf(stderr, "[fallens] %lld runs that ran beyond their point's target are left out, so that the file "
                   "does not depend on which runs finished first\n", (long long)left_out);
    const bool complete = all_done && static_cast<int64_t>(sources.size()) + skipped_ + left_out ==
                                          static_cast<int64_t>(wanted.size());
    const int64_t failed = assemble(opt_.output, info, sources, left_out_cpu, complete);
    if (complete) {
      // The checkpoints go only once the file holding their runs is on the disk: a crash soon
      // after (a node losing power) must not keep the removals and lose the file's data.
      try {
        h5::make_durable(opt_.output);
        fs::remove_all(dir_);
      } catch (const h5::Error& e) {
        std::fprintf(stderr, "[fallens] kept the checkpoints in '%s': %s\n", dir_.string().c_str(), e.what());
      }
    }
    std::cout << "fallens: wrote " << opt_.output << " (" << sources.size() << " of " << wanted.size()
              << " runs" << (complete ? "" : ", incomplete") << ")\n";
    return failed;
  }

  const EnsemblePlan& plan_;
  const EnsembleOptions& opt_;
  MPI_Comm comm_;
  fs::path dir_;
  int ranks_ = 1;
  std::mutex queue_mutex_;
  std::deque<int64_t> pending_;  // taken from the front: O(1) a run for plans of 10^6 runs
  std::vector<RunImage> local_results_;
  std::string local_error_;  // why rank 0's worker thread stopped, if it did
  int64_t in_flight_ = 0, total_ = 0, finished_ = 0, failed_ = 0, resumed_ = 0;
  int64_t skipped_ = 0;  // runs a target stopped before they started
  std::map<int64_t, std::vector<int64_t>> point_runs_;  // each point's runs, in seed order
  std::map<int64_t, double> headline_;  // each finished run's target quantity, NaN if failed
  std::map<int64_t, int64_t> cut_;      // a stopped point's first run left out
  bool apply_target_ = false;
  double master_busy_ = 0.0;
  std::map<int, std::pair<MPI_Request, std::vector<char>>> assignments_;  // the last sent to each rank
  // Rank 0's checkpoints, written in the order the runs came in; at most 256 MB wait (a file
  // system slower than the runs then holds the loop back).
  BackgroundWriter writer_{size_t{256} << 20};
  bool serving_ = false;  // runs are being handed out: only MPI_Abort stops the workers now
  bool served_ = false;   // all handed out and the workers released
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

int exit_code_for_signal(int signal) { return signal == SIGINT ? kExitInterrupted : kExitTerminated; }

int share_plan_verdict(const std::string& error, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int failed = error.empty() ? 0 : 1;
  MPI_Bcast(&failed, 1, MPI_INT, 0, comm);
  if (failed && rank == 0) std::fprintf(stderr, "fallens: %s\n", error.c_str());
  return failed ? kExitUsage : kExitOk;
}

int serve_ensemble(MPI_Comm comm) {
  // Workers leave signals to rank 0, which writes what has arrived before the job ends.
  std::signal(SIGINT, SIG_IGN);
  std::signal(SIGTERM, SIG_IGN);
  worker_loop(comm);
  int code = 0;
  MPI_Bcast(&code, 1, MPI_INT, 0, comm);
  return code;
}

int run_ensemble(const EnsemblePlan& plan, const EnsembleOptions& options, MPI_Comm comm) {
  Master master(plan, options, comm);
  int code = kExitOk;
  try {
    code = master.run();
  } catch (const std::exception& e) {
    std::cerr << "fallens: " << e.what() << "\n";
    // Before serving, the workers wait for their first assignment: release them. Once runs
    // are in flight there is no orderly way back, and the checkpoints stay for --resume.
    if ((master.serving() || master.served()) && master.finished_runs() > 0)
      std::cerr << "fallens: kept " << master.finished_runs() << " finished runs in '"
                << master.checkpoints().string() << "': resume with --resume\n";
    if (master.serving()) MPI_Abort(comm, kExitUsage);
    if (!master.served()) master.release_workers();
    code = kExitUsage;
  }
  MPI_Bcast(&code, 1, MPI_INT, 0, comm);
  return code;
}

namespace {

// An existing output that holds an ensemble's own runs (a shard, or an ensemble's output), not
// an earlier merge: replacing it would lose runs that may exist nowhere else. Without this,
// `fallens merge s*.h5` (the output forgotten) replaced the first shard with the others' runs.
// Nor a file that is not HDF5 at all, which no merge wrote (`fallens merge ens.yaml s*.h5`
// replaced the ensemble file), nor a damaged one, which may be a shard.
void refuse_to_replace_runs(const std::string& output) {
  ExistingOutput have;
  try {
    if (!fs::is_regular_file(output)) return;
    have = existing_output(output);
  } catch (const h5::Error&) {
    return;  // not a file fallens can read as an ensemble's: replaced, like any other output
  }
  if (have.kind == ExistingOutput::Kind::damaged)
    throw std::runtime_error("output '" + output + "' is damaged (" + std::string(kBrokenSealReason) +
                             ") and may be a shard's: merge would replace it; remove it first if it is not needed, "
                             "or name a new file: fallens merge OUT.h5 SHARD.h5...");
  if (have.kind == ExistingOutput::Kind::not_hdf5 && fs::file_size(output) > 0)
    throw std::runtime_error("output '" + output + "' exists and is not an HDF5 file, as a merge's output would be: "
                             "merge would replace it; name a new file first: fallens merge OUT.h5 SHARD.h5...");
  if (have.kind != ExistingOutput::Kind::ensemble || !have.holds_runs || have.merged) return;
  const std::string what = have.shard.empty() ? "the output of ensemble '" + have.ensemble + "'"
                                              : "shard " + have.shard + " of ensemble '" + have.ensemble + "'";
  throw std::runtime_error("output '" + output + "' is " + what +
                           ": merge would replace its runs; name a new file first: fallens merge OUT.h5 SHARD.h5...");
}

}  // namespace

int merge_shards(const std::string& output, const std::vector<std::string>& shards) {
  h5::require_writable(output);
  refuse_to_replace_runs(output);
  PlanInfo info;
  std::map<int64_t, std::string> shard_of;  // each run's shard, in index order
  for (size_t k = 0; k < shards.size(); ++k) {
    const std::string& path = shards[k];
    for (size_t j = 0; j < k; ++j) {
      std::error_code ignored;  // a missing file is named when it is opened below
      if (fs::equivalent(shards[j], path, ignored))
        throw std::runtime_error("'" + path + "' is given twice (as '" + shards[j] + "' before): name each shard once");
    }
    std::lock_guard lock(hdf5_mutex());
    h5::File f = h5::File::open_read(path);
    const h5::Group root = f.root();
    if (!root.has("ensemble") || !root.has("runs"))
      throw std::runtime_error("'" + path + "' is not an ensemble file" +
                               (root.has("h5md") ? " (a 'fallens run' file)" : "") +
                               ": merge takes the files of fallens ENSEMBLE --shard I/N");
    const h5::Group ens = root.open_group("ensemble");
    const std::string fp = ens.attr_string("fingerprint");
    if (info.fingerprint.empty()) {
      info.name = root.attr_string("ensemble");
      info.yaml_text = ens.read_string("yaml");
      info.fingerprint = fp;
      info.planned_runs = root.attr_int("planned_runs");
      if (ens.has_attr("target_quantity")) {
        info.target_quantity = ens.attr_string("target_quantity");
        info.target_value = ens.attr_double("target_value");
      }
      std::istringstream labels(ens.read_string("point_labels"));
      for (std::string l; std::getline(labels, l);) info.point_labels.push_back(l);
    } else if (fp != info.fingerprint) {
      throw std::runtime_error("'" + path + "' belongs to a different ensemble than '" + shards.front() + "'");
    }
    for (const std::string& name : root.open_group("runs").children()) {
      // A run's group is its index in the plan: anything else is not a run of this ensemble.
      const bool digits = !name.empty() && name.size() <= 18 &&
                          std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; });
      const int64_t index = digits ? std::stoll(name) : -1;
      if (index < 0 || index >= info.planned_runs || name != run_name(index))
        throw std::runtime_error("'" + path + "': /runs/" + name + " is not a run of its ensemble (runs are " +
                                 run_name(0) + " to " + run_name(std::max<int64_t>(info.planned_runs - 1, 0)) + ")");
      if (const auto [at, fresh] = shard_of.emplace(index, path); !fresh)
        throw std::runtime_error("run " + name + " is in two shards, '" + at->second + "' and '" + path +
                                 "': merge takes each shard of one ensemble once");
    }
  }
  std::vector<std::pair<int64_t, std::string>> sources(shard_of.begin(), shard_of.end());
  info.merged_files = static_cast<int64_t>(shards.size());
  bool complete = static_cast<int64_t>(sources.size()) == info.planned_runs;
  std::vector<double> left_out_cpu;
  if (!info.target_quantity.empty() && !info.point_labels.empty()) {
    // The target as an unsharded run applies it: per point (index = point x seeds + seed), the
    // first k seeds that reach it are kept, and the file is complete once every point is. The
    // shards ran the others too: their CPU goes into the summary's CPU spent.
    const auto points = static_cast<int64_t>(info.point_labels.size());
    const int64_t seeds = info.planned_runs / points;
    std::map<int64_t, double> finished, cpu;
    for (const auto& [i, path] : sources) {
      const RunImage headline = headline_of(path, i);
      finished[i] = target_quantity_of(headline, info.target_quantity);
      cpu[i] = headline.cpu_seconds;
    }
    std::vector<std::pair<int64_t, std::string>> kept;
    complete = true;
    for (int64_t p = 0; p < points; ++p) {
      std::vector<int64_t> indices(static_cast<size_t>(seeds));
      for (int64_t s = 0; s < seeds; ++s) indices[static_cast<size_t>(s)] = p * seeds + s;
      const int64_t cut = first_left_out(indices, finished, info.target_value);
      for (int64_t i : indices) {
        const auto it = shard_of.find(i);
        if (cut >= 0 && i >= cut) {
          if (it != shard_of.end()) left_out_cpu.push_back(cpu.at(i));
        } else if (it != shard_of.end()) {
          kept.push_back(*it);
        } else {
          complete = false;
        }
      }
    }
    if (kept.size() < sources.size())
      std::cout << "fallens: " << sources.size() - kept.size() << " runs beyond their point's target_standard_error left out\n";
    sources = std::move(kept);
  }
  const int64_t failed = assemble(output, info, sources, left_out_cpu, complete);
  std::cout << "fallens: merged " << shards.size() << " shards into " << output << " (" << sources.size()
            << " of " << info.planned_runs << " runs" << (complete ? "" : ", incomplete") << ")\n";
  if (!complete) {
    std::cerr << "fallens: " << output << " is incomplete: shards are missing runs (exit 3)\n";
    return kExitRunsFailed;
  }
  return failed > 0 ? kExitRunsFailed : kExitOk;
}

}  // namespace fallens
