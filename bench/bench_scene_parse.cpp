// fallens-parse-bench: what reading configuration costs (not a test). Each run of an ensemble
// costs a scene validation on rank 0 when the plan is made, and a parse of its canonical scene
// text on the rank that runs it; for runs of a few milliseconds that is a share of the run.
// Prints, as `name value unit`, medians over --repeat rounds:
//   parse.paper_us       parse_scene_text of the paper scene's canonical text, one call
//   parse.tiny_us        the same for the tiny bench scene (ensembles of 2000 such runs)
//   plan.seeds_us_per_run  load_ensemble_file of the paper scene with --seeds seeds, per run
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

#include "fallens/ensemble_plan.hpp"
#include "fallens/scene_yaml.hpp"

using namespace fallens;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <class F>
double seconds(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Microseconds a parse of `text` takes, the median over `repeat` rounds of `calls` calls.
double parse_us(const std::string& text, int repeat, int calls) {
  std::vector<double> us;
  for (int k = 0; k < repeat; ++k)
    us.push_back(1e6 / calls * seconds([&] {
      for (int c = 0; c < calls; ++c) (void)parse_scene_text(text, "bench.yaml");
    }));
  return median(us);
}

}  // namespace

int main(int argc, char** argv) {
  std::string source = ".";
  int repeat = 5;
  long seeds = 20000;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--source") && a + 1 < argc) source = argv[++a];
    else if (!std::strcmp(argv[a], "--repeat") && a + 1 < argc) repeat = std::max(1, std::atoi(argv[++a]));
    else if (!std::strcmp(argv[a], "--seeds") && a + 1 < argc) seeds = std::max(1L, std::atol(argv[++a]));
    else {
      std::printf("usage: fallens-parse-bench [--source DIR] [--repeat R] [--seeds N]\n"
                  "  DIR holds scenes/duran1996.yaml and bench/ensemble-tiny-2000.yaml (default .)\n");
      return std::strcmp(argv[a], "--help") ? 2 : 0;
    }
  }
  try {
    const std::string paper_path = source + "/scenes/duran1996.yaml";
    const std::string paper = scene_to_yaml(load_scene_file(paper_path));
    const EnsemblePlan tiny = load_ensemble_file(source + "/bench/ensemble-tiny-2000.yaml");
    const std::string tiny_scene = tiny.runs.front().scene_yaml;

    const std::string ensemble = (std::filesystem::temp_directory_path() /
                                  ("fallens-parse-bench-" + std::to_string(::getpid()) + ".yaml")).string();
    std::ofstream(ensemble) << "name: parse-bench\nscene_file: "
                            << std::filesystem::absolute(paper_path).string() << "\nseeds: {count: " << seeds
                            << "}\n";
    struct Removed {  // the temporary file goes however the plans end
      std::string path;
      ~Removed() {
        std::error_code ignored;
        std::filesystem::remove(path, ignored);
      }
    } removed{ensemble};
    std::vector<double> plan_us;
    for (int k = 0; k < repeat; ++k)
      plan_us.push_back(1e6 / double(seeds) * seconds([&] { (void)load_ensemble_file(ensemble); }));

    std::printf("parse.paper_us %.1f us\n", parse_us(paper, repeat, 2000));
    std::printf("parse.tiny_us %.1f us\n", parse_us(tiny_scene, repeat, 2000));
    std::printf("plan.seeds %ld runs\n", seeds);
    std::printf("plan.seeds_us_per_run %.1f us\n", median(plan_us));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fallens-parse-bench: %s\n", e.what());
    return 1;
  }
}
