#pragma once
// proprio-demo (issue 6): the thesis's simulation studies run end to end on the built-in robots.
// Offline side (may allocate and throw): full-order PMI ground truth, synthetic IMU and pressure
// readings, metrics, figures, report. The estimators that run in the loop are the committed
// generated fixed-size types (generated/proprio/robots/<robot>/), driven exactly as a robot's
// real-time loop would drive them; demo_bar.cpp and demo_pneunet.cpp instantiate them. This is a
// program of its own, apart from the `proprio` tool, so that the generator does not depend on
// its own output.
// Definitions of every reported number: docs/demo.md.
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/imu_synthesis.hpp"
#include "proprio/codegen/plot.hpp"
#include "proprio/codegen/progress.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/sensors.hpp"
#include "proprio/codegen/simulate.hpp"
#include "proprio/codegen/vtu.hpp"

namespace proprio::demo {

/// The seeds of every random input of every study and the moving contact's schedule of
/// segments (docs/demo.md). The defaults are the committed figures'; `--seed N` draws them all
/// from N (Seeds::from).
struct Seeds {
  std::optional<std::uint64_t> seed;  ///< --seed N; empty: the committed seeds below
  std::uint64_t bar_static_inputs = 11, bar_static_imu = 21;
  std::uint64_t bar_moving_inputs = 12, bar_moving_imu = 22;
  std::uint64_t pneunet_inputs = 31, pneunet_imu = 41, pneunet_pressure = 42;
  std::vector<int> schedule = {9, 5, 7, 3, 8, 6};  ///< moving contact: segments in turn (quick: the first 2)

  /// Every seed and the schedule from one seed n: a 64-bit Mersenne twister seeded with n draws
  /// the seven seeds in the order above, then `dwells` segments of `cases`, each different from
  /// the one before it (uniform over the others).
  static Seeds from(std::uint64_t n, int cases, int dwells);
  nlohmann::json to_json() const;
};

struct Settings {
  std::filesystem::path out;
  bool quick = false;
  double settle_s = 0.2;  ///< metrics ignore the first settle_s seconds (the inputs' fade-in)
  Seeds seeds;
  std::string robot = "both";  ///< --robot: "bar", "pneunet" or "both" studies
};

/// One built-in robot, meshed, assembled and reduced (for the cases the studies need) once.
struct RobotRun {
  std::filesystem::path file;
  codegen::RobotSpec spec;
  codegen::FemModel model;
  std::string source_hash;  ///< "fnv1a64:...", as in the generated info::source_hash
  std::map<std::string, codegen::ReducedModel> reduced;  ///< by contact case
  std::map<std::string, Eigen::MatrixXd> Phi;            ///< n x q, K^-1 A_e (3.5), by contact case
};

/// Read, mesh, assemble `file`; reduce `cases` with the robot file's options (the generator's),
/// with a progress display; Phi for each of them.
RobotRun load_robot_run(const std::filesystem::path& file, const std::vector<std::string>& cases);

/// Throws codegen::Error when the generated headers were not made from this robot file by this
/// generator: different source hash or size, or a reduced basis that differs at the output nodes
/// (relative 1e-6). `U1_out` are the generated rows, `output_nodes` their mesh nodes.
void check_generated_is_current(const RobotRun& run, const std::string& generated_hash, int generated_n,
                                const std::string& case_name, const Eigen::MatrixXd& U1_out,
                                const std::vector<int>& output_nodes);

/// Index of the free dof of node `node`'s component `c`, or -1 if clamped.
int free_dof(const codegen::FemModel& model, int node, int c);
/// The displacement (x, y, z) of mesh node `node` in the free-dof vector x (zero when clamped).
Eigen::Vector3d node_displacement(const codegen::FemModel& model, int node, const Eigen::VectorXd& x);
/// The node nearest `point` (rest positions).
int nearest_node(const codegen::FemModel& model, const Eigen::Vector3d& point);

/// Everything one study records, sample k at t_k = k dt.
struct Trace {
  double dt = 0.0;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> force_true;   ///< on the active contact case, N
  std::vector<Eigen::Vector3d> force_est;    ///< the estimator's f^
  std::vector<Eigen::Vector3d> force_alt;    ///< the comparison estimator's (momentum observer), if any
  std::vector<double> shape_err2;            ///< |x - U_1 xi^|^2 over all free dofs (m^2)
  std::vector<double> shape_err2_projected;  ///< |x - Phi f^|^2, the projected shape (3.5), if any
  std::vector<double> shape_norm2;           ///< |x|^2
  std::vector<Eigen::Vector3d> probe_true, probe_est, probe_projected;  ///< one node's displacement
  std::vector<int> case_true, case_est;      ///< contact case index (moving contact)
  std::vector<double> latency_ns;            ///< wall time of each estimator step
  std::vector<int> status;                   ///< proprio::Status of each step (as int)
  std::vector<double> nis;                   ///< normalized innovation squared of each step, if the filter has one
};

/// Metrics of a trace (definitions: docs/demo.md). `observable` (3 x k) spans the observable
/// force directions; force errors are taken on the projection onto it.
nlohmann::json force_metrics(const std::vector<Eigen::Vector3d>& truth, const std::vector<Eigen::Vector3d>& est,
                             const Eigen::MatrixXd& observable, double dt, double settle_s);
nlohmann::json shape_metrics(const Trace& trace, int nodes, double settle_s, bool projected = false);
double median(std::vector<double> v);
/// Filter consistency (MATH.md §11) over the samples after `settle_s`: `nis_mean`,
/// `nis_dimension` (= `dimension`, the measurement rows) and `nis_in_95_band_fraction`, the
/// fraction of samples inside the chi-square two-sided 95 % band of that dimension. A consistent
/// filter has the mean near the dimension and about 0.95 in the band.
nlohmann::json nis_metrics(const Trace& trace, int dimension, double settle_s);
/// A number for report.md, `digits` significant digits.
std::string fmt(double v, int digits = 3);
/// Component c of each vector, times `scale` (a curve for plot()).
std::vector<double> component(const std::vector<Eigen::Vector3d>& v, int c, double scale = 1.0);
/// Case identification: fraction of samples more than `grace_s` after each change of the true case
/// with case_est == case_true, and the mean time from a change to the first correct sample.
nlohmann::json identification_metrics(const Trace& trace, double grace_s);

/// Figures: codegen::plot() (plot.hpp).
using codegen::Curve;
using codegen::Panel;
using codegen::plot;

/// A time series of true and estimated full-field shapes for ParaView: DIR/<stem>.pvd and
/// DIR/<stem>/step_NNNNNN.vtu, point fields "true_displacement" and "estimated_displacement".
class ShapeSeries {
 public:
  ShapeSeries(const codegen::FemModel& model, std::filesystem::path dir, std::string stem);
  void add(double t, long k, const Eigen::VectorXd& x_true, const Eigen::VectorXd& x_est);
  std::filesystem::path finish();  ///< writes the .pvd
  std::size_t size() const { return entries_.size(); }

 private:
  const codegen::FemModel& model_;
  std::filesystem::path dir_;
  std::string stem_;
  std::vector<codegen::PvdEntry> entries_;
};

/// Synthetic IMU readings for the plates of a generated robot (info::imu_plate_nodes).
std::vector<codegen::ImuPlate> plates_from_nodes(const codegen::FemModel& model,
                                                 const std::vector<std::array<int, 3>>& nodes,
                                                 const std::vector<std::string>& names);

/// Run the full-order PMI ground truth of `inputs` from rest (or from the static equilibrium of
/// the first inputs: a quasi-static scenario already under way); `observer(k, x, v, a)` is called
/// at every sample with the acceleration a_k = (v_k - v_{k-1}) / T (backward difference, a_0 = 0).
void run_ground_truth(const codegen::FemModel& model, const codegen::InputSeries& inputs,
                      const std::function<void(long, const Eigen::VectorXd&, const Eigen::VectorXd&,
                                               const Eigen::VectorXd&)>& observer,
                      bool from_static_equilibrium = false);

/// One study's result: its summary.json entry, the figures and a report.md section.
struct StudyResult {
  nlohmann::json summary;
  std::vector<std::filesystem::path> figures;
  std::string report;  ///< markdown
};

/// The bar's contact cases (the generated bar::cases::count): the segments a schedule draws from.
std::size_t bar_case_count();

std::vector<StudyResult> run_bar_studies(const Settings& settings);
std::vector<StudyResult> run_pneunet_studies(const Settings& settings);

}  // namespace proprio::demo
