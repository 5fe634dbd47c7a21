// Simulation speed of the execute stage: simulated seconds per wall second (target >= 5x real time on one
// core for the hand + a 16-piece object), and planning time of the pick trajectory. Prints JSON.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "datasets/core/json_io.h"
#include "execute/grasp_input.h"
#include "execute/simulation.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;

int main(int argc, char** argv) {
  int repeats = 3;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--repeats") == 0) repeats = std::atoi(argv[i + 1]);
  const fs::path dir = fs::temp_directory_path() / ("pong_bench_execute_" + std::to_string(::getpid()));
  pong::Json out = {{"benchmark", "execute"}, {"repeats", repeats}, {"cases", pong::Json::array()}};
  for (int pieces : {1, 16}) {
    const auto tg = test_support::make_sphere_grasp(dir / std::to_string(pieces), 0.035, 0.1, Eigen::Vector3d::Zero(), pieces);
    const GraspsFile file = read_grasps_file(tg.grasps_json);
    std::unique_ptr<pong::grasp::RobotModel> hand;
    const PreparedGrasp p = prepare_grasp(file, file.grasps[0], load_convex_pieces(tg.hulls), tg.mass_kg, 0.01, hand);
    for (bool perturb : {false, true}) {
      PickupOptions o;
      o.perturb = perturb;
      o.stop_on_failure = false;  // always the full 3 s
      // Wall-clock and CPU-time ratios: on a loaded shared machine the CPU-time one is the per-core speed.
      double best = 0, best_cpu = 0, sim = 0;
      bool success = false;
      for (int r = 0; r < repeats; ++r) {
        timespec c0, c1;
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
        const PickupResult res = simulate_pickup(p.scene, o);
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
        const double cpu = (c1.tv_sec - c0.tv_sec) + 1e-9 * (c1.tv_nsec - c0.tv_nsec);
        best = std::max(best, res.simulated_s / res.wall_s);
        best_cpu = std::max(best_cpu, res.simulated_s / cpu);
        sim = res.simulated_s;
        success = res.success;
      }
      out["cases"].push_back({{"object", "sphere r=3.5 cm"}, {"pieces", pieces}, {"perturbed", perturb},
                              {"simulated_s", sim}, {"success", success}, {"best_realtime_factor_wall", best},
                              {"best_realtime_factor_cpu", best_cpu}});
    }
  }
  fs::remove_all(dir);
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
