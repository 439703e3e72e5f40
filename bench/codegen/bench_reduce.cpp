// Balanced model reduction (MATH.md §3): time and peak memory of `reduce_robot`.
//  - Examples: all 10 bar cases plus the PneuNet at the robot files' default meshes (automatic
//    route), reduction alone and with the a-posteriori errors.
//  - Scale: the PneuNet's tip case at finer meshes, n from about 1,000 to 100,000 dof (Ritz
//    route), plus the dense route where it fits; memory is the process high-water mark, reset
//    before each run (/proc/self/clear_refs), so each size reports its own peak.
// Results: docs/performance.md, section "Balanced model reduction".
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/robot.hpp"

namespace {

namespace pc = proprio::codegen;

struct Model {
  pc::RobotSpec robot;
  pc::FemModel fem;
};

pc::RobotSpec load(const std::string& name) {
  return pc::load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/" + name + ".yaml");
}

/// `name` at the default mesh (target_dof 0) or at a mesh size searched so that n is within 15%
/// of target_dof. Cached per process (meshing is not what is measured).
const Model& model(const std::string& name, int target_dof) {
  static std::map<std::pair<std::string, int>, Model> cache;
  const auto key = std::pair{name, target_dof};
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  Model m;
  m.robot = load(name);
  m.fem = pc::assemble(m.robot, pc::make_mesh(m.robot));
  if (target_dof > 0) {
    double size = m.robot.mesh.size * std::cbrt(static_cast<double>(m.fem.n()) / target_dof);
    for (int attempt = 0; attempt < 6; ++attempt) {
      m.robot.mesh.size = size;
      m.fem = pc::assemble(m.robot, pc::make_mesh(m.robot));
      const double ratio = static_cast<double>(m.fem.n()) / target_dof;
      if (std::abs(ratio - 1.0) < 0.15) break;
      size *= std::pow(ratio, 0.4);
    }
  }
  return cache.emplace(key, std::move(m)).first->second;
}

void reset_peak_memory() {
  // Linux: writing 5 resets the peak resident set size (VmHWM) to the current one.
  std::ofstream("/proc/self/clear_refs") << "5";
}

void run(benchmark::State& state, const Model& m, pc::RobotReductionOptions o) {
  o.robot = m.robot.name;
  pc::ReductionResult res;
  for (auto _ : state) {
    reset_peak_memory();
    res = pc::reduce_robot(m.fem, o);
    benchmark::DoNotOptimize(res.cases.data());
  }
  state.counters["n"] = m.fem.n();
  state.counters["cases"] = static_cast<double>(res.cases.size());
  state.counters["r_max"] = 0;
  double fe = 0, te = 0;
  for (const auto& c : res.cases) {
    state.counters["r_max"] = std::max<double>(state.counters["r_max"], c.r);
    fe = std::max(fe, c.freq_error_max);
    te = std::max(te, c.time_error_rel_rms);
  }
  state.counters["modes"] = res.models.front().modes_used;
  state.counters["peak_MiB"] = static_cast<double>(pc::peak_memory_bytes()) / (1024.0 * 1024.0);
  if (o.compute_errors) {
    state.counters["freq_err"] = fe;
    state.counters["time_err"] = te;
  }
}

/// All 10 bar cases + the PneuNet at default meshes; arg 0 = reduction only, 1 = with errors.
void BM_ReduceExamples(benchmark::State& state) {
  const Model& bar = model("bar", 0);
  const Model& pneunet = model("pneunet", 0);
  for (auto _ : state) {
    reset_peak_memory();
    double n = 0;
    for (const Model* m : {&bar, &pneunet}) {
      pc::RobotReductionOptions o = pc::robot_reduction_options(m->robot);
      o.compute_errors = state.range(0) != 0;
      const auto res = pc::reduce_robot(m->fem, o);
      n += static_cast<double>(res.cases.size());
    }
    state.counters["cases"] = n;
  }
  state.counters["peak_MiB"] = static_cast<double>(pc::peak_memory_bytes()) / (1024.0 * 1024.0);
}
BENCHMARK(BM_ReduceExamples)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

/// PneuNet tip case at about state.range(0) dof, Ritz route; range(1) = 1 adds the errors.
void BM_ReduceScaleRitz(benchmark::State& state) {
  const Model& m = model("pneunet", static_cast<int>(state.range(0)));
  pc::RobotReductionOptions o = pc::robot_reduction_options(m.robot);
  o.reduction.route = pc::ReductionRoute::ritz;
  o.compute_errors = state.range(1) != 0;
  run(state, m, o);
}
BENCHMARK(BM_ReduceScaleRitz)
    ->Args({1000, 0})
    ->Args({3000, 0})
    ->Args({10000, 0})
    ->Args({30000, 0})
    ->Args({100000, 0})
    ->Args({1000, 1})
    ->Args({10000, 1})
    ->Args({30000, 1})
    ->Args({100000, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

/// The dense (exact) route where it fits, for comparison with the Ritz route at the same n.
void BM_ReduceScaleDense(benchmark::State& state) {
  const Model& m = model("pneunet", static_cast<int>(state.range(0)));
  pc::RobotReductionOptions o = pc::robot_reduction_options(m.robot);
  o.reduction.route = pc::ReductionRoute::dense;
  o.compute_errors = false;
  run(state, m, o);
}
BENCHMARK(BM_ReduceScaleDense)->Arg(1000)->Arg(2000)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
