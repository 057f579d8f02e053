// fallens: the command line. Subcommands are thin: parse, validate, hand over, report.
//   fallens run SCENE.yaml [-o FILE] [--seed N] [-q] one scene, one H5MD file
//   fallens plan ENSEMBLE.yaml                       the expanded run table, nothing run
//   [mpirun -n N] fallens ENSEMBLE.yaml [-o FILE] [--resume] [--shard I/N]
//   fallens merge OUT.h5 SHARD.h5...                 shards of an array job into one file
//   fallens summary ENSEMBLE.h5                      an ensemble file's summary, printed again
#include <mpi.h>
#include <unistd.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "fallens/config_error.hpp"
#include "fallens/ensemble_plan.hpp"
#include "fallens/ensemble_runner.hpp"
#include "fallens/h5_file.hpp"
#include "fallens/run.hpp"
#include "fallens/run_io.hpp"
#include "fallens/scene_yaml.hpp"
#include "fallens/signal_disposition.hpp"
#include "fallens/summary_io.hpp"

namespace fs = std::filesystem;
using namespace fallens;

namespace {

constexpr const char* kOverview =
    "fallens " FALLENS_VERSION " - event-driven ensembles of a granular pile falling between\n"
    "frictional walls (Luding, Duran, Clement, Rajchenbach, PRE 1996).\n\n"
    "Usage:\n"
    "  fallens run SCENE.yaml [-o FILE] [--seed N] [-q]\n"
    "                                               simulate one scene into an HDF5 (H5MD) file\n"
    "  fallens plan ENSEMBLE.yaml                   print the expanded run table, run nothing\n"
    "  mpirun -n N fallens ENSEMBLE.yaml [-o FILE] [--resume] [--shard I/N]\n"
    "                                               run an ensemble on N ranks into one file\n"
    "  fallens merge OUT.h5 SHARD.h5...             combine the shard files of an array job\n"
    "  fallens summary ENSEMBLE.h5                  print an ensemble file's summary again\n"
    "  fallens --version\n\n"
    "Try: fallens run scenes/duran1996.yaml    or    mpirun -n 2 fallens ensembles/default.yaml\n"
    "Exit codes: 0 ok, 2 bad input, 3 some runs failed or a merge lacks runs, 130/143 interrupted\n"
    "(results kept).\n"
    "Run 'fallens COMMAND --help' or 'fallens ENSEMBLE.yaml --help' for the options.\n";

std::string default_output(const std::string& input) { return fs::path(input).stem().string() + ".h5"; }

// -o, when given, must name a file (an empty name would silently mean the default).
void require_named_output(const CLI::Option* option, const std::string& output) {
  if (option->count() > 0 && output.empty()) throw std::invalid_argument("-o: the output file name is empty");
}

// The output is never an input: writing HDF5 over a YAML file would lose it.
bool same_file(const std::string& a, const std::string& b) {
  return !a.empty() && !b.empty() && fs::exists(a) && fs::exists(b) && fs::equivalent(a, b);
}

// `fallens run`, `merge`, `plan` and `summary` are one process each: under `mpirun -n N` every
// rank would do the same work and write the same file, or print the same table N times. Rank 0 throws the reason; the others return true
// (exit quietly with code 2).
bool refused_under_mpirun(const std::string& what, const std::string& instead) {
  const char* ranks = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!ranks || std::atoi(ranks) <= 1) return false;
  const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
  if (rank && std::atoi(rank) != 0) return true;
  throw std::invalid_argument(what + ", but mpirun started it " + ranks + " times: " + instead);
}

// A whole string of decimal digits into a non-negative integer (no sign, no blanks), false if
// it is not one or does not fit.
template <class Int>
bool parse_count(const std::string& text, Int& value) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return false;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size();
}

// Command-line mistakes are bad input like any other: "fallens: REASON" and exit code 2, as the
// overview promises, not CLI11's own codes (106, 109, ...). --help and --version still exit 0.
// Returns the exit code to stop with, or -1 to go on. `help` is the command that lists the options.
int parse_command_line(CLI::App& app, int argc, char** argv, const std::string& help) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string reason = e.what();
    // A misspelt option (--verison) also leaves the file argument missing, and CLI11 names the
    // missing argument first ("ensemble is required"), which hides the typo: name the typo.
    if (dynamic_cast<const CLI::RequiredError*>(&e))
      for (int k = 1; k < argc; ++k) {
        const std::string arg = argv[k];
        if (arg == "--") break;
        if (arg.size() < 2 || arg[0] != '-' || std::isdigit(static_cast<unsigned char>(arg[1]))) continue;
        // --name or --name=value; a short option may carry its value or more flags (-o/x.h5, -qo).
        const std::string name = arg[1] == '-' ? arg.substr(0, arg.find('=')) : arg.substr(0, 2);
        if (!app.get_option_no_throw(name)) {
          reason = "The following argument was not expected: " + arg;
          break;
        }
      }
    std::cerr << "fallens: " << reason << "\nRun '" << help << " --help' for the options.\n";
    return kExitUsage;
  }
  return -1;
}

void print_run_summary(const RunResult& r, const Scene& scene, const std::string& output) {
  const double diameter = scene.particles.diameter;
  const int64_t events = r.pair_collisions + r.wall_collisions + r.piston_collisions;
  // A run stopped during the relaxation (a watchdog, a signal) never reached t = 0, where the
  // measurements of the fall start: what they lack was not left out by the scene.
  const bool before_fall = r.end_time < 0.0;
  char stopped[96];
  std::snprintf(stopped, sizeof stopped, "the run stopped at t = %.6g s, before t = 0", r.end_time);
  std::printf("\nstatus          %s%s%s\n", r.status.c_str(), r.message.empty() ? "" : ": ", r.message.c_str());
  if (before_fall)
    std::printf("v_rms(t=0)      not reached (%s)\n", stopped);
  else if (std::isfinite(r.v_rms_t0) && r.v_rms_relaxed != r.v_rms_t0)
    std::printf("v_rms(t=0)      %.4g m/s (rescaled from the relaxed %.4g m/s)\n", r.v_rms_t0, r.v_rms_relaxed);
  else
    std::printf("v_rms(t=0)      %.4g m/s\n", r.v_rms_t0);
  // The fit's standard errors treat the residuals as independent; they are a smooth misfit
  // (lag-1 correlation 0.99 in the paper's scene), and seeds scatter Gamma 6-9 times more
  // than one run's error says. So they are not shown as the error of Gamma.
  if (!scene.protocol.remove_piston && !r.top.t.empty())
    std::printf("Gamma           not fitted (protocol.remove_piston is false: the pile does not fall)\n");
  if (r.fall.points > 0) {
    std::printf("Gamma           %.4f  (fit to t = %.3f s, S0 = %.2f; fit s.e. %.4f, assuming independent residuals)\n"
                "K mu_w          %.4f  (Eq. 7; fit s.e. %.4f)\n"
                "                their error is the spread over seeds: run an ensemble\n",
                r.fall.gamma, r.fall.t_fit_end, r.fall.S0, r.fall.gamma_stderr, r.fall.K_mu_w, r.fall.K_mu_w_stderr);
    // Eq. 7's Gamma is constant; the ED pile's changes during the fall (it drops as wall
    // friction builds up), so the fit depends on its window by more than any error above says.
    if (std::isfinite(r.fall.gamma_half))
      std::printf("                fitted to t = %.3f s: Gamma %.4f, %+.4f: Eq. 7 takes Gamma constant,\n"
                  "                and this pile's is not (rms misfit of h_cm %.2g d)\n",
                  0.5 * r.fall.t_fit_end, r.fall.gamma_half, r.fall.gamma_half - r.fall.gamma,
                  r.fall.rms_residual / diameter);
  }
  if (!r.cracks.empty() || !r.blocks.t.empty()) {
    const auto lasting = std::count_if(r.cracks.begin(), r.cracks.end(), [](const Crack& c) { return c.lasting; });
    std::printf("cracks          %zu (%td lasting >= 0.4 sqrt(d/g))\n", r.cracks.size(), lasting);
    int agree = 0;
    for (const Crack& c : r.cracks) {
      std::printf("  t = %.4f s at h/h0 = %.2f (mass below %.2f), %s%s; h_d < h0/2 predicts %s\n", c.t_open,
                  c.relative_height, c.mass_below,
                  c.stable ? "stable (grew)" : (c.t_close >= 0 ? "closed" : "open"), c.lasting ? ", lasting" : "",
                  c.predicted_stable ? "stable" : "unstable");
      agree += c.stable == c.predicted_stable;
    }
    if (!r.cracks.empty())
      std::printf("  the stability criterion agrees with %d of %zu cracks\n", agree, r.cracks.size());
  }
  if (!r.blocks.product_residual.empty()) {
    double sum = 0.0;
    int n = 0;
    for (size_t k = 0; k < r.blocks.product_residual.size(); ++k)
      if (r.blocks.gamma.cols > 1 && std::isfinite(r.blocks.gamma.at(k, 1))) sum += r.blocks.product_residual[k], ++n;
    if (n > 0) std::printf("product law     prod Gamma_i / Gamma_0 - 1 = %+.3f (mean over %d times with >= 2 blocks, Eq. 9)\n", sum / n, n);
  }
  if (std::isfinite(r.energy_residual)) std::printf("energy residual %.3g\n", r.energy_residual);
  else if (!scene.measure.energy.enabled) std::printf("energy residual not measured (the scene's measure block has no energy)\n");
  else std::printf("energy residual not measured (%s)\n", before_fall ? stopped : "no energy sample was taken");
  std::printf("max overlap     %.3g d\nTC fraction     %.3g\n", r.max_overlap, r.tc_fraction);
  std::printf("events          %lld collisions (%lld shell crossings)\nwall time       %.3f s (%.3g events/s)\n",
              (long long)events, (long long)r.shell_crossings, r.wall_seconds,
              r.wall_seconds > 0 ? events / r.wall_seconds : 0.0);
  std::printf("output          %s\n", output.c_str());
}

// Ctrl-C or SIGTERM during `fallens run`: the first ends the run within a few ms (the engine asks
// between events, once per watchdog block) and the file is still written (status
// "interrupted"); a second one ends the process at once, removing the file being written (its
// temporary name, set before the write: the final name appears whole or not at all) and dying
// of the signal. unlink, signal and raise are async-signal-safe.
volatile std::sig_atomic_t g_run_signal = 0;
char g_partial_output[4096] = "";
volatile std::sig_atomic_t g_partial_output_set = 0;  // set once the name is whole

// The temporary name of `output` that a signal handler removes from now on.
void remove_partial_on_signal(const std::string& output) {
  const std::string partial = h5::partial_path_of(output);
  if (partial.size() >= sizeof g_partial_output) return;
  std::memcpy(g_partial_output, partial.c_str(), partial.size() + 1);
  std::atomic_signal_fence(std::memory_order_release);  // the name is whole before it is used
  g_partial_output_set = 1;
}

extern "C" void die_without_partial(int sig) {
  if (g_partial_output_set) ::unlink(g_partial_output);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

extern "C" void on_run_signal(int sig) {
  if (g_run_signal != 0) {
    die_without_partial(sig);
    return;
  }
  g_run_signal = sig;
}

int cmd_run(int argc, char** argv) {
  CLI::App app{"Simulate one scene and write an HDF5 (H5MD 1.1) file with what it measures.", "fallens run"};
  std::string scene_path, output;
  uint64_t seed = 0;
  bool quiet = false;
  app.add_option("scene", scene_path, "scene YAML file (see scenes/duran1996.yaml)")->required();
  const CLI::Option* output_option = app.add_option("-o,--output", output, "output file (default: the scene file's name with .h5 for .yaml, in the working directory)");
  const CLI::Option* seed_option = app.add_option("--seed", seed, "override the scene's seed (0 .. 2^64-1)")
                                       ->check(CLI::Validator(
                                           [](const std::string& v) {
                                             if (v.find('-') != std::string::npos) return "must be >= 0, got " + v;
                                             uint64_t parsed = 0;
                                             return parse_count(v, parsed)
                                                        ? std::string()
                                                        : "must be an integer in 0 .. 18446744073709551615, got " + v;
                                           },
                                           ""))
                                       ->type_name("N");
  app.add_flag("-q,--quiet", quiet, "no progress line");
  if (const int stop = parse_command_line(app, argc, argv, "fallens run"); stop >= 0) return stop;
  if (refused_under_mpirun("'fallens run' simulates one scene on one core",
                                          "run it without mpirun, or put the scene in an ensemble file"))
    return kExitUsage;
  if (is_ensemble_file(scene_path))
    throw std::invalid_argument(scene_path + " is an ensemble file (it names a base scene): run it with "
                                "'mpirun -n N fallens " + scene_path + "'");
  require_named_output(output_option, output);
  if (output.empty()) output = default_output(scene_path);
  if (same_file(output, scene_path))
    throw std::invalid_argument("output " + output + " is the input file: choose another with -o");
  Scene scene = load_scene_file(scene_path);
  if (seed_option->count() > 0) scene.protocol.seed = seed;
  h5::require_writable(output);  // fail now, not after the run
  RunOptions options;
  if (!quiet && isatty(STDERR_FILENO)) {
    options.progress = [](const RunProgress& p) {
      const double done = (p.time - p.t_start) / std::max(p.t_end - p.t_start, 1e-300);
      const double eta = done > 0 ? p.wall_seconds * (1 - done) / done : 0.0;
      std::fprintf(stderr, "\r[fallens] t = %+.4f s of %.3f s, %.3g events/s, ETA %.0f s   ", p.time, p.t_end,
                   p.wall_seconds > 0 ? p.collisions / p.wall_seconds : 0.0, eta);
    };
  }
  options.stop_requested = [] { return g_run_signal != 0; };
  handle_unless_ignored(SIGINT, on_run_signal);
  handle_unless_ignored(SIGTERM, on_run_signal);
  const RunResult result = run_scene(scene, options);
  if (options.progress) std::fprintf(stderr, "\n");
  const char* user = std::getenv("USER");
  remove_partial_on_signal(output);
  write_run_file(output, result, scene_to_yaml(scene), run_file_info(scene, user ? user : "unknown"));
  print_run_summary(result, scene, output);
  if (result.status == "interrupted") return exit_code_for_signal(g_run_signal);
  return result.status == "ok" ? kExitOk : kExitRunsFailed;
}

int cmd_plan(int argc, char** argv) {
  CLI::App app{"Print the expanded run table of an ensemble (index, sweep values, seed); run nothing.", "fallens plan"};
  std::string path;
  app.add_option("ensemble", path, "ensemble YAML file")->required();
  if (const int stop = parse_command_line(app, argc, argv, "fallens plan"); stop >= 0) return stop;
  if (refused_under_mpirun("'fallens plan' is one process", "run it without mpirun")) return kExitUsage;
  std::cout << format_plan(load_ensemble_file(path));
  return kExitOk;
}

int cmd_merge(int argc, char** argv) {
  CLI::App app{"Combine the shard files of one ensemble into the file an unsharded run gives.", "fallens merge"};
  std::string output;
  std::vector<std::string> shards;
  app.add_option("output", output, "merged file")->required();
  app.add_option("shards", shards, "shard files (fallens ENSEMBLE --shard I/N)")->required()->check(CLI::ExistingFile);
  if (const int stop = parse_command_line(app, argc, argv, "fallens merge"); stop >= 0) return stop;
  if (refused_under_mpirun("'fallens merge' is one process", "run it without mpirun"))
    return kExitUsage;
  for (const std::string& shard : shards)
    if (same_file(output, shard))
      throw std::invalid_argument("output " + output + " is also a shard: choose another output file");
  // A merge killed by SIGINT or SIGTERM takes its unfinished file with it (it used to leave
  // OUTPUT.partial-PID): it holds nothing the shards do not.
  remove_partial_on_signal(output);
  handle_unless_ignored(SIGINT, die_without_partial);
  handle_unless_ignored(SIGTERM, die_without_partial);
  return merge_shards(output, shards);
}

// The table an ensemble prints when it ends, read back from its file's /summary: for a job
// whose output went to a batch log, a merged array job, or a file copied from a cluster.
int cmd_summary(int argc, char** argv) {
  CLI::App app{"Print the summary of an ensemble file again: per point Gamma, K mu_w, cracks and the "
               "spectrum's slope, with their errors against run time.", "fallens summary"};
  std::string path;
  app.add_option("file", path, "ensemble HDF5 file (written by mpirun ... fallens ENSEMBLE.yaml or fallens merge)")
      ->required();
  if (const int stop = parse_command_line(app, argc, argv, "fallens summary"); stop >= 0) return stop;
  if (refused_under_mpirun("'fallens summary' is one process", "run it without mpirun")) return kExitUsage;
  if (!fs::exists(path)) throw std::invalid_argument("cannot open '" + path + "': No such file or directory");
  const h5::File file = h5::File::open_read(path);
  const h5::Group root = file.root();
  if (!root.has("summary"))
    throw std::invalid_argument(path + ": no /summary group: not an ensemble file" +
                                std::string(root.has("h5md") ? " (a 'fallens run' file: see tools/plot_run.py)" : ""));
  const int64_t present = root.attr_int("runs_present"), planned = root.attr_int("planned_runs");
  // Only checkpoints in OUTPUT.d/ resume an ensemble: a merge lacking shards is completed by
  // merging again with them.
  const std::string incomplete =
      root.has_attr("merged_files") ? ", incomplete (merge again with every shard, each complete: resume one that is not with --resume --shard I/N)"
      : root.has_attr("shard")      ? ", incomplete (resume with --resume --shard " + root.attr_string("shard") + ")"
                                    : ", incomplete (resume with --resume)";
  std::cout << path << ": ensemble '" << root.attr_string("ensemble") << "', " << present << " of " << planned
            << " runs" << (root.attr_int("complete") != 0 ? "" : incomplete) << "\n"
            << format_summary(read_summary(root.open_group("summary")));
  return kExitOk;
}

// A rank runs one run after another, each allocating and freeing the same few megabytes (its
// particles, its measurements, its file image). By default glibc maps blocks over 128 kB afresh
// each time and returns them at free, so every run faults its pages in again (about a third of
// the time a paper-scene run spends outside its simulation here). Keep freed memory in the heap
// for the next run instead; blocks of 32 MB and more are still mapped and returned. 32 MB is the
// largest threshold every glibc accepts (older ones refuse more); the trim threshold is set only
// once that succeeded, since setting it alone would freeze the mmap threshold at 128 kB. Only a
// speed setting: where it is refused or not glibc, nothing else changes.
void keep_freed_memory() {
#ifdef __GLIBC__
  if (mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1) mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

int cmd_ensemble(int argc, char** argv) {
  CLI::App app{"Run an ensemble: independent runs spread over all MPI ranks, one HDF5 file.", "fallens"};
  std::string path, output, shard;
  EnsembleOptions opt;
  app.add_option("ensemble", path, "ensemble YAML file (see ensembles/)")->required();
  const CLI::Option* output_option =
      app.add_option("-o,--output", output, "output file (default: the ensemble's output key, or its name with .h5)");
  app.add_flag("--resume", opt.resume, "reuse the runs already checkpointed in OUTPUT.d/; exit at once if OUTPUT is complete; "
                 "refuse an existing OUTPUT of another ensemble or shard");
  const CLI::Option* shard_option = app.add_option("--shard", shard, "run only slice I of N (I = 0..N-1), e.g. --shard 0/4");
  app.set_version_flag("--version", "fallens " FALLENS_VERSION);
  if (const int stop = parse_command_line(app, argc, argv, "fallens ENSEMBLE.yaml"); stop >= 0) return stop;
  keep_freed_memory();
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  // Rank 0 simulates in a thread beside its MPI loop, which MPI_THREAD_SINGLE forbids. The
  // lowest level any rank got decides for all, so that no rank is left waiting for the others.
  int lowest = provided;
  MPI_Allreduce(&provided, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (lowest < MPI_THREAD_FUNNELED) {
    if (rank == 0)
      std::fprintf(stderr, "fallens: this MPI library gives thread level %d, below MPI_THREAD_FUNNELED (%d), which "
                   "fallens needs: rank 0 simulates in a thread beside its MPI loop\n", lowest, MPI_THREAD_FUNNELED);
    MPI_Finalize();
    return kExitUsage;
  }
  if (rank != 0) {  // the workers read nothing: rank 0 hands them each run with its scene
    int code = share_plan_verdict("", MPI_COMM_WORLD);
    if (code == kExitOk) code = serve_ensemble(MPI_COMM_WORLD);
    MPI_Finalize();
    return code;
  }
  std::optional<EnsemblePlan> plan;
  std::string error;
  try {
    require_named_output(output_option, output);
    // Given but empty (`--shard "$SHARD"` with SHARD unset) is an error, not the whole ensemble.
    if (shard_option->count() > 0) {
      const auto slash = shard.find('/');
      if (slash == std::string::npos || !parse_count(shard.substr(0, slash), opt.shard) ||
          !parse_count(shard.substr(slash + 1), opt.shards))
        throw std::invalid_argument("--shard: expected I/N with integers I and N, got '" + shard + "'");
      if (opt.shards < 1 || opt.shard >= opt.shards)
        throw std::invalid_argument("--shard: need 0 <= I < N, got '" + shard + "'");
    }
    plan = load_ensemble_file(path);
    opt.output = !output.empty() ? output : !plan->output.empty() ? plan->output : default_output(path);
    // Without -o the name comes from the ensemble (its output key, or NAME.h5): say where.
    const std::string advice = output.empty() ? "choose another with the ensemble's output key, or with -o"
                                              : "choose another with -o";
    if (same_file(opt.output, path))
      throw std::invalid_argument("output " + opt.output + " is the input file: " + advice);
    if (same_file(opt.output, plan->scene_file))
      throw std::invalid_argument("output " + opt.output + " is the ensemble's scene file: " + advice);
    opt.progress_tty = isatty(STDERR_FILENO);
  } catch (const std::exception& e) {  // bad input
    error = e.what();
  }
  int code = share_plan_verdict(error, MPI_COMM_WORLD);
  if (code == kExitOk) {
    try {
      code = run_ensemble(*plan, opt, MPI_COMM_WORLD);
    } catch (const std::exception& e) {  // bad input found while starting
      std::cerr << "fallens: " << e.what() << "\n";
      code = kExitUsage;
    }
  }
  MPI_Finalize();
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string first = argc > 1 ? argv[1] : "";
  if (first.empty() || first == "-h" || first == "--help") {
    std::cout << kOverview;
    return first.empty() ? kExitUsage : kExitOk;
  }
  if (first == "--version") {
    std::cout << "fallens " FALLENS_VERSION "\n";
    return kExitOk;
  }
  try {
    if (first == "run") return cmd_run(argc - 1, argv + 1);
    if (first == "plan") return cmd_plan(argc - 1, argv + 1);
    if (first == "merge") return cmd_merge(argc - 1, argv + 1);
    if (first == "summary") return cmd_summary(argc - 1, argv + 1);
    // A mistyped command ("fallens rn x.yaml") would otherwise be read as an ensemble file name.
    if (first[0] != '-' && first.find_first_of("./") == std::string::npos && !fs::exists(first)) {
      std::cerr << "fallens: unknown command '" << first
                << "' (commands: run, plan, merge, summary, or an ensemble YAML file)\nRun 'fallens --help' for the usage.\n";
      return kExitUsage;
    }
    return cmd_ensemble(argc, argv);
  } catch (const ConfigError& e) {
    std::cerr << "fallens: " << e.what() << "\n";
    return kExitUsage;
  } catch (const h5::Error& e) {
    std::cerr << "fallens: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "fallens: " << e.what() << "\n";
    return kExitUsage;
  }
}
