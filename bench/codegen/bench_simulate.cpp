// Full-order simulator (MATH.md §2): one PMI step (u_k = A_e f + B_p p, two sparse
// matrix-vector products, one CHOLMOD solve with reused workspace) and the simulator's setup
// (M1 and M2 built, M1 analysed and factored), at the example robots' default meshes and at
// about 10x their dof. Results: docs/performance.md, "PMI step".
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/simulate.hpp"

namespace {

namespace pc = proprio::codegen;

const char* kRobots[] = {"bar", "pneunet"};

struct Model {
  pc::RobotSpec robot;
  pc::FemModel model;
};

/// Meshed (gmsh) and assembled once per process; what is measured is the simulator only.
const Model& model(int robot, bool finer) {
  static std::map<std::pair<int, bool>, std::unique_ptr<Model>> cache;
  auto& slot = cache[{robot, finer}];
  if (!slot) {
    slot = std::make_unique<Model>();
    slot->robot = pc::load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/" + kRobots[robot] + ".yaml");
    // The ~10x meshes of docs/performance.md's FEM section (bench_fem searches these sizes so
    // that the free dof are within 20% of 10x the default's; reused so both tables agree).
    if (finer) slot->robot.mesh.size = robot == 0 ? 1.64e-3 : 2.12e-3;
    slot->model = pc::assemble(slot->robot, pc::make_mesh(slot->robot));
  }
  return *slot;
}

void describe(benchmark::State& state, const Model& m) {
  state.SetLabel(std::string(kRobots[state.range(0)]) + (state.range(1) ? " ~x10" : " default"));
  state.counters["dof"] = m.model.n();
  state.counters["mesh_size_mm"] = 1e3 * m.robot.mesh.size;
  state.counters["nnz_K"] = static_cast<double>(m.model.K.nonZeros());
}

void BM_PmiStep(benchmark::State& state) {
  const Model& m = model(static_cast<int>(state.range(0)), state.range(1) != 0);
  pc::PmiSimulator sim(m.model, m.model.contacts.empty() ? -1 : 0);
  const Eigen::Vector3d f(1e-3, -2e-3, 5e-4);
  const Eigen::VectorXd p = Eigen::VectorXd::Constant(m.model.p(), 1e3);
  for (auto _ : state) {
    sim.step(f, p);
    benchmark::DoNotOptimize(sim.x().data());
  }
  describe(state, m);
}

void BM_PmiSetup(benchmark::State& state) {
  const Model& m = model(static_cast<int>(state.range(0)), state.range(1) != 0);
  for (auto _ : state) {
    pc::PmiSimulator sim(m.model, m.model.contacts.empty() ? -1 : 0);
    benchmark::DoNotOptimize(&sim);
  }
  describe(state, m);
}

}  // namespace

BENCHMARK(BM_PmiStep)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PmiSetup)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
