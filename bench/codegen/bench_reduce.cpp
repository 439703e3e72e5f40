// Balanced model reduction (MATH.md §3): time and peak memory of `reduce_robot`.
//  - Examples: all 10 bar cases plus the PneuNet at the robot files' default meshes (automatic
//    route), reduction alone and with the a-posteriori errors.
//  - Scale: the PneuNet's tip case at finer meshes, n from about 1,000 to 100,000 dof (Ritz
//    route, with errors; time per phase as counters), plus the dense route where it fits; memory
//    is the process high-water mark, reset before each run (/proc/self/clear_refs), so each size
//    reports its own peak (model_MiB: what the mesh and FEM matrices held before).
//  - ADI cost: one complex sparse LU of s^2 M + s C + K at the same sizes (one ADI shift).
// Not part of the test run. Sweep and plot: bench/codegen/reduce_scale.sh.
// Results: docs/performance.md, section "Balanced model reduction".
#include <benchmark/benchmark.h>

#include <Eigen/SparseLU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <ctime>
#include <fstream>
#include <numbers>
#include <string>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/robot.hpp"

namespace {

namespace pc = proprio::codegen;

struct Model {
  pc::RobotSpec robot;
  pc::FemModel fem;
  double mesh_s = 0.0;  // meshing + assembly of the accepted mesh (not part of the reduction)
};

pc::RobotSpec load(const std::string& name) {
  return pc::load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/" + name + ".yaml");
}

/// `name` at the default mesh (target_dof 0) or at a mesh size searched so that n is within 15%
/// of target_dof: n ~ size^-e, e fitted (secant in log-log) from the last two meshes (the
/// PneuNet's 2 mm walls make e well below 3 for coarse meshes).
Model make_model(const std::string& name, int target_dof) {
  Model m;
  m.robot = load(name);
  auto build = [&] {
    const auto t0 = std::chrono::steady_clock::now();
    m.fem = pc::assemble(m.robot, pc::make_mesh(m.robot));
    m.mesh_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  build();
  if (target_dof > 0) {
    double size0 = m.robot.mesh.size, n0 = m.fem.n(), e = 1.5;
    for (int attempt = 0; attempt < 6 && std::abs(m.fem.n() / static_cast<double>(target_dof) - 1.0) >= 0.15;
         ++attempt) {
      const double size = size0 * std::pow(n0 / target_dof, 1.0 / e);
      m.robot.mesh.size = size;
      build();
      const double n1 = m.fem.n();
      if (std::abs(std::log(size / size0)) > 1e-3) e = std::clamp(-std::log(n1 / n0) / std::log(size / size0), 1.0, 3.0);
      size0 = size;
      n0 = n1;
    }
  }
  return m;
}

void reset_peak_memory() {
  // Linux: writing 5 resets the peak resident set size (VmHWM) to the current one.
  std::ofstream("/proc/self/clear_refs") << "5";
}

/// Current resident set size (VmRSS), bytes.
double resident_bytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return 1024.0 * std::stod(line.substr(6));
  return 0.0;
}

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

/// A counter name from a phase name: "modes (Lanczos)" -> "modes_s".
std::string phase_counter(const std::string& phase) {
  std::string key;
  for (char c : phase) {
    if (c == ' ' || c == '(') break;
    key += c == '-' ? '_' : c;
  }
  return key + "_s";
}

void run(benchmark::State& state, const Model& m, pc::RobotReductionOptions o) {
  o.robot = m.robot.name;
  pc::ReductionResult res;
  const double base = resident_bytes();
  double cpu = 0.0;
  for (auto _ : state) {
    reset_peak_memory();
    const double c0 = cpu_seconds();
    res = pc::reduce_robot(m.fem, o);
    cpu += cpu_seconds() - c0;
    benchmark::DoNotOptimize(res.cases.data());
  }
  state.counters["n"] = m.fem.n();
  state.counters["cases"] = static_cast<double>(res.cases.size());
  state.counters["mesh_s"] = m.mesh_s;
  state.counters["cpu_s"] = cpu;
  double r_max = 0, fe = 0, te = 0;
  for (const auto& c : res.cases) {
    r_max = std::max<double>(r_max, c.r);
    fe = std::max(fe, c.freq_error_max);
    te = std::max(te, c.time_error_rel_rms);
  }
  state.counters["r_max"] = r_max;
  state.counters["modes"] = res.models.front().modes_used;
  // Memory: the process high-water mark during the reduction, and what the model (mesh, FEM
  // matrices) already held before it.
  state.counters["peak_MiB"] = static_cast<double>(pc::peak_memory_bytes()) / (1024.0 * 1024.0);
  state.counters["model_MiB"] = base / (1024.0 * 1024.0);
  for (const auto& p : res.phases) state.counters[phase_counter(p.phase)] = p.wall_s;
  if (o.compute_errors) {
    state.counters["freq_err"] = fe;
    state.counters["time_err"] = te;
  }
}

/// All 10 bar cases + the PneuNet at default meshes; arg 0 = reduction only, 1 = with errors.
void BM_ReduceExamples(benchmark::State& state) {
  const Model bar = make_model("bar", 0);
  const Model pneunet = make_model("pneunet", 0);
  double cpu = 0.0;
  for (auto _ : state) {
    reset_peak_memory();
    double n = 0;
    const double c0 = cpu_seconds();
    for (const Model* m : {&bar, &pneunet}) {
      pc::RobotReductionOptions o = pc::robot_reduction_options(m->robot);
      o.compute_errors = state.range(0) != 0;
      const auto res = pc::reduce_robot(m->fem, o);
      n += static_cast<double>(res.cases.size());
    }
    cpu += cpu_seconds() - c0;
    state.counters["cases"] = n;
  }
  state.counters["cpu_s"] = cpu;
  state.counters["peak_MiB"] = static_cast<double>(pc::peak_memory_bytes()) / (1024.0 * 1024.0);
}
BENCHMARK(BM_ReduceExamples)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

/// One contact case at about state.range(0) dof, Ritz route; range(1) = 1 adds the errors;
/// range(2) = 0: the PneuNet's tip case, 1: the bar's tip segment seg9 (gmsh cannot mesh the
/// PneuNet, 2 mm walls, below about 3,800 dof, so the bar gives the 1,000-3,000 end). The phase
/// counters (`*_s`, wall) split reduction from error evaluation.
void BM_ReduceScaleRitz(benchmark::State& state) {
  const bool bar = state.range(2) != 0;
  const Model m = make_model(bar ? "bar" : "pneunet", static_cast<int>(state.range(0)));
  pc::RobotReductionOptions o = pc::robot_reduction_options(m.robot);
  o.reduction.route = pc::ReductionRoute::ritz;
  o.compute_errors = state.range(1) != 0;
  if (bar) o.cases = {"seg9"};
  run(state, m, o);
}
BENCHMARK(BM_ReduceScaleRitz)
    ->Args({1000, 1, 1})
    ->Args({3000, 1, 1})
    ->Args({4000, 1, 0})
    ->Args({10000, 1, 0})
    ->Args({30000, 1, 0})
    ->Args({60000, 1, 0})
    ->Args({100000, 1, 0})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

/// The dense (exact) route where it fits, for comparison with the Ritz route at the same n (the
/// bar's seg9, as the small end of BM_ReduceScaleRitz).
void BM_ReduceScaleDense(benchmark::State& state) {
  const Model m = make_model("bar", static_cast<int>(state.range(0)));
  pc::RobotReductionOptions o = pc::robot_reduction_options(m.robot);
  o.reduction.route = pc::ReductionRoute::dense;
  o.compute_errors = false;
  o.cases = {"seg9"};
  run(state, m, o);
}
BENCHMARK(BM_ReduceScaleDense)->Arg(1000)->Arg(2000)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

/// What one shift of a low-rank ADI on the second-order structure would cost (docs/reduction.md,
/// "Why there is no low-rank ADI route"): the complex sparse LU of s^2 M + s C + K at
/// s = i 2 pi f_1 (C = alpha M + beta K, so every shift has K's pattern). Eigen's SparseLU (the
/// solver the direct frequency-response samples use); the symbolic analysis is timed apart,
/// since an ADI would share it across shifts: `lu_numeric_s` is the per-shift cost.
void BM_ComplexShiftedLU(benchmark::State& state) {
  using Complex = std::complex<double>;
  const Model m = make_model("pneunet", static_cast<int>(state.range(0)));
  const double f1 = pc::lowest_modes(m.fem.K, m.fem.M, 1).frequencies_hz()(0);
  const double om = 2.0 * std::numbers::pi * f1, alpha = m.fem.material.rayleigh_mass,
               beta = m.fem.material.rayleigh_stiffness;
  const Eigen::SparseMatrix<Complex> Kc = m.fem.K.cast<Complex>(), Mc = m.fem.M.cast<Complex>();
  Eigen::SparseMatrix<Complex> A = Kc * Complex(1.0, om * beta) + Mc * Complex(-om * om, om * alpha);
  A.makeCompressed();
  const double base = resident_bytes();
  double analyse = 0.0, numeric = 0.0, solve = 0.0;
  for (auto _ : state) {
    reset_peak_memory();
    Eigen::SparseLU<Eigen::SparseMatrix<Complex>, Eigen::COLAMDOrdering<int>> lu;
    auto t0 = std::chrono::steady_clock::now();
    lu.analyzePattern(A);
    auto t1 = std::chrono::steady_clock::now();
    lu.factorize(A);
    auto t2 = std::chrono::steady_clock::now();
    const Eigen::VectorXcd x = lu.solve(Eigen::VectorXcd::Ones(A.rows()));
    auto t3 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(x.data());
    analyse = std::chrono::duration<double>(t1 - t0).count();
    numeric = std::chrono::duration<double>(t2 - t1).count();
    solve = std::chrono::duration<double>(t3 - t2).count();
    state.counters["nnz_LU"] = static_cast<double>(lu.nnzL() + lu.nnzU());
  }
  state.counters["n"] = m.fem.n();
  state.counters["lu_analyse_s"] = analyse;
  state.counters["lu_numeric_s"] = numeric;
  state.counters["lu_solve_s"] = solve;
  state.counters["peak_MiB"] = static_cast<double>(pc::peak_memory_bytes()) / (1024.0 * 1024.0);
  state.counters["model_MiB"] = base / (1024.0 * 1024.0);
}
BENCHMARK(BM_ComplexShiftedLU)
    ->Arg(1000)
    ->Arg(3000)
    ->Arg(10000)
    ->Arg(30000)
    ->Arg(100000)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
