// fallens-bench: engine speed and memory, printed as `name value unit` lines (not a test).
//   paper.*  the paper's scene (N = 1562, L = 20.2 d, relaxation 0.05 s then 0.1 s of fall)
//   size.N.* elastic relaxation on the piston at 80 layers, width scaled to give N
// Events are collisions (pair, wall, piston). The engine's other events, particles leaving
// their neighbour-list shells (what cell crossings were before neighbour lists), are reported
// on their own as paper.cell_crossings_per_s.
//   machine.* the machine the figures were measured on, printed first: its CPU (a `#` line,
//            from /proc/cpuinfo) and the clock its core ran at (machine.core_ghz, again at the
//            end as machine.core_ghz_end: on a shared VM it moves with the host's load), since
//            a shared VM may be moved to other hardware between sessions; paper.cycles_per_event
//            is the paper scene's time per event in cycles of the first clock; and, with the size
//            series up to 10^6, what one cache miss costs over a buffer the size of the
//            N = 10^6 engine's data: the latency of a dependent load, and the time per load
//            when many independent ones are in flight
// Each figure is the median of --repeat runs (default 3).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"

using namespace fallens;
using Clock = std::chrono::steady_clock;

static double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static Scene paper_scene() {
  Scene s;  // the defaults are the paper's simulation values (Fig. 3b)
  s.particles.count = 1562;
  s.width = 20.2 * s.particles.diameter;
  s.protocol.t_relax = 0.05;
  s.protocol.t_end = 0.1;
  return s;
}

struct PaperFigures { double events_per_s, shell_crossings_per_s, wall_s, events, bytes; };

static PaperFigures run_paper(uint64_t seed) {
  Scene s = paper_scene();
  s.protocol.seed = seed;
  const ParticleArrays init = build_initial_state(s);
  Engine engine(s, init);
  const auto t0 = Clock::now();
  const StopReason stop = engine.run();
  const double wall = seconds_since(t0);
  if (!stop.ok()) std::fprintf(stderr, "paper scene stopped: %s\n", stop.message.c_str());
  const auto& c = engine.counters();
  return {c.collisions() / wall, c.shell_crossings / wall, wall, static_cast<double>(c.collisions()),
          static_cast<double>(engine.bytes())};
}

struct SizeFigures { double events_per_s, bytes_per_particle, setup_s; int64_t n, events_timed; };

static SizeFigures run_size(int64_t n_target, double timed_per_particle) {
  Scene s = paper_scene();
  const double d = s.particles.diameter, sp = s.protocol.lattice_spacing;
  // A width of (k + 1/2) s holds k particles in every row, the odd rows' s/2 shift included,
  // and leaves nothing over (0.005 d beside each wall, as the paper's 20.2 d): 80 layers hold
  // N = 80 k (10^6 for k = 12500). Until session 13 it was k s + d, which left 0.5-1 d at the
  // right wall alone; the lattice is centred since, which would have moved that scene.
  const int64_t k = std::max<int64_t>(2, (n_target / 40 + 1) / 2);
  s.width = (static_cast<double>(k) + 0.5) * sp * d;
  s.particles.count = lattice_count(s.width, d, sp, 80);
  s.protocol.t_relax = 10.0;  // stay in the elastic relaxation phase throughout
  s.protocol.t_end = 0.0;
  const auto t_setup = Clock::now();
  const ParticleArrays init = build_initial_state(s);
  Engine engine(s, init);
  const double setup = seconds_since(t_setup);
  const double n = static_cast<double>(s.particles.count);
  double t = -s.protocol.t_relax;
  const auto advance_events = [&](double per_particle) {
    const int64_t goal = engine.counters().collisions() + static_cast<int64_t>(per_particle * n);
    while (engine.counters().collisions() < goal) {
      t += 2e-4;
      engine.run_until(t);
    }
  };
  advance_events(2.0);  // warm-up: leave the lattice's first ordered collisions behind
  const int64_t e0 = engine.counters().collisions();
  const auto t0 = Clock::now();
  advance_events(timed_per_particle);
  const double wall = seconds_since(t0);
  const int64_t timed = engine.counters().collisions() - e0;
  return {static_cast<double>(timed) / wall, engine.bytes() / n, setup, s.particles.count, timed};
}

// The core's clock, from a chain of dependent 64-bit multiplies: 3 cycles each on every x86-64
// core of the last fifteen years (Intel since Nehalem, AMD Zen), whatever the turbo or the
// hypervisor do to the nominal frequency. 0 where that does not hold (other architectures).
static double core_clock_ghz() {
#if defined(__x86_64__)
  std::vector<double> samples;
  for (int s = 0; s < 3; ++s) {
    uint64_t x = 3, k = 5;
    constexpr int kRounds = 2000000;
    const auto t0 = Clock::now();
    for (int r = 0; r < kRounds; ++r)
      asm volatile(
          "imul %1, %0\n\timul %1, %0\n\timul %1, %0\n\timul %1, %0\n\timul %1, %0\n\t"
          "imul %1, %0\n\timul %1, %0\n\timul %1, %0\n\timul %1, %0\n\timul %1, %0"
          : "+r"(x)
          : "r"(k));
    samples.push_back(3.0 * 10.0 * kRounds / seconds_since(t0) * 1e-9);
  }
  return *std::max_element(samples.begin(), samples.end());  // the least disturbed sample
#else
  return 0.0;
#endif
}

static std::string cpu_model() {
  FILE* f = std::fopen("/proc/cpuinfo", "r");
  if (!f) return "unknown";
  char line[512];
  std::string model = "unknown";
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, "model name", 10) != 0) continue;
    const char* colon = std::strchr(line, ':');
    if (colon) model = std::string(colon + 2, std::strcspn(colon + 2, "\n"));
    break;
  }
  std::fclose(f);
  return model;
}

struct MemoryFigures { double dependent_ns, independent_ns; };

// Random cache lines of a `bytes` buffer: a pointer chase through one random cycle (each load
// waits for the one before), then loads at precomputed random lines (all independent).
static MemoryFigures probe_memory(size_t bytes) {
  constexpr size_t kLine = 64 / sizeof(uint64_t);
  const size_t lines = bytes / 64;
  std::vector<uint64_t> buffer(lines * kLine);
  std::mt19937_64 rng(12345);
  std::vector<uint32_t> order(lines);
  for (size_t i = 0; i < lines; ++i) order[i] = static_cast<uint32_t>(i);
  for (size_t i = lines - 1; i > 0; --i) std::swap(order[i], order[rng() % i]);  // Sattolo: one cycle
  for (size_t i = 0; i < lines; ++i) buffer[order[i] * kLine] = order[(i + 1) % lines] * kLine;
  constexpr int kSteps = 2000000;
  uint64_t at = 0;
  auto t0 = Clock::now();
  for (int k = 0; k < kSteps; ++k) at = buffer[at];
  const double dependent = seconds_since(t0) / kSteps * 1e9;
  std::vector<uint32_t> targets(10000000);
  for (uint32_t& t : targets) t = static_cast<uint32_t>((rng() % lines) * kLine);
  uint64_t sum = at;
  t0 = Clock::now();
  for (uint32_t t : targets) sum += buffer[t];
  const double independent = seconds_since(t0) / static_cast<double>(targets.size()) * 1e9;
  if (sum == 42) std::printf("#\n");  // keeps the loads
  return {dependent, independent};
}

int main(int argc, char** argv) {
  int repeat = 3;
  bool sizes = true;
  int64_t max_n = 1000000;
  int64_t only_n = 0;
  double timed_per_particle = 10.0;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--repeat") && a + 1 < argc) repeat = std::max(1, std::atoi(argv[++a]));
    else if (!std::strcmp(argv[a], "--paper-only")) sizes = false;
    else if (!std::strcmp(argv[a], "--max-n") && a + 1 < argc) max_n = std::atoll(argv[++a]);
    else if (!std::strcmp(argv[a], "--size") && a + 1 < argc) only_n = std::atoll(argv[++a]);
    else if (!std::strcmp(argv[a], "--events-per-particle") && a + 1 < argc)
      timed_per_particle = std::max(0.1, std::atof(argv[++a]));
    else {
      std::printf("usage: fallens-bench [--repeat R] [--paper-only] [--max-n N] [--size N]\n"
                  "                     [--events-per-particle E]\n"
                  "Prints engine figures as `name value unit`, medians over R runs.\n"
                  "  --size N  only the size series point N (1000, 10000, 100000 or 1000000)\n"
                  "  --events-per-particle E  collisions timed per particle in the size series\n"
                  "            (default 10; bench/cache_lines.sh differences two values)\n");
      return std::strcmp(argv[a], "--help") ? 2 : 0;
    }
  }
  std::printf("# cpu %s\n", cpu_model().c_str());
  const double ghz = core_clock_ghz();
  if (ghz > 0.0) std::printf("machine.core_ghz %.3g GHz\n", ghz);
  std::fflush(stdout);
  std::vector<double> eps, cps, wall;
  PaperFigures last{};
  if (only_n == 0) {
    for (int r = 0; r < repeat; ++r) {
      last = run_paper(1 + r);
      eps.push_back(last.events_per_s);
      cps.push_back(last.shell_crossings_per_s);
      wall.push_back(last.wall_s);
    }
    std::printf("paper.events_per_s %.4g events/s\n", median(eps));
    std::printf("paper.cell_crossings_per_s %.4g shell-crossings/s\n", median(cps));
    std::printf("paper.wall_s %.4g s\n", median(wall));
    std::printf("paper.events %.6g events\n", last.events);
    std::printf("paper.bytes_per_particle %.4g B\n", last.bytes / 1562.0);
    if (ghz > 0.0) std::printf("paper.cycles_per_event %.4g cycles\n", ghz * 1e9 / median(eps));
    std::fflush(stdout);
  }
  const auto print_end_clock = [] {
    if (const double end = core_clock_ghz(); end > 0.0) std::printf("machine.core_ghz_end %.3g GHz\n", end);
  };
  if (!sizes) {
    print_end_clock();
    return 0;
  }
  double rate_1000 = 0.0, rate_1000000 = 0.0, bytes_1000000 = 0.0;
  for (int64_t n : {int64_t{1000}, int64_t{10000}, int64_t{100000}, int64_t{1000000}}) {
    if (n > max_n) break;
    if (only_n != 0 && n != only_n) continue;
    std::vector<double> rate, setup;
    SizeFigures f{};
    for (int r = 0; r < repeat; ++r) {
      f = run_size(n, timed_per_particle);
      rate.push_back(f.events_per_s);
      setup.push_back(f.setup_s);
    }
    std::printf("size.%lld.particles %lld particles\n", (long long)n, (long long)f.n);
    std::printf("size.%lld.events_per_s %.4g events/s\n", (long long)n, median(rate));
    std::printf("size.%lld.bytes_per_particle %.4g B\n", (long long)n, f.bytes_per_particle);
    std::printf("size.%lld.setup_s %.4g s\n", (long long)n, median(setup));
    std::printf("size.%lld.events_timed %lld events\n", (long long)n, (long long)f.events_timed);
    std::fflush(stdout);
    if (n == 1000) rate_1000 = median(rate);
    if (n == 1000000) {
      rate_1000000 = median(rate);
      bytes_1000000 = f.bytes_per_particle * static_cast<double>(f.n);
    }
  }
  if (rate_1000 > 0.0 && rate_1000000 > 0.0) {
    std::printf("size.ratio_1000000_to_1000 %.3g\n", rate_1000000 / rate_1000);
    std::printf("size.1000000.extra_ns_per_event %.4g ns\n", 1e9 / rate_1000000 - 1e9 / rate_1000);
  }
  if (bytes_1000000 > 0.0) {
    const MemoryFigures m = probe_memory(static_cast<size_t>(bytes_1000000));
    std::printf("machine.dependent_miss_ns %.4g ns\n", m.dependent_ns);
    std::printf("machine.independent_miss_ns %.4g ns\n", m.independent_ns);
  }
  print_end_clock();
  return 0;
}
