// embed_search: load a compiled map, put five UAVs in it and run ten control steps with the
// runtime's simulated sensor. Usage: embed_search MAP.dmap [STEPS]
#include <cstdio>
#include <cstdlib>
#include <diffeomap/error.hpp>
#include <diffeomap/runtime/map.hpp>
#include <diffeomap/runtime/swarm.hpp>
#include <random>

int main(int argc, char** argv) {
  namespace rt = diffeomap::runtime;
  if (argc < 2) {
    std::fprintf(stderr, "usage: embed_search MAP.dmap [STEPS]\n");
    return 2;
  }
  try {
    const auto map = rt::Map::load(argv[1]);
    const int steps = argc > 2 ? std::atoi(argv[2]) : 10;

    rt::SwarmParams params;  // Table 1 defaults: km, s, km/s
    params.target_means = {{1.5, 1.5}, {8.5, 1.5}, {5, 5.8}, {1.5, 8.5}, {8.5, 8.5}, {5, 9}};

    // Five UAVs at random free positions (fixed seed).
    std::mt19937_64 rng(1);
    const diffeomap::Box2 box = map->free_space().box();
    std::uniform_real_distribution<double> ux(box.min.x(), box.max.x()), uy(box.min.y(), box.max.y());
    std::vector<rt::UavState> uavs;
    while (uavs.size() < 5) {
      rt::UavState u;
      u.position = {ux(rng), uy(rng)};
      if (map->free_space().contains(u.position)) uavs.push_back(u);
    }

    rt::Swarm swarm(map, params, uavs);
    for (int k = 0; k < steps; ++k) {
      const rt::StepReport r = swarm.step(swarm.cell_centre_sensor(params.target_means));
      for (const auto& d : r.declared)
        std::printf("step %d: UAV %d declares a target at (%.2f, %.2f) km\n", d.step, d.uav,
                    d.position.x(), d.position.y());
    }
    for (int i = 0; i < swarm.size(); ++i) {
      const rt::UavState& u = swarm.uavs()[i];
      std::printf("UAV %d at (%.3f, %.3f) km, heading %.2f rad, stage T%d\n", i, u.position.x(),
                  u.position.y(), u.heading_rad, static_cast<int>(u.stage));
    }
    std::printf("ok: %d steps\n", swarm.steps());
    return 0;
  } catch (const diffeomap::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
