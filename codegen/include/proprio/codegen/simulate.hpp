#pragma once
// Full-order simulator (MATH.md §2): passive midpoint integration (PMI) of
//   M x'' + C x' + K x = A_e f + B_p p                                         (2.2)
// with band-limited random contact forces and chamber pressures, outputs at probes / IMU sites /
// markers (sparse 3 x n interpolation operators, MATH.md §10) and full-field snapshots; the
// ground truth of every estimator test. Files written by `proprio simulate`: docs/simulate-output.md.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/imu_synthesis.hpp"
#include "proprio/codegen/registration.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::codegen {

// ---- the PMI scheme ------------------------------------------------------------------------

/// PMI (MATH.md §2), state (x_k, v_k) = (displacement, velocity) of the free dofs:
///   M1 v_{k+1} = u_k - M2 v_k - K x_k,   x_{k+1} = x_k + (T/2)(v_k + v_{k+1}),
///   M1 = M/T + C/2 + K T/4,   M2 = -M/T + C/2 + K T/4,   u_k = A_e f_k + B_p p_k.
/// M1 is factored once (SparseCholesky, supernodal form); a step is two sparse matrix-vector
/// products and one pair of triangular solves into preallocated storage (no heap allocation per
/// step: the solve keeps CHOLMOD's workspace across steps).
/// With u = 0 the energy E_k = 1/2 v^T M v + 1/2 x^T K x obeys exactly
///   E_{k+1} - E_k = T vbar^T (u_k - C vbar),  vbar = (v_k + v_{k+1}) / 2,
/// so it never increases, and is conserved when C = 0.
class PmiSimulator {
 public:
  /// The model's PMI scheme, inputs the force on contact case `contact_case` (index into
  /// model.contacts; -1 = no contact force) and every chamber's pressure. dt <= 0 takes
  /// model.dt. Throws ModelError on an out-of-range case and Error if M1 is not positive
  /// definite (M or K not SPD: is the model clamped?).
  explicit PmiSimulator(const FemModel& model, int contact_case = 0, double dt = 0.0);
  /// A bare second-order system M x'' + C x' + K x = u (loads given to step_load). Throws Error
  /// on mismatched sizes, dt <= 0 or an M1 that is not positive definite.
  PmiSimulator(const SparseMatrix& M, const SparseMatrix& C, const SparseMatrix& K, double dt);
  ~PmiSimulator();
  PmiSimulator(PmiSimulator&&) noexcept;
  PmiSimulator& operator=(PmiSimulator&&) noexcept;
  PmiSimulator(const PmiSimulator&) = delete;
  PmiSimulator& operator=(const PmiSimulator&) = delete;

  /// Move the contact to another case (moving contact, MATH.md §8); -1 = none. Only for
  /// simulators built from a FemModel.
  void set_contact_case(int contact_case);
  int contact_case() const;

  /// One step with u_k = A_e f + B_p p (f in N on the current contact case, p in Pa, size
  /// model.p()). Throws Error on a wrong pressure count.
  void step(const Eigen::Vector3d& f, const Eigen::VectorXd& p);
  /// One step with the nodal load u_k given directly (size n).
  void step_load(const Eigen::VectorXd& u);

  void reset();  ///< x = v = 0, time 0
  /// Set the state (e.g. an initial condition); time is not changed. Throws Error on sizes.
  void set_state(const Eigen::VectorXd& x, const Eigen::VectorXd& v);

  const Eigen::VectorXd& x() const;  ///< displacement of the free dofs (m)
  const Eigen::VectorXd& v() const;  ///< velocity (m/s)
  const Eigen::VectorXd& load() const;  ///< the last u_k applied (N)
  double energy() const;  ///< 1/2 v^T M v + 1/2 x^T K x (J)
  long steps() const;     ///< steps taken since construction / reset
  double time() const;    ///< steps() * dt (s)
  double dt() const;
  int n() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- random band-limited inputs ----------------------------------------------------------

/// Coefficients of a 2nd-order digital Butterworth low-pass (bilinear transform with
/// pre-warping): y_k = b0 x_k + b1 x_{k-1} + b2 x_{k-2} - a1 y_{k-1} - a2 y_{k-2}.
struct Butterworth2 {
  double b0 = 0, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  /// Throws Error unless 0 < cutoff_hz < sample_hz / 2. `damping` is the analog section's
  /// 1 / (s^2 + damping s + 1) coefficient (sqrt 2: the 2nd-order Butterworth itself).
  static Butterworth2 lowpass(double cutoff_hz, double sample_hz, double damping = 1.4142135623730951);
  /// The high-pass of the same prototype, s^2 / (s^2 + damping s + 1): unit gain at sample_hz / 2,
  /// zero at 0 Hz. Throws as lowpass().
  static Butterworth2 highpass(double cutoff_hz, double sample_hz, double damping = 1.4142135623730951);
  /// Stationary output variance for unit-variance white input: sum of the squared impulse
  /// response (closed form of the 2nd-order recursion).
  double noise_gain() const;
};

/// Digital Butterworth low-pass of even order n as n/2 cascaded Butterworth2 sections (analog
/// section k = 1..n/2 has damping 2 sin((2k - 1) pi / (2n))), each with unit DC gain; the
/// magnitude falls by 20 n dB per decade above the cutoff.
struct ButterworthLowpass {
  std::vector<Butterworth2> sections;
  /// Throws Error unless order is even and in [2, 8] and 0 < cutoff_hz < sample_hz / 2.
  static ButterworthLowpass design(int order, double cutoff_hz, double sample_hz);
  /// The band-pass: design(order, cutoff_hz, ...) followed by the high-pass of the same order at
  /// highpass_hz (< cutoff_hz), its sections Butterworth2::highpass with the same dampings; the
  /// magnitude falls by 20 n dB per decade below highpass_hz too. Throws as design().
  static ButterworthLowpass band(int order, double highpass_hz, double cutoff_hz, double sample_hz);
  int order() const { return 2 * static_cast<int>(sections.size()); }
  /// Stationary output variance of the cascade for unit-variance white input (discrete Lyapunov
  /// equation of the cascade's state space, solved exactly).
  double noise_gain() const;
};

/// Options of the random input scenario. The algorithm (so that results reproduce anywhere):
///  1. Standard normals z_0, z_1, ... from std::mt19937_64(seed) (a fully specified engine) by
///     Box-Muller on consecutive pairs of uniforms: w = (e >> 11) * 2^-53 for each engine output e,
///     u1 = 1 - w_a in (0, 1], u2 = w_b, z = sqrt(-2 ln u1) (cos 2 pi u2, then sin 2 pi u2).
///     Sample k (k = 0..N, N = round(duration / dt)) takes its channels in this order:
///     fx, fy, fz, then one per chamber (3 + p normals per sample).
///  2. Each channel is filtered by a Butterworth low-pass starting from rest (forces:
///     ButterworthLowpass::design(force_filter_order, force_cutoff_hz, 1/dt), or ::band() with
///     force_highpass_hz > 0; pressures:
///     Butterworth2::lowpass(pressure_cutoff_hz, 1/dt)), and divided by sqrt(noise_gain()) so
///     its stationary standard deviation is 1: y_c,k. With warmup > 0 the filters first take
///     round(warmup / dt) samples' normals (same channel order) whose outputs are dropped.
///  3. Force component c: f_c,k = w_k * (force_mean_c + force_rms * y_c,k), clipped to
///     [-force_peak, force_peak] when force_peak > 0. Pressure of chamber c: p_c,k = w_k * clamp(pressure_max (1/2 +
///     y_c,k / 6), 0, pressure_max): mean half the range, +-3 standard deviations span it. With
///     pressure_ramp > 0 instead p_c,k = pressure_max * r(t_k), r the raised cosine from 0 to 1 over
///     pressure_ramp s, then 1 (the thesis's quasi-static ramp, §5.2); the normals are drawn all the same.
///  4. The envelope w_k in [0, 1] is a raised-cosine fade-in over `ramp` s from t = 0 (the robot
///     starts at rest, with no step in the inputs). With a moving contact it also fades the
///     force (only the force) out and in again over `switch_taper` s on each side of a switch.
///  5. Contact case at sample k: contact_schedule[floor(t_k / switch_period + 1e-9) mod size] when
///     switch_period > 0, else contact_schedule[0]; an empty schedule means {0}.
struct RandomInputOptions {
  double duration = 1.0;            ///< s, > 0
  double dt = 1e-3;                 ///< sample period = PMI step T (s), > 0
  std::uint64_t seed = 1;
  double force_rms = 0.0;           ///< N, standard deviation of each force component (>= 0;
                                    ///< 0 = no force; simulate_to_directory: automatic)
  double force_peak = 0.0;          ///< N; > 0 clips each component to [-peak, peak]
  double force_cutoff_hz = 5.0;     ///< Butterworth cutoff of the forces, in (0, 1/(2 dt))
  int force_filter_order = 2;       ///< even, 2..8: 20 n dB/decade above the cutoff. A static
                                    ///< estimator wants no force power near the first mode.
  double force_highpass_hz = 0.0;   ///< > 0: the forces are band-pass, a high-pass of the same order
                                    ///< here too (ButterworthLowpass::band): an identification record
                                    ///< whose energy is at the higher modes, not the first's resonance
  Eigen::Vector3d force_mean = Eigen::Vector3d::Zero();  ///< N, added to the random part (a
                                    ///< contact that presses rather than pushes and pulls)
  double pressure_max = 20e3;       ///< Pa: pressures lie in [0, pressure_max] (>= 0)
  double pressure_cutoff_hz = 2.0;  ///< Butterworth cutoff of the pressures, in (0, 1/(2 dt))
  double pressure_ramp = 0.0;       ///< s; > 0: every chamber ramps from 0 to pressure_max (step 3)
  double ramp = 0.2;                ///< s, fade-in of all inputs (>= 0)
  double warmup = 0.0;              ///< s (>= 0): the filters first run this long with the
                                    ///< outputs dropped, so sample 0 is already stationary
  std::vector<int> contact_schedule;  ///< contact cases visited in turn (-1 = none)
  double switch_period = 0.0;       ///< s; > 0 moves the contact to the next case every period
  double switch_taper = 0.02;       ///< s, force fade around a switch (<= switch_period / 2)
};

/// Sampled inputs: sample k is at t_k = k dt, k = 0..N; the simulator applies sample k over the
/// step from t_k to t_{k+1} (so the last sample is the value at t_N, not applied).
struct InputSeries {
  double dt = 0.0;
  Eigen::Matrix3Xd force;    ///< 3 x (N + 1), N
  Eigen::MatrixXd pressure;  ///< p x (N + 1), Pa
  std::vector<int> contact;  ///< N + 1 contact cases (-1 = none)
  long steps() const { return force.cols() > 0 ? static_cast<long>(force.cols()) - 1 : 0; }
  double time(long k) const { return static_cast<double>(k) * dt; }
};

/// Generator of the random input scenario (algorithm: RandomInputOptions).
class RandomInputs {
 public:
  /// Throws Error naming the first invalid option.
  explicit RandomInputs(RandomInputOptions options);
  /// The scenario for `chamber_count` chambers. Reproducible: the same options give the same
  /// series bit for bit.
  InputSeries generate(int chamber_count) const;
  const RandomInputOptions& options() const { return options_; }

 private:
  RandomInputOptions options_;
};

/// Force RMS for which the largest static nodal displacement under a force of that size on any
/// of `cases` (any direction x, y, z) is `displacement_fraction` of the mesh's bounding-box
/// diagonal: a small-deformation amplitude for any robot (the model's factor of K,
/// FemModel::K_factor(), 3 solves per case). Returns 0 if `cases` has no contact (all -1). Throws on an out-of-range case.
double auto_force_rms(const FemModel& model, const std::vector<int>& cases,
                      double displacement_fraction = 0.02);

// ---- running a scenario ---------------------------------------------------------------------

/// A point whose displacement is recorded (a probe, an IMU site, a tracked marker).
struct Probe {
  std::string name;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< rest position (m), inside the mesh
};

struct ScenarioOptions {
  /// Start at the static equilibrium of the first sample's inputs, x_0 = K^-1 (A_e f_0 + B_p p_0),
  /// v_0 = 0 (a quasi-static scenario that has been running), instead of at rest.
  bool start_at_static_equilibrium = false;
  /// Record the full displacement field every `snapshot_every` steps (and at the last step);
  /// 0 = no snapshots.
  long snapshot_every = 0;
  /// Called at every sample k = 0..N with the simulator holding (x_k, v_k), after recording.
  std::function<void(long k, const PmiSimulator&)> observer;
};

/// The time series of one run: row/column k is the sample at t_k = k dt (k = 0..N).
struct SimulationRecord {
  double dt = 0.0;
  InputSeries inputs;
  std::vector<std::string> contact_names;  ///< model.contacts names (for inputs.contact)
  std::vector<std::string> chamber_names;
  std::vector<Probe> probes;
  Eigen::MatrixXd probe_displacement;  ///< 3 P x (N + 1): rows 3i..3i+2 = probe i's u (m)
  Eigen::VectorXd energy;              ///< N + 1, J
  std::vector<long> snapshot_steps;    ///< the k of each snapshot column
  Eigen::MatrixXd snapshots;           ///< n x S free-dof displacements (m)
  double wall_time_s = 0.0;            ///< time spent stepping (excluding factorization)
  double setup_time_s = 0.0;           ///< factorization and probe operators
  std::optional<RandomInputOptions> generator;  ///< how `inputs` was made, if known (scenario.json)
  long steps() const { return inputs.steps(); }
};

/// Run `inputs` on the model's PMI scheme from rest. The contact case of each step follows
/// inputs.contact. Throws ModelError for a probe outside the mesh or a contact case out of range.
SimulationRecord simulate(const FemModel& model, const InputSeries& inputs,
                          const std::vector<Probe>& probes = {},
                          const ScenarioOptions& options = {});

/// Write a record to `dir` (created if missing): timeseries.csv, scenario.json, and with
/// snapshots snapshots.bin, snapshots.pvd and snapshots/step_NNNNNN.vtu (if `vtu`). Formats:
/// docs/simulate-output.md. Returns the files written. Throws Error if a file cannot be written.
std::vector<std::filesystem::path> write_simulation(const FemModel& model,
                                                    const SimulationRecord& record,
                                                    const std::filesystem::path& dir,
                                                    const std::string& robot_name = {},
                                                    bool vtu = true);

/// Seconds of one PMI step of simulate_to_directory(), t = kPmiStepSeconds + kPmiSecondsPerNonzero
/// (nnz(L) + nnz(K)) with L the Cholesky factor of K (the PMI matrix M1 has K's pattern), as
/// measured on the 2-vCPU reference VM (docs/simulate-output.md, "Limits", says how): a step is
/// two triangular solves with L and four products with K-shaped matrices (the step's right-hand
/// side and the energy), plus a fixed cost per sample (CHOLMOD's call, the inputs, the record).
inline constexpr double kPmiStepSeconds = 20e-6;
inline constexpr double kPmiSecondsPerNonzero = 1.4e-9;

/// What simulate_to_directory() expects a run to take, before any work.
struct SimulateEstimate {
  double steps = 0.0;      ///< PMI steps: duration / dt, rounded
  double bytes = 0.0;      ///< the record it holds in memory (8 bytes a value)
  double nonzeros = 0.0;   ///< nnz(L) + nnz(K), the work of a step
  double seconds = 0.0;    ///< wall time of the stepping on the reference VM
};

/// What `proprio simulate` asks for.
struct SimulateRequest {
  RandomInputOptions inputs;  ///< inputs.dt is replaced by `dt`; force_rms 0 = automatic
  double dt = 0.0;            ///< PMI step (s); <= 0 takes the model's dt (robot simulation.dt)
  double displacement_fraction = 0.02;  ///< for the automatic force RMS (auto_force_rms)
  std::vector<Probe> probes;  ///< extra probes; the robot's IMU sites are always recorded
  long snapshot_count = 50;   ///< about this many full-field snapshots (0 = none)
  bool vtu = true;            ///< write the snapshots as .vtu files too
  /// The synthetic twin of a recording (docs/recordings.md), each written when its path is set:
  /// the raw IMU log of the robot's IMUs (ImuSynthesizer with `imu_noise`, seeded with
  /// inputs.seed + 1) with the chamber pressures, and the true contact force.
  std::filesystem::path sensor_log, force_log;
  ImuNoise imu_noise = ImuNoise::mpu9250();
  /// Marker trajectories (docs/recordings.md, written by write_markers(): TRC for `.trc`) at
  /// `marker_sites` (none: spread_marker_sites(10)), in the model's frame, with N(0,
  /// marker_noise^2) on each coordinate (m; seed inputs.seed + 2); the sites used go to the same
  /// path with `.sites` appended.
  std::filesystem::path markers;
  std::vector<MarkerSite> marker_sites;
  double marker_noise = 0.5e-3;
  /// Frames per second of the markers (a motion-capture rate): every round(1 / (rate dt))-th
  /// sample; <= 0 or above 1 / dt: every sample.
  double marker_rate = 100.0;
  /// Fraction of the marker cells left empty (occlusions), drawn with the noise's generator.
  double marker_missing = 0.0;
  /// The camera: marker positions are written in its frame, p_camera = R^T (p_model - t), with
  /// camera_to_model = (R, t) (identity: the model's frame).
  RigidTransform camera_to_model;
  /// The caps (docs/simulate-output.md, "Limits"): a run whose estimate (estimate_simulation)
  /// exceeds either is refused before any work, with the estimate (`proprio simulate
  /// --max-memory GB --max-time S` raise them). A run holds its whole record in memory.
  double max_bytes = 2e9;
  double max_seconds = 600.0;
};

/// The steps, memory and time of `request` on `model` (`robot`'s IMUs are recorded too), from the
/// dof, the steps and the size of K's factor (FemModel::K_factor(), made here if it is not yet: one
/// factorization, what a single PMI step's setup costs), with kPmiStepSeconds and
/// kPmiSecondsPerNonzero. Throws Error on a time step that is not > 0.
SimulateEstimate estimate_simulation(const RobotSpec& robot, const FemModel& model, const SimulateRequest& request);

/// A camera `angle_deg` degrees about a random axis and `distance_m` away in a random direction
/// from the model's frame (std::mt19937_64(seed), directions uniform on the sphere): an unknown
/// camera frame for a synthetic record.
RigidTransform random_camera(double angle_deg, double distance_m, std::uint64_t seed);

struct SimulateSummary {
  std::filesystem::path dir;
  std::vector<std::filesystem::path> files;
  long steps = 0;
  int n = 0;
  double dt = 0.0;
  double force_rms = 0.0;           ///< N, as used (automatic or given)
  double max_probe_displacement = 0.0;  ///< m, largest probe displacement norm over the run
  RigidTransform camera_to_model;       ///< of the markers written (the request's)
  double final_energy = 0.0;        ///< J
  double setup_time_s = 0.0, wall_time_s = 0.0;
  double step_time_us = 0.0;        ///< mean wall time of one PMI step
  SimulateEstimate estimate;        ///< what was expected before the run
};

/// `proprio simulate`: refused with the estimate if it exceeds request.max_bytes or
/// request.max_seconds; random band-limited inputs (all the robot's contact cases in turn when
/// inputs.switch_period > 0, else the first; every chamber), probes at the robot's IMU sites
/// plus `request.probes`, ground truth written to `dir`.
SimulateSummary simulate_to_directory(const RobotSpec& robot, const FemModel& model,
                                      SimulateRequest request, const std::filesystem::path& dir);

}  // namespace proprio::codegen
