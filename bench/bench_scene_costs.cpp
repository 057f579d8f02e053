// fallens-scene-costs: a scene pays only for what it uses (not a test). Events/s of the paper's
// scene against variants that remove one feature, medians of --repeat runs taken in rotation:
//   friction off (mu = mu_w = 0: no spin updates; different physics, so fewer/more events),
//   uniform walls vs the same walls as a banded friction map (same physics, banded lookup),
//   all observers off vs every measurement on.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "fallens/run.hpp"
#include "fallens/scene_yaml.hpp"

using namespace fallens;

int main(int argc, char** argv) {
  std::string scene_path = "scenes/duran1996.yaml";
  int repeat = 5;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--scene") && a + 1 < argc) scene_path = argv[++a];
    else if (!std::strcmp(argv[a], "--repeat") && a + 1 < argc) repeat = std::max(1, std::atoi(argv[++a]));
    else {
      std::printf("usage: fallens-scene-costs [--scene FILE] [--repeat R]\n");
      return std::strcmp(argv[a], "--help") ? 2 : 0;
    }
  }
  Scene paper = load_scene_file(scene_path);
  paper.measure = MeasurementSpec{};  // observers off unless a variant turns them on

  std::vector<std::pair<std::string, Scene>> variants;
  variants.emplace_back("paper", paper);
  Scene smooth = paper;
  smooth.pair.mu = 0.0;
  smooth.left_wall = WallFrictionMap({paper.left_wall.base().eps, 0.0, paper.left_wall.base().beta0});
  smooth.right_wall = WallFrictionMap({paper.right_wall.base().eps, 0.0, paper.right_wall.base().beta0});
  variants.emplace_back("friction_off", smooth);
  Scene banded = paper;
  // The same coefficients as bands covering the whole wall: identical physics, banded lookup.
  for (auto* wall : {&banded.left_wall, &banded.right_wall}) {
    const ContactCoefficients c = wall->base();
    WallFrictionMap m(ContactCoefficients{c.eps, c.mu, c.beta0});
    for (int k = 0; k < 40; ++k) m.add_band({-1.0 + 0.05 * k, -1.0 + 0.05 * (k + 1), {c.eps, c.mu * (1.0 + 1e-15 * (k % 2)), c.beta0}});
    *wall = m;
  }
  variants.emplace_back("friction_map", banded);
  Scene observed = paper;
  observed.measure.packing.enabled = observed.measure.pressure.enabled = observed.measure.top.enabled = true;
  observed.measure.cracks.enabled = observed.measure.energy.enabled = observed.measure.snapshots.enabled = true;
  variants.emplace_back("observers_on", observed);

  std::map<std::string, std::vector<double>> rate, all_rate;
  std::map<std::string, double> events, crossings;
  for (int r = 0; r < repeat; ++r) {
    for (const auto& [name, scene] : variants) {
      const RunResult res = run_scene(scene);
      const double ev = double(res.pair_collisions + res.wall_collisions + res.piston_collisions);
      rate[name].push_back(ev / res.cpu_seconds);
      // Collisions plus shell crossings: the work per event differs when the physics does.
      all_rate[name].push_back((ev + double(res.shell_crossings)) / res.cpu_seconds);
      events[name] = ev;
      crossings[name] = double(res.shell_crossings);
    }
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  const double base = median(rate["paper"]);
  for (const auto& [name, scene] : variants) {
    const double m = median(rate[name]);
    std::printf("costs.%s.events_per_cpu_s %.4g events/s\n", name.c_str(), m);
    std::printf("costs.%s.events %.6g events\n", name.c_str(), events[name]);
    std::printf("costs.%s.ratio_to_paper %.3f x\n", name.c_str(), m / base);
    std::printf("costs.%s.shell_crossings %.6g crossings\n", name.c_str(), crossings[name]);
    std::printf("costs.%s.collisions_and_crossings_per_cpu_s %.4g events/s\n", name.c_str(), median(all_rate[name]));
  }
  return 0;
}
