// Linear FEM (MATH.md §1): assembly of M, K (with A_e, B_p) and sparse Cholesky factorization
// (CHOLMOD supernodal) of K and of the PMI matrix M1 = M/T + C/2 + K T/4 (MATH.md §2), at the
// example robots' default meshes and at about 10x their dof (a finer mesh.size).
// Results: docs/performance.md, section "FEM assembly and factorization".
#include <benchmark/benchmark.h>

#include <Eigen/CholmodSupport>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/robot.hpp"

namespace {

using proprio::codegen::FemModel;
using proprio::codegen::Mesh;
using proprio::codegen::RobotSpec;
using proprio::codegen::SparseMatrix;

struct Case {
  RobotSpec robot;
  Mesh mesh;
  FemModel model;
};

/// robot: "bar" or "pneunet"; refine 0 = the robot file's mesh, 1 = about 10x its dof.
/// Meshed and assembled once per process (gmsh is not what is measured here).
const Case& get_case(const std::string& robot, int refine) {
  static std::map<std::pair<std::string, int>, Case> cache;
  const auto key = std::pair{robot, refine};
  auto it = cache.find(key);
  if (it == cache.end()) {
    Case c;
    c.robot = proprio::codegen::load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/" + robot + ".yaml");
    c.mesh = proprio::codegen::make_mesh(c.robot);
    c.model = proprio::codegen::assemble(c.robot, c.mesh);
    if (refine) {
      // Thin walls (PneuNet) make the dof grow slower than size^-3: shrink the size until the
      // dof are within 20% of 10x the default's.
      const double target = 10.0 * c.model.n();
      double size = c.robot.mesh.size / std::cbrt(10.0);
      for (int attempt = 0; attempt < 5; ++attempt) {
        c.robot.mesh.size = size;
        c.mesh = proprio::codegen::make_mesh(c.robot);
        c.model = proprio::codegen::assemble(c.robot, c.mesh);
        const double ratio = c.model.n() / target;
        if (std::abs(ratio - 1.0) < 0.2) break;
        size *= std::pow(ratio, 0.4);
      }
    }
    it = cache.emplace(key, std::move(c)).first;
  }
  return it->second;
}

const char* kRobots[] = {"bar", "pneunet"};

void label(benchmark::State& state, const Case& c) {
  state.SetLabel(std::string(kRobots[state.range(0)]) + (state.range(1) ? " x10" : " default") + ", " +
                 (c.mesh.element == proprio::codegen::ElementType::tet10 ? "tet10" : "tet4"));
  state.counters["dof"] = c.model.n();
  state.counters["elements"] = c.mesh.element_count();
  state.counters["nnz_K"] = static_cast<double>(c.model.K.nonZeros());
  state.counters["mesh_size_mm"] = 1e3 * c.robot.mesh.size;
}

/// Full assemble(): clamping, M and K, every contact group's A_e and every chamber's B_p.
void BM_Assemble(benchmark::State& state) {
  const Case& c = get_case(kRobots[state.range(0)], static_cast<int>(state.range(1)));
  for (auto _ : state) {
    FemModel model = proprio::codegen::assemble(c.robot, c.mesh);
    benchmark::DoNotOptimize(model.K.valuePtr());
  }
  label(state, c);
}

/// Symbolic analysis (AMD ordering) plus numeric supernodal Cholesky of the clamped K.
void BM_FactorizeK(benchmark::State& state) {
  const Case& c = get_case(kRobots[state.range(0)], static_cast<int>(state.range(1)));
  double fill = 0.0, flops = 0.0;
  for (auto _ : state) {
    Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt(c.model.K);
    if (llt.info() != Eigen::Success) state.SkipWithError("K is not positive definite");
    benchmark::DoNotOptimize(&llt);
    fill = llt.cholmod().lnz;  // nnz(L) and flop count of the chosen ordering (CHOLMOD's analysis)
    flops = llt.cholmod().fl;
  }
  label(state, c);
  state.counters["nnz_L"] = fill;
  state.counters["Gflop"] = 1e-9 * flops;
}

/// Numeric refactorization only (symbolic analysis reused), of the PMI matrix M1 (MATH.md §2).
void BM_RefactorizeM1(benchmark::State& state) {
  const Case& c = get_case(kRobots[state.range(0)], static_cast<int>(state.range(1)));
  const double T = c.model.dt;
  const SparseMatrix M1 = c.model.M / T + 0.5 * c.model.C() + (T / 4) * c.model.K;
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt;
  llt.analyzePattern(M1);
  for (auto _ : state) {
    llt.factorize(M1);
    if (llt.info() != Eigen::Success) state.SkipWithError("M1 is not positive definite");
  }
  label(state, c);
}

/// One solve with the factor of K (a static load case).
void BM_SolveK(benchmark::State& state) {
  const Case& c = get_case(kRobots[state.range(0)], static_cast<int>(state.range(1)));
  const Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt(c.model.K);
  const Eigen::VectorXd f = c.model.contacts.back().A_e * Eigen::Vector3d(0.0, 1e-2, 0.0);
  Eigen::VectorXd u(c.model.n());
  for (auto _ : state) {
    u = llt.solve(f);
    benchmark::DoNotOptimize(u.data());
  }
  label(state, c);
}

void args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"robot", "x10"})->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1});
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_Assemble)->Apply(args);
BENCHMARK(BM_FactorizeK)->Apply(args);
BENCHMARK(BM_RefactorizeM1)->Apply(args);
BENCHMARK(BM_SolveK)->Apply(args);

}  // namespace

BENCHMARK_MAIN();
