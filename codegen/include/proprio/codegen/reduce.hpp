#pragma once
// Balanced model reduction per contact case (MATH.md §3) and the reduced PMI model (§4).
//
// Two layers:
//  - a core on plain linear algebra: a Rayleigh-damped second-order model (sparse M, K SPD,
//    alpha, beta, dt, output C_o) and, per contact case, its input matrix B_u = [A_e, B_p];
//  - a thin layer that takes a FemModel, builds those for every contact case and reports what
//    `proprio reduce` prints (reduce_robot).
// Routes, error measures, the frequency band and the file format are described in
// docs/reduction.md.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/sparse_cholesky.hpp"

namespace proprio::codegen {

/// Reduction asked for something impossible (energy outside (0, 1], unknown case, max_order below
/// the rank the outputs need, a route that does not exist) or a numerical failure.
class ReductionError : public Error {
 public:
  using Error::Error;
};

enum class ReductionRoute {
  automatic,  ///< dense for n <= ReductionOptions::dense_limit, ritz above
  dense,      ///< exact: full generalized eigendecomposition, exact modal gramians (reference)
  ritz,       ///< lowest k modes (shift-invert Lanczos) + static corrections, exact projected gramians
};
/// "dense" | "ritz" | "auto"; "adi" and anything else throw ReductionError (docs/reduction.md says
/// why there is no ADI route).
ReductionRoute parse_route(std::string_view name);
std::string route_name(ReductionRoute route);

/// How the input columns are weighted in the controllability gramian (only the choice of basis
/// depends on it; the reduced input matrices are always for the physical, unweighted inputs).
enum class InputWeighting {
  none,             ///< B_u as is: N for forces, Pa for pressures (MATH.md §3 literally)
  static_response,  ///< each column scaled so its static output response C_o K^{-1} b_j has unit norm
};

/// The robot-level part of the system: M x'' + (alpha M + beta K) x' + K x = B_u u, y = C_o x.
struct StructuralModel {
  SparseMatrix M, K;  ///< n x n SPD, stored full
  double alpha = 0.0, beta = 0.0;
  double dt = 1e-3;   ///< PMI time step T (reduced discrete model, time-domain error)
  SparseMatrix C_o;   ///< output (rows x n); 0 rows means all positions, C_o = I (the default)
  /// A factor of K made elsewhere (FemModel::K_factor(): reduce_robot passes the robot's); empty:
  /// the reduction factors K itself.
  std::shared_ptr<const SparseCholesky> K_factor;
  int n() const { return static_cast<int>(M.rows()); }
  bool all_positions() const { return C_o.rows() == 0; }
  int outputs() const { return all_positions() ? n() : static_cast<int>(C_o.rows()); }
};

/// One contact case's inputs: B_u = [A_e, B_p] (n x (force_inputs + pressures)).
struct CaseInputs {
  std::string name;
  Eigen::MatrixXd B_u;
  int force_inputs = 3;  ///< the first columns of B_u are contact-force components (A_e)
  int pressure_inputs() const { return static_cast<int>(B_u.cols()) - force_inputs; }
};

struct ReductionOptions {
  double energy = 0.999;  ///< retained Hankel-value energy, in (0, 1]
  int max_order = 20;     ///< cap on r, >= the rank the outputs need (see reduce_cases)
  ReductionRoute route = ReductionRoute::automatic;
  int dense_limit = 1500;  ///< automatic route: dense up to this many dof
  int extra_columns = 4;   ///< columns of U_2 (and their sigmas) kept for R_eff (MATH.md §6)
  InputWeighting weighting = InputWeighting::static_response;
  /// Ritz route: start with this many modes (0: max(24, max_order + extra_columns)) and double k
  /// (the modes are computed once for all cases and only the new ones at each step, ModeSolver)
  /// until, from one k to the next, every Hankel value the reduced model keeps (sigma_1 ..
  /// sigma_{r + extra_columns}, r the order chosen at that k) has converged:
  ///  - values with sigma_i >= ritz_floor sigma_1 change by less than ritz_tolerance sigma_i
  ///    (relative);
  ///  - the smaller ones by less than ritz_abs_tolerance sigma_1 (absolute, in units of the
  ///    largest value): with the all-positions output they creep up slowly with k and with mesh
  ///    refinement (the observability of high modes does not decay under stiffness-proportional
  ///    damping; docs/reduction.md), and what matters for the model is their size next to sigma_1.
  /// ReductionError when `ritz_max_modes` is reached first.
  int ritz_initial_modes = 0;
  int ritz_max_modes = 1000;
  double ritz_tolerance = 1e-6;
  double ritz_floor = 5e-2;
  double ritz_abs_tolerance = 1e-5;
  /// Static-correction blocks added to the modes: K^{-1} B_u, then K^{-1} M K^{-1} B_u, ... (a
  /// Krylov sequence about s = 0, all with the one factor of K). One block corrects the truncated
  /// modes' response to O((omega / omega_k)^2); each further block gains another such factor.
  int ritz_static_blocks = 2;
};

/// One contact case's reduced model (MATH.md §3): x ~ U_1 xi,
/// Mr xi'' + Cr xi' + Kr xi = Br_f f + Br_p p.
struct ReducedModel {
  std::string name;  ///< contact case
  ReductionRoute route = ReductionRoute::dense;
  int n = 0, r = 0;
  int force_inputs = 0, pressure_inputs = 0;
  double alpha = 0.0, beta = 0.0, dt = 0.0;
  bool all_positions = true;  ///< output C_o = I (else a sensor/marker selection)
  /// Leading position Hankel values sigma_1 >= sigma_2 >= ... of the full model: all n on the
  /// dense route, the k' of the converged subspace on the Ritz route.
  Eigen::VectorXd hankel_values;
  /// The reduced model's own position Hankel values (r of them): close to, not equal to, the
  /// leading hankel_values, because the one-sided projection does not keep the balance exactly.
  Eigen::VectorXd reduced_hankel_values;
  double energy_target = 0.0;    ///< requested energy
  double energy_retained = 0.0;  ///< sum_{i<=r} sigma_i / sum_i sigma_i
  int energy_order = 0;          ///< the r the energy alone asks for (before the max_order cap)
  int basis_size = 0;            ///< n (dense) or k' = modes + static corrections (Ritz)
  int modes_used = 0;            ///< natural modes in the basis (n on the dense route)
  /// Ritz route, the convergence test's values in the last doubling of k (0 on the dense route):
  /// largest relative change of the retained Hankel values above ritz_floor sigma_1, and largest
  /// change |d sigma_i| / sigma_1 of the retained ones below it.
  double ritz_change = 0.0;
  double ritz_abs_change = 0.0;
  Eigen::VectorXd natural_frequencies_hz;  ///< lowest natural frequencies found (for the error band)
  Eigen::VectorXd input_weights;           ///< per input column, the gramian weights used
  Eigen::MatrixXd U1;      ///< n x r balancing basis (columns' largest entry positive)
  Eigen::MatrixXd U2;      ///< n x extra: the next columns of U (truncation noise, §6)
  Eigen::VectorXd sigma2;  ///< Hankel values of U2's columns
  Eigen::MatrixXd Mr, Kr, Cr;  ///< r x r; Cr = alpha Mr + beta Kr
  Eigen::MatrixXd Br_f;        ///< r x q: U_1^T A_e
  Eigen::MatrixXd Br_p;        ///< r x p: U_1^T B_p (0 columns without chambers)
  double time_s = 0.0;         ///< wall time of the reduction (shared work split over the cases)
};

/// Reduced discrete model (MATH.md §4), Z_k = [xi'_k; xi_k]: Z_{k+1} = A1 Z_k + Af f_k + Ap p_k.
struct ReducedDiscreteModel {
  double dt = 0.0;
  Eigen::MatrixXd A1;  ///< 2r x 2r
  Eigen::MatrixXd Af;  ///< 2r x q
  Eigen::MatrixXd Ap;  ///< 2r x p
};

using ProgressCallback = std::function<void(std::string_view stage, double fraction)>;

/// Time spent in one phase of a reduction (wall clock and this process's CPU time).
struct PhaseTime {
  std::string phase;  ///< "factor K", "modes (Lanczos)", "balancing", "frequency response", ...
  double wall_s = 0.0, cpu_s = 0.0;
};

/// Work that the contact cases of one structural model share, and that the reduction passes on
/// to its error evaluation: one factor of K (StructuralModel::K_factor if given; static corrections K^{-1} B_u, the Lanczos
/// solves, the frequency-response solves), the lowest modes found so far (Ritz route: grown on
/// demand, only the new ones computed; dense route: all n), the output Gram of the modes, and
/// the time per phase. References `model`, which must outlive it.
class ReductionWorkspace {
 public:
  explicit ReductionWorkspace(const StructuralModel& model);
  ~ReductionWorkspace();
  ReductionWorkspace(const ReductionWorkspace&) = delete;
  ReductionWorkspace& operator=(const ReductionWorkspace&) = delete;
  const std::vector<PhaseTime>& phases() const;
  int modes_computed() const;  ///< modes held (n after the dense route)
  struct Impl;                 ///< defined in codegen/src/reduce/reduce_detail.hpp
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// Reduce every case of a structural model. Modes (Ritz route) and the factor of K are computed
/// once and shared by the cases. Throws ReductionError on bad options (energy outside (0, 1],
/// max_order < 1 or below the rank of the outputs' static response C_o K^{-1} B_u, sizes that do
/// not match) or numerical failure.
std::vector<ReducedModel> reduce_cases(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                       const ReductionOptions& options, const ProgressCallback& progress = {});

/// Same, sharing `workspace` (made for `model`) with a later reduction_errors call.
std::vector<ReducedModel> reduce_cases(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                       const ReductionOptions& options, ReductionWorkspace& workspace,
                                       const ProgressCallback& progress = {});

/// Same for one case.
ReducedModel reduce_case(const StructuralModel& model, const CaseInputs& inputs, const ReductionOptions& options);

/// PMI discretization of the reduced model (MATH.md §4).
ReducedDiscreteModel discretize(const ReducedModel& model);
ReducedDiscreteModel discretize(const ReducedModel& model, double dt);

/// Passivity of the reduced PMI model: the largest eigenvalue of A1^T G A1 relative to G,
/// G = blkdiag(Mr, Kr) (the discrete energy of MATH.md §2). <= 1 (to rounding) means the energy
/// never increases with zero input.
double energy_gain(const ReducedModel& model, const ReducedDiscreteModel& discrete);
bool is_passive(const ReducedModel& model, const ReducedDiscreteModel& discrete, double tolerance = 1e-9);

// ---- exact gramians (reference and tests) ------------------------------------------------------

/// Position blocks W_c = P_xx, W_o = Q_xx of the first-order system (MATH.md §3) and the Hankel
/// values sigma_i (descending).
struct PositionGramians {
  Eigen::MatrixXd W_c, W_o;
  Eigen::VectorXd hankel_values;
};
/// Dense route's gramians: full generalized eigendecomposition of (K, M); with Rayleigh damping
/// every mode pair's 2x2 Lyapunov block has a closed form (docs/reduction.md). n up to a few 1000.
PositionGramians modal_position_gramians(const StructuralModel& model, const Eigen::MatrixXd& B_u);
/// Independent reference: Bartels–Stewart (complex Schur) on the 2n first-order system
/// E z' = A z + B u in standard form. O((2n)^3): small n only.
PositionGramians lyapunov_position_gramians(const StructuralModel& model, const Eigen::MatrixXd& B_u);
/// Solve A X + X A^T + Q = 0 (A Hurwitz, dense) by Bartels–Stewart with a complex Schur form.
Eigen::MatrixXd solve_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);

// ---- a-posteriori errors (docs/reduction.md) ---------------------------------------------------

struct ErrorOptions {
  /// Frequency band [band_min_hz, band_max_hz]; 0 means automatic: f_1 / 100 to
  /// min(10 f_1, 0.2 / dt), f_1 the lowest natural frequency.
  double band_min_hz = 0.0, band_max_hz = 0.0;
  int freq_samples = 24;  ///< log-spaced samples; the natural frequencies inside the band are added
  /// Time domain: the full-order simulator's random input scenario (RandomInputs, simulate.hpp)
  /// over `duration_s` (0: 5 periods of f_1, within [0.5, 4] s), with its default cutoffs
  /// (forces 5 Hz, pressures 2 Hz) unless given here (0 = default).
  double duration_s = 0.0;
  double force_cutoff_hz = 0.0, pressure_cutoff_hz = 0.0;
  std::uint64_t seed = 1;
  bool frequency = true, time = true;
  /// Force one complex sparse LU per frequency sample even when the workspace's modes could
  /// solve it (the direct reference; tests compare the two).
  bool direct_frequency_solves = false;
};

struct ReductionErrors {
  double band_min_hz = 0.0, band_max_hz = 0.0;
  std::vector<double> sample_hz;
  /// max over samples of ||H(iw) - H_r(iw)||_2 / max over samples of ||H(iw)||_2 (H: input-to-output).
  double freq_error_max = 0.0;
  double freq_error_at_hz = 0.0;  ///< where the largest error is
  int time_steps = 0;
  /// sqrt(sum_k |y_k - y_r,k|^2 / sum_k |y_k|^2), y = C_o x, full vs reduced PMI on the same input.
  double time_error_rel_rms = 0.0;
  /// How the full model's frequency response was solved: samples done with the modes and K's
  /// factor, samples done by complex sparse LU, and the largest normwise backward error
  /// |A x - b| / (|A| |x| + |b|) checked for the modal solves.
  int modal_samples = 0, direct_samples = 0;
  double modal_backward_error = 0.0;
};

/// Errors of each reduced case against the full model. The solves with s^2 M + s C + K and the
/// PMI factor are shared by the cases. Without a workspace every frequency sample is one
/// complex sparse LU (the direct reference).
std::vector<ReductionErrors> reduction_errors(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                              const std::vector<ReducedModel>& reduced,
                                              const ErrorOptions& options, const ProgressCallback& progress = {});
/// Same with the workspace of the reduction: where its modes reach well above the band
/// (|z| <= lambda_k / 2, docs/reduction.md) the full model's frequency response is solved
/// exactly with them and K's factor (modal part plus a convergent series on the remainder,
/// backward error checked), else by complex sparse LU.
std::vector<ReductionErrors> reduction_errors(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                              const std::vector<ReducedModel>& reduced,
                                              const ErrorOptions& options, ReductionWorkspace& workspace,
                                              const ProgressCallback& progress = {});

// ---- the FemModel layer ------------------------------------------------------------------------

struct RobotReductionOptions {
  ReductionOptions reduction;
  ErrorOptions errors;
  bool compute_errors = true;
  std::vector<std::string> cases;  ///< contact case names; empty = all, in file order
  /// `output: sensors`: C_o is the interpolated displacement at these sites (3 rows each, see
  /// sensor_output_matrix); empty = all positions (C_o = I, the thesis's choice).
  std::vector<Eigen::Vector3d> sensor_sites;
  std::string robot;  ///< robot name for the report and the file
};

/// Options from the robot file's `reduction:` block (energy, max_order, output; the IMU sites for
/// `output: sensors`), checked: throws ReductionError.
RobotReductionOptions robot_reduction_options(const RobotSpec& robot);

/// Rows of C_o for `output: sensors`: the interpolated displacement at each IMU site (3 rows each).
SparseMatrix sensor_output_matrix(const FemModel& model, const std::vector<Eigen::Vector3d>& sites);

struct CaseReport {
  std::string case_name;
  int n = 0, r = 0;
  std::string route;
  std::vector<double> hankel_values;          ///< leading (at most 2 max_order) full-model sigma_i
  std::vector<double> reduced_hankel_values;  ///< the reduced model's own
  double energy_retained = 0.0;
  double time_s = 0.0;               ///< reduction plus error evaluation, shared work split evenly
  long long peak_memory_bytes = 0;   ///< process high-water mark (VmHWM) after this case
  double freq_error_max = -1.0;      ///< -1 when errors were not computed
  double time_error_rel_rms = -1.0;
  ReductionErrors errors;
};

struct ReductionResult {
  std::string robot;
  std::vector<ReducedModel> models;
  std::vector<CaseReport> cases;
  std::vector<PhaseTime> phases;   ///< time per phase, all cases together
  double wall_s = 0.0, cpu_s = 0.0;  ///< the whole reduce_robot call
};

/// Every (or the selected) contact case of a FemModel: B_u = [A_e, B_p], reduce, errors.
/// Throws ReductionError naming an unknown case (and listing the known ones).
ReductionResult reduce_robot(const FemModel& model, const RobotReductionOptions& options,
                             const ProgressCallback& progress = {});

/// `proprio reduce --json`: {"robot": ..., "cases": [{"case", "n", "r", "route", "hankel_values",
/// "energy_retained", "time_s", "peak_memory_bytes", "freq_error_max", "time_error_rel_rms", ...}]}
std::string reduction_report_json(const ReductionResult& result, int indent = 2);

/// Process peak resident memory (VmHWM of /proc/self/status, else getrusage ru_maxrss), bytes.
long long peak_memory_bytes();

// ---- the reduction file (docs/reduction.md) ----------------------------------------------------

struct ReductionFile {
  std::string robot;
  int n = 0;
  double dt = 0.0, alpha = 0.0, beta = 0.0;
  std::vector<int> global_of_free;  ///< free dof i is global dof 3 node + c (empty if unknown)
  std::vector<ReducedModel> models;
  std::vector<ReducedDiscreteModel> discrete;  ///< §4 matrices, one per model
  std::vector<ReductionErrors> errors;         ///< one per model (zeros when not computed)
};

ReductionFile make_reduction_file(const ReductionResult& result, const FemModel& model);
/// JSON, full precision (round-trip doubles), matrices as arrays of rows.
void write_reduction_file(const std::filesystem::path& file, const ReductionFile& contents);
/// Throws ReductionError naming the file and the missing or malformed key.
ReductionFile read_reduction_file(const std::filesystem::path& file);

}  // namespace proprio::codegen
