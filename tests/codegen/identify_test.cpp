// Material identification (identify.hpp, MATH.md §10): the material basis, the static and dynamic
// stages to tight bounds on noise-free records, identifiability, robustness to a swapped marker,
// the identified robot file and the refusals.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "proprio/codegen/identify.hpp"
#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/simulate.hpp"
#include "support/box_mesh.hpp"
#include "support/error_message.hpp"
#include "support/scratch_files.hpp"

using namespace proprio::codegen;
using proprio::codegen::test::error_message;

namespace {

// A soft cantilever 20 x 20 x 60 mm (tet10, 2 x 2 x 5 cells), pressed at its tip; truth and prior.
const char* kRobot = R"(
name: block
geometry: {kind: box, size: [0.02, 0.02, 0.06]}
mesh: {element: tet10, size: 0.01}
material: {youngs_modulus: 1.0e5, poisson_ratio: 0.45, density: 1070, rayleigh: {mass: 0.5, stiffness: 0.002}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts:
  - {name: tip, region: {plane: {point: [0, 0, 0.06], normal: [0, 0, 1]}}}
simulation: {dt: 0.002}
gravity: [0, -9.81, 0]
)";

struct Robot {
  RobotSpec robot;
  FemModel model;
};

Robot robot_model(const Material* material = nullptr) {
  Robot s;
  s.robot = parse_robot(kRobot);
  if (material) s.robot.material = *material;
  s.model = assemble(s.robot, proprio::test::box_mesh({0.02, 0.02, 0.06}, {2, 2, 5}, ElementType::tet10));
  return s;
}

Material wrong_prior(Material m) {
  m.youngs_modulus *= 1.4;
  m.density *= 0.6;
  m.rayleigh_mass *= 1.5;
  m.rayleigh_stiffness *= 0.6;
  return m;
}

/// The camera: p_camera = R^T (p_model - t), 10 degrees and 50 mm away from the model's frame.
RigidTransform camera() {
  RigidTransform c;
  c.rotation = Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.translation = Eigen::Vector3d(0.05, -0.02, 0.01);
  return c;
}

/// A record of `model` under `inputs`: 8 markers every `every` samples seen by camera(), with
/// `noise` (m) on each coordinate; the inputs log and the force log of the same samples.
IdentificationRecord record_of(const FemModel& model, const InputSeries& inputs, int every, double noise,
                               unsigned seed) {
  IdentificationRecord r;
  r.sites = spread_marker_sites(model, 8);
  std::vector<Probe> probes;
  for (const MarkerSite& s : r.sites) {
    probes.push_back({s.name, s.at});
    r.markers.markers.push_back(s.name);
  }
  const SimulationRecord sim = simulate(model, inputs, probes);
  const RigidTransform cam = camera();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const long N = inputs.steps();
  for (long k = 0; k <= N; k += every) r.markers.t.push_back(inputs.time(k));
  r.markers.positions.resize(3 * 8, static_cast<Eigen::Index>(r.markers.t.size()));
  for (std::size_t f = 0; f < r.markers.t.size(); ++f)
    for (int j = 0; j < 8; ++j) {
      const Eigen::Vector3d p = r.sites[static_cast<std::size_t>(j)].at +
                                sim.probe_displacement.block<3, 1>(3 * j, static_cast<Eigen::Index>(f) * every);
      Eigen::Vector3d c = cam.rotation.transpose() * (p - cam.translation);
      for (int i = 0; i < 3; ++i) c[i] += noise * n(rng);
      r.markers.positions.block<3, 1>(3 * j, static_cast<Eigen::Index>(f)) = c;
    }
  r.inputs.pressure.resize(0, N + 1);
  r.inputs.accel.resize(0, N + 1);
  r.inputs.gyro.resize(0, N + 1);
  ForceLog force;
  for (long k = 0; k <= N; ++k) {
    r.inputs.t.push_back(inputs.time(k));
    force.t.push_back(inputs.time(k));
  }
  force.force = inputs.force;
  r.force = force;
  r.force_case = "tip";
  return r;
}

InputSeries random_force(double duration, double cutoff_hz, unsigned seed, double dt) {
  RandomInputOptions o;
  o.duration = duration;
  o.dt = dt;
  o.seed = seed;
  o.force_rms = 0.01;
  o.force_cutoff_hz = cutoff_hz;
  return RandomInputs(o).generate(0);
}

/// The dynamic stage from wrong_prior() of the truth, nu fixed at the truth's, the marker noise given.
IdentificationResult dynamic_stage_with_known_nu(const Robot& truth, const IdentificationRecord& rec, double noise) {
  const Material prior = wrong_prior(truth.robot.material);
  const Robot start = robot_model(&prior);
  IdentifyOptions o;
  o.stage = IdentifyStage::dynamic_only;
  o.marker_noise = noise;
  o.fixed["poisson_ratio"] = truth.robot.material.poisson_ratio;
  return identify(start.robot, start.model, rec, o);
}

double zeta(const Material& m, double w) { return m.rayleigh_mass / (2 * w) + m.rayleigh_stiffness * w / 2; }

}  // namespace

TEST(MaterialBasis, ReproducesTheAssembledModel) {
  const Robot s = robot_model();
  const MaterialBasis b = material_basis(s.model);
  const Material& m = s.robot.material;
  EXPECT_LT((b.K(m.youngs_modulus, m.poisson_ratio) - s.model.K).norm(), 1e-12 * s.model.K.norm());
  EXPECT_LT((m.density * b.M_1 - s.model.M).norm(), 1e-12 * s.model.M.norm());
  ASSERT_EQ(s.model.body_load.size(), s.model.n());
  EXPECT_LT((m.density * b.G_1 * *s.robot.gravity - s.model.body_load).norm(), 1e-12 * s.model.body_load.norm());
  // The body load of the free dofs carries the weight that the clamp does not: less than the body's
  // whole weight, more than half of it for a cantilever clamped at one end.
  const double weight = m.density * 0.02 * 0.02 * 0.06 * 9.81;
  const double free_weight = -s.model.body_load.sum();
  EXPECT_GT(free_weight, 0.5 * weight);
  EXPECT_LT(free_weight, weight);
}

TEST(Identify, DynamicStageRecoversTheMaterialFromANoiseFreeRecord) {
  const Robot truth = robot_model();
  const IdentificationRecord rec = record_of(truth.model, random_force(1.0, 20.0, 3, 0.002), 5, 0.0, 1);
  Material prior = wrong_prior(truth.robot.material);
  prior.poisson_ratio = 0.3;
  const Robot start = robot_model(&prior);
  IdentifyOptions o;
  o.stage = IdentifyStage::dynamic_only;
  o.marker_noise = 1e-4;
  // nu from the prior's 0.3 to 0.45: the modes move out of the first Ritz subspace (re-centred
  // past 0.02, marker_models.cpp) and back to the exact model at the solution.
  const IdentificationResult r = identify(start.robot, start.model, rec, o);
  EXPECT_NEAR(r.material.poisson_ratio, 0.45, 2e-3);
  EXPECT_NEAR(r.material.youngs_modulus / 1e5, 1.0, 2e-3);
  EXPECT_NEAR(r.material.density / 1070, 1.0, 5e-3);
  ASSERT_GE(r.modal_damping.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const double w = 2 * M_PI * r.modal_damping[static_cast<std::size_t>(i)].frequency_hz;
    EXPECT_NEAR(r.modal_damping[static_cast<std::size_t>(i)].damping_ratio / zeta(truth.robot.material, w), 1.0, 0.02) << i;
  }
  EXPECT_TRUE(r.parameters[1].identifiable);
  EXPECT_EQ(r.parameters[1].stage, "dynamic");
  EXPECT_LT(r.marker_rms_m, 2e-5);
  EXPECT_LT(r.holdout_marker_rms_m, 2e-5);
  // The camera found: the joint fit's pose is the truth's inverse.
  const RigidTransform cam = camera();
  EXPECT_LT((r.camera_to_model.rotation - cam.rotation).norm(), 1e-4);
  EXPECT_LT((r.camera_to_model.translation - cam.translation).norm(), 1e-5);
}

TEST(Identify, AWrongStartOfALightlyDampedBodyFindsTheTrueMinimum) {
  // A lightly damped truth (beta 2e-4: a damping ratio of 0.5 % at the first mode) under a force
  // over its first modes, and a prior 30-60 % wrong (E +50 %, rho -33 %, nu 0.3, alpha +60 %, beta
  // -50 %): from the prior itself the fit ends in another minimum (E 9 times the truth); from the
  // time scale and compliance a scan finds (time_scale_start()) it ends at the truth.
  Material m = parse_robot(kRobot).material;
  m.rayleigh_stiffness = 2e-4;
  const Robot truth = robot_model(&m);
  const IdentificationRecord rec = record_of(truth.model, random_force(1.0, 20.0, 3, 0.002), 5, 0.0, 1);
  Material prior = m;
  prior.youngs_modulus *= 1.5;
  prior.density /= 1.5;
  prior.poisson_ratio = 0.3;
  prior.rayleigh_mass *= 1.6;
  prior.rayleigh_stiffness *= 0.5;
  const Robot start = robot_model(&prior);
  IdentifyOptions o;
  o.stage = IdentifyStage::dynamic_only;
  o.marker_noise = 1e-4;
  const IdentificationResult r = identify(start.robot, start.model, rec, o);
  EXPECT_NEAR(r.material.youngs_modulus / 1e5, 1.0, 1e-3);
  EXPECT_NEAR(r.material.density / 1070, 1.0, 1e-3);
  EXPECT_NEAR(r.material.poisson_ratio, 0.45, 1e-3);
  EXPECT_LT(r.marker_rms_m, 1e-5);
}

TEST(Identify, AHeldRayleighCoefficientWidensTheOthersInterval) {
  // A force band-limited about the first mode informs its damping ratio, not how alpha and beta
  // share it: alpha is held at its wrong prior (0.75, truth 0.5) and beta takes up the first
  // mode's damping. beta's interval spans the fits with alpha at either end of the range the first
  // mode's damping permits it (0 to 2 omega_1 zeta_1), so it covers the truth.
  const Robot truth = robot_model();
  const IdentificationRecord rec = record_of(truth.model, random_force(1.0, 12.0, 3, 0.002), 5, 1e-4, 1);
  const IdentificationResult r = dynamic_stage_with_known_nu(truth, rec, 1e-4);
  const IdentifiedParameter &alpha = r.parameters[3], &beta = r.parameters[4];
  ASSERT_FALSE(alpha.identifiable) << alpha.relative_std;
  EXPECT_EQ(alpha.value, wrong_prior(truth.robot.material).rayleigh_mass);
  ASSERT_TRUE(beta.identifiable);
  const double truth_beta = truth.robot.material.rayleigh_stiffness;
  // Biased by the held alpha beyond its interval given alpha (relative_std, the conditional one).
  EXPECT_GT(std::abs(beta.value / truth_beta - 1.0), 1.96 * beta.relative_std) << beta.value;
  EXPECT_LT(beta.ci95_lo, truth_beta);
  EXPECT_GT(beta.ci95_hi, truth_beta);
}

/// Exact static frames, x = K^-1 (A_e f + M g), for a tip force (to 0.05 N, the tip moving ~3 mm)
/// turning and growing over 31 frames,
/// 0.01 s apart; `noise` (m) on each marker coordinate.
IdentificationRecord static_record(const Robot& truth, double noise) {
  InputSeries in;
  in.dt = 0.01;
  const int N = 30;
  in.force.resize(3, N + 1);
  for (int k = 0; k <= N; ++k)
    in.force.col(k) = 0.05 * std::min(1.0, k / 10.0) * Eigen::Vector3d(std::cos(0.2 * k), std::sin(0.2 * k), 0.5);
  in.pressure.resize(0, N + 1);
  in.contact.assign(N + 1, 0);
  IdentificationRecord rec = record_of(truth.model, in, 1, 0.0, 1);  // the layout; frames replaced below
  const SparseMatrix T = marker_operator(truth.model, rec.sites, 1e-3);
  const RigidTransform cam = camera();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, noise);
  for (int k = 0; k <= N; ++k) {
    Eigen::VectorXd u = truth.model.contacts[0].A_e * in.force.col(k);
    if (truth.model.body_load.size() > 0) u += truth.model.body_load;
    const Eigen::VectorXd d = T * truth.model.K_factor()->solve(u);
    for (int j = 0; j < 8; ++j) {
      const Eigen::Vector3d p = rec.sites[static_cast<std::size_t>(j)].at + d.segment<3>(3 * j);
      rec.markers.positions.block<3, 1>(3 * j, k) =
          cam.rotation.transpose() * (p - cam.translation) + Eigen::Vector3d(n(rng), n(rng), n(rng));
    }
  }
  return rec;
}

/// The static stage on exact frames: a small given marker noise, every frame fitted.
IdentifyOptions exact_static_options() {
  IdentifyOptions o;
  o.stage = IdentifyStage::static_only;
  o.marker_noise = 1e-5;
  o.holdout_fraction = 0.0;
  return o;
}

TEST(Identify, StaticStageOnStaticFramesFindsEAndRhoThroughGravity) {
  const Robot truth = robot_model();
  const IdentificationRecord rec = static_record(truth, 0.0);
  const Material prior = wrong_prior(truth.robot.material);
  const Robot start = robot_model(&prior);
  const IdentifyOptions o = exact_static_options();
  const IdentificationResult r = identify(start.robot, start.model, rec, o);
  EXPECT_NEAR(r.material.youngs_modulus / 1e5, 1.0, 1e-4);
  EXPECT_NEAR(r.material.poisson_ratio, 0.45, 1e-3);
  EXPECT_NEAR(r.material.density / 1070, 1.0, 1e-3);
  EXPECT_TRUE(r.parameters[0].identifiable);
  EXPECT_EQ(r.parameters[0].stage, "static");
  EXPECT_LE(r.parameters[0].ci95_lo, r.material.youngs_modulus);
  EXPECT_GE(r.parameters[0].ci95_hi, r.material.youngs_modulus);
  EXPECT_TRUE(std::isnan(r.holdout_marker_rms_m));
  // Damping is not a static-stage parameter: the prior, not judged.
  EXPECT_EQ(r.parameters[3].value, prior.rayleigh_mass);
  EXPECT_TRUE(std::isnan(r.parameters[3].relative_std));
}

TEST(Identify, ARestRecordRegistersARecordThatStartsDeformed) {
  // The record from its 11th frame on, under the full tip force; the rest record (--rest FILE) is
  // its frame at rest, seen 4 times with noise that the mean takes down. Registered on it, the
  // record that starts deformed registers as the whole record does on its frame 0 (what is left
  // is the prior's wrong gravity sag); registered on its own first frame, the prior's wrong
  // deflection there is left in the camera fit too.
  const Robot truth = robot_model();
  const IdentificationRecord full = static_record(truth, 0.0);
  IdentificationRecord rec = full;
  rec.markers.t.erase(rec.markers.t.begin(), rec.markers.t.begin() + 10);
  rec.markers.positions = full.markers.positions.rightCols(21).eval();
  MarkerRecord rest;
  rest.markers = full.markers.markers;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 2e-7);
  for (int k = 0; k < 4; ++k) rest.t.push_back(0.1 * k);
  rest.positions = full.markers.positions.col(0).replicate(1, 4).unaryExpr([&](double v) { return v + n(rng); });
  const Material prior = wrong_prior(truth.robot.material);
  const Robot start = robot_model(&prior);
  const IdentifyOptions o = exact_static_options();
  const IdentificationResult whole = identify(start.robot, start.model, full, o);
  const IdentificationResult without = identify(start.robot, start.model, rec, o);
  rec.rest = rest;
  const IdentificationResult with = identify(start.robot, start.model, rec, o);
  EXPECT_NEAR(with.registration_rms_m, whole.registration_rms_m, 3e-7);
  EXPECT_GT(without.registration_rms_m, 1.5 * with.registration_rms_m);
  EXPECT_NEAR(with.material.youngs_modulus / 1e5, 1.0, 1e-3);
  EXPECT_NEAR(with.material.density / 1070, 1.0, 1e-2);
  ASSERT_EQ(with.registration.residual.size(), 8u);  // per marker of the record

  // a rest record that sees two of the record's markers cannot register
  rec.rest->markers = {"m1", "m2", "x", "y", "z", "u", "v", "w"};
  EXPECT_EQ(error_message([&] { identify(start.robot, start.model, rec, o); }),
            "marker registration: 2 markers seen in rest frame 0, at least 3 needed");
  rec.rest = MarkerRecord{};
  EXPECT_EQ(error_message([&] { identify(start.robot, start.model, rec, o); }), "the rest record: no frames, so no rest frame");
}

namespace {
/// Without gravity: the truth's static record (0.5 mm noise) and the model of a prior 30-60 %
/// wrong with nu 0.3 (truth 0.45), for the static stage.
struct WeightlessStaticCase {
  IdentificationRecord rec;
  Material prior;
  Robot start;
};
WeightlessStaticCase weightless_static_case() {
  Robot truth = robot_model();
  truth.robot.gravity.reset();
  truth.model.body_load.resize(0);
  WeightlessStaticCase c{static_record(truth, 5e-4), wrong_prior(truth.robot.material), {}};
  c.prior.poisson_ratio = 0.3;
  c.start = robot_model(&c.prior);
  c.start.robot.gravity.reset();
  c.start.model.body_load.resize(0);
  return c;
}
}  // namespace

TEST(Identify, ParameterTheRecordCannotInformIsHeldAtItsPrior) {
  // Without gravity a static record says nothing of rho: not estimated, the prior. With markers
  // this noisy, each parameter is either within the identifiable fraction or held at its prior.
  const WeightlessStaticCase c = weightless_static_case();
  const Material& prior = c.prior;
  IdentifyOptions o;
  o.stage = IdentifyStage::static_only;
  const IdentificationResult r = identify(c.start.robot, c.start.model, c.rec, o);
  EXPECT_FALSE(r.parameters[2].identifiable);
  EXPECT_EQ(r.parameters[2].value, prior.density);
  EXPECT_TRUE(std::isnan(r.parameters[2].relative_std));
  EXPECT_TRUE(r.parameters[0].identifiable);
  for (int i : {0, 1}) {
    const IdentifiedParameter& p = r.parameters[static_cast<std::size_t>(i)];
    if (p.identifiable) {
      EXPECT_LE(p.relative_std, o.identifiable_fraction) << p.name;
    } else {
      EXPECT_GT(p.relative_std, o.identifiable_fraction) << p.name;
      EXPECT_EQ(p.value, p.prior) << p.name;
    }
  }
}

TEST(Identify, AHeldPoissonRatioWidensTheOthersIntervalsToItsRange) {
  // nu held at a wrong prior (0.3, truth 0.45; a strict identifiable fraction holds it) biases E:
  // E's interval allows for nu anywhere in the robot file's range, so it still covers the truth.
  const WeightlessStaticCase c = weightless_static_case();
  IdentifyOptions o;
  o.stage = IdentifyStage::static_only;
  o.identifiable_fraction = 0.05;
  o.marker_noise = 5e-4;
  const IdentificationResult r = identify(c.start.robot, c.start.model, c.rec, o);
  ASSERT_FALSE(r.parameters[1].identifiable) << r.parameters[1].relative_std << " " << r.parameters[0].relative_std;
  const IdentifiedParameter& E = r.parameters[0];
  ASSERT_TRUE(E.identifiable) << E.relative_std << " nu " << r.parameters[1].relative_std;
  EXPECT_GT(std::abs(E.value / 1e5 - 1.0), 0.01) << E.value;  // biased by the held nu
  EXPECT_LT(E.ci95_lo, 1e5);
  EXPECT_GT(E.ci95_hi, 1e5);
}

TEST(Identify, ASwappedMarkerIsDownWeighted) {
  const Robot truth = robot_model();
  IdentificationRecord rec = record_of(truth.model, random_force(1.0, 20.0, 5, 0.002), 5, 1e-5, 3);
  std::swap(rec.markers.markers[0], rec.markers.markers[1]);  // labels exchanged by the tracker
  const IdentificationResult r = dynamic_stage_with_known_nu(truth, rec, 1e-5);
  EXPECT_NEAR(r.material.youngs_modulus / 1e5, 1.0, 5e-3);
  EXPECT_EQ(r.outlier_markers.size(), 2u);
}

TEST(Identify, WritesARobotFileWithTheIdentifiedMaterial) {
  const proprio::test::ScratchFolder dir("proprio_identify_test");
  {
    std::ofstream(dir / "robot.yaml") << kRobot;
  }
  Material m{1.234e5, 0.41, 987.5, 0.25, 0.0031};
  write_identified_robot(dir / "robot.yaml", m, dir / "identified.yaml");
  const RobotSpec back = load_robot(dir / "identified.yaml");
  EXPECT_EQ(back.material.youngs_modulus, m.youngs_modulus);
  EXPECT_EQ(back.material.poisson_ratio, m.poisson_ratio);
  EXPECT_EQ(back.material.density, m.density);
  EXPECT_EQ(back.material.rayleigh_mass, m.rayleigh_mass);
  EXPECT_EQ(back.material.rayleigh_stiffness, m.rayleigh_stiffness);
  EXPECT_EQ(back.name, "block");
  ASSERT_TRUE(back.gravity.has_value());
}

TEST(Identify, RefusesRecordsAndOptionsItCannotUse) {
  const Robot s = robot_model();
  const IdentificationRecord good = record_of(s.model, random_force(0.2, 5.0, 1, 0.002), 5, 0.0, 1);
  IdentifyOptions o;
  o.stage = IdentifyStage::static_only;

  IdentificationRecord r = good;
  r.sites.pop_back();
  EXPECT_EQ(error_message([&] { identify(s.robot, s.model, r, o); }), "marker 'm8' of the marker record has no site");

  r = good;
  r.force_case.clear();
  EXPECT_EQ(error_message([&] { identify(s.robot, s.model, r, o); }),
            "a force log needs the contact case it presses (--case NAME)");

  r = good;
  r.force_case = "side";
  EXPECT_EQ(error_message([&] { identify(s.robot, s.model, r, o); }), "no contact case named 'side'; available: 'tip'");

  r = good;
  r.markers.t.back() += 1.0;
  EXPECT_NE(error_message([&] { identify(s.robot, s.model, r, o); }).find("lies outside the inputs log"),
            std::string::npos);

  IdentifyOptions bad = o;
  bad.fixed["young"] = 1.0;
  EXPECT_EQ(error_message([&] { identify(s.robot, s.model, good, bad); }),
            "unknown parameter 'young' (the parameters: youngs_modulus, poisson_ratio, density, rayleigh_mass, "
            "rayleigh_stiffness)");
  bad.fixed = {{"poisson_ratio", 0.5}};
  EXPECT_EQ(error_message([&] { identify(s.robot, s.model, good, bad); }),
            "--fix poisson_ratio=0.5: must lie in [-0.5, 0.49], the robot file's limits (docs/robot-file.md, \"Limits\")");
  EXPECT_EQ(error_message([] { parse_identify_stage("quasi"); }), "--stage quasi: must be static, dynamic or both");
}
