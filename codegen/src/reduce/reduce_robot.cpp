// The FemModel layer of the reduction: every contact case of a robot, B_u = [A_e, B_p]
// (MATH.md §3), the reduction core, the a-posteriori errors, and the report of `proprio reduce`.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "proprio/codegen/reduce.hpp"
#include "reduce_detail.hpp"

namespace proprio::codegen {

long long peak_memory_bytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream in(line.substr(6));
      long long kib = 0;
      in >> kib;
      return kib * 1024;
    }
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<long long>(usage.ru_maxrss) * 1024;  // Linux: kilobytes
}

RobotReductionOptions robot_reduction_options(const RobotSpec& robot) {
  RobotReductionOptions o;
  o.robot = robot.name;
  o.reduction.energy = robot.reduction.energy;
  o.reduction.max_order = robot.reduction.max_order;
  if (!(o.reduction.energy > 0.0 && o.reduction.energy <= 1.0))
    throw ReductionError("reduction.energy must be in (0, 1], got " + std::to_string(o.reduction.energy));
  if (o.reduction.max_order < 1)
    throw ReductionError("reduction.max_order must be >= 1, got " + std::to_string(o.reduction.max_order));
  if (robot.reduction.output == ReductionSpec::Output::sensors) {
    if (robot.sensors.imus.empty())
      throw ReductionError("reduction.output: 'sensors' needs IMU sites in sensors.imus (robot '" + robot.name + "')");
    for (const auto& imu : robot.sensors.imus) o.sensor_sites.push_back(imu.at);
  }
  return o;
}

SparseMatrix sensor_output_matrix(const FemModel& model, const std::vector<Eigen::Vector3d>& sites) {
  std::vector<Eigen::Triplet<double>> t;
  for (std::size_t s = 0; s < sites.size(); ++s) {
    const SparseMatrix rows = point_interpolation(model, sites[s]);  // 3 x n
    for (int k = 0; k < rows.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(rows, k); it; ++it)
        t.emplace_back(static_cast<int>(3 * s) + static_cast<int>(it.row()), static_cast<int>(it.col()), it.value());
  }
  SparseMatrix C(static_cast<int>(3 * sites.size()), model.n());
  C.setFromTriplets(t.begin(), t.end());
  return C;
}

ReductionResult reduce_robot(const FemModel& model, const RobotReductionOptions& options,
                             const ProgressCallback& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  StructuralModel sm;
  sm.M = model.M;
  sm.K = model.K;
  sm.alpha = model.material.rayleigh_mass;
  sm.beta = model.material.rayleigh_stiffness;
  sm.dt = model.dt;
  if (!options.sensor_sites.empty()) sm.C_o = sensor_output_matrix(model, options.sensor_sites);

  std::vector<int> indices;
  if (options.cases.empty()) {
    for (int i = 0; i < static_cast<int>(model.contacts.size()); ++i) indices.push_back(i);
  } else {
    for (const auto& name : options.cases) {
      try {
        indices.push_back(model.contact_index(name));
      } catch (const ModelError& e) {
        throw ReductionError(std::string("reduce: ") + e.what());
      }
    }
  }
  if (indices.empty()) throw ReductionError("reduce: the model has no contact case");
  std::vector<CaseInputs> cases;
  for (int i : indices) {
    CaseInputs c;
    c.name = model.contacts[i].name;
    c.B_u = Eigen::MatrixXd(model.input_matrix(i));
    c.force_inputs = model.q();
    cases.push_back(std::move(c));
  }

  ReductionResult result;
  result.robot = options.robot;
  // One workspace: the robot's factor of K and the modes serve every case and the error evaluation.
  ReductionWorkspace workspace(sm);
  {
    reduce_detail::PhaseTimer timer(workspace.impl(), "factor K");  // made here unless the model has it
    try {
      sm.K_factor = model.K_factor();
    } catch (const ModelError& e) {
      throw ReductionError(std::string("reduce: ") + e.what());
    }
  }
  result.models = reduce_cases(sm, cases, options.reduction, workspace, progress);
  std::vector<ReductionErrors> errors(cases.size());
  double error_seconds = 0.0;
  if (options.compute_errors) {
    const auto te = std::chrono::steady_clock::now();
    errors = reduction_errors(sm, cases, result.models, options.errors, workspace, progress);
    error_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - te).count();
  }
  result.phases = workspace.phases();
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  result.cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  const long long peak = peak_memory_bytes();
  const int keep = 2 * options.reduction.max_order;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const ReducedModel& m = result.models[c];
    CaseReport rep;
    rep.case_name = m.name;
    rep.n = m.n;
    rep.r = m.r;
    rep.route = route_name(m.route);
    const int nh = std::min<int>(keep, static_cast<int>(m.hankel_values.size()));
    rep.hankel_values.assign(m.hankel_values.data(), m.hankel_values.data() + nh);
    rep.reduced_hankel_values.assign(m.reduced_hankel_values.data(),
                                     m.reduced_hankel_values.data() + m.reduced_hankel_values.size());
    rep.energy_retained = m.energy_retained;
    rep.time_s = m.time_s + error_seconds / static_cast<double>(cases.size());
    rep.peak_memory_bytes = peak;
    if (options.compute_errors) {
      rep.errors = errors[c];
      rep.freq_error_max = options.errors.frequency ? errors[c].freq_error_max : -1.0;
      rep.time_error_rel_rms = options.errors.time ? errors[c].time_error_rel_rms : -1.0;
    }
    result.cases.push_back(std::move(rep));
  }
  return result;
}

std::string reduction_report_json(const ReductionResult& result, int indent) {
  nlohmann::json j;
  j["robot"] = result.robot;
  j["cases"] = nlohmann::json::array();
  for (std::size_t ci = 0; ci < result.cases.size(); ++ci) {
    const CaseReport& c = result.cases[ci];
    nlohmann::json e;
    e["case"] = c.case_name;
    e["n"] = c.n;
    e["r"] = c.r;
    e["route"] = c.route;
    e["hankel_values"] = c.hankel_values;
    e["reduced_hankel_values"] = c.reduced_hankel_values;
    e["energy_retained"] = c.energy_retained;
    e["time_s"] = c.time_s;
    e["peak_memory_bytes"] = c.peak_memory_bytes;
    // null when not computed (JSON has no NaN)
    e["freq_error_max"] = c.freq_error_max >= 0.0 ? nlohmann::json(c.freq_error_max) : nlohmann::json();
    e["time_error_rel_rms"] = c.time_error_rel_rms >= 0.0 ? nlohmann::json(c.time_error_rel_rms) : nlohmann::json();
    if (c.freq_error_max >= 0.0) {
      e["freq_band_hz"] = {c.errors.band_min_hz, c.errors.band_max_hz};
      e["freq_samples"] = c.errors.sample_hz.size();
      e["freq_error_at_hz"] = c.errors.freq_error_at_hz;
    }
    if (c.time_error_rel_rms >= 0.0) e["time_steps"] = c.errors.time_steps;
    if (c.freq_error_max >= 0.0) {
      e["freq_modal_samples"] = c.errors.modal_samples;
      e["freq_direct_samples"] = c.errors.direct_samples;
      e["freq_modal_backward_error"] = c.errors.modal_backward_error;
    }
    if (ci < result.models.size()) {
      e["modes_used"] = result.models[ci].modes_used;
      e["basis_size"] = result.models[ci].basis_size;
    }
    j["cases"].push_back(std::move(e));
  }
  j["wall_s"] = result.wall_s;
  j["cpu_s"] = result.cpu_s;
  j["phases"] = nlohmann::json::array();
  for (const auto& p : result.phases) j["phases"].push_back({{"phase", p.phase}, {"wall_s", p.wall_s}, {"cpu_s", p.cpu_s}});
  return j.dump(indent);
}

}  // namespace proprio::codegen
