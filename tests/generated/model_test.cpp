// Generated code against the online engine (issue 5): the generated types satisfy the concepts,
// reproduce the offline reduced model, and their gains are the ones the online strategies compute.
//  - proprio/robots/tiny/...: generated at build time from data/tiny.yaml by proprio_generate();
//  - proprio/robots/{bar,pneunet}/...: the committed generated/ (examples/robots/*.yaml).
#include <gtest/gtest.h>

#include <random>
#include <tuple>
#include <utility>

#include "proprio/codegen/emit.hpp"
#include "proprio/estimator.hpp"
#include "proprio/robots/tiny/tiny.hpp"
#if PROPRIO_HAVE_COMMITTED_ROBOTS
#include "proprio/robots/bar/bar.hpp"
#include "proprio/robots/pneunet/pneunet.hpp"
#endif
#include "proprio/strategies/static_least_squares.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"
#include "proprio/switching.hpp"

namespace {

namespace tiny = proprio::robots::tiny;
#if PROPRIO_HAVE_COMMITTED_ROBOTS
namespace bar = proprio::robots::bar;
namespace pneunet = proprio::robots::pneunet;
#endif

template <class Cases, std::size_t... I>
constexpr bool all_cases_satisfy_the_concepts(std::index_sequence<I...>) {
  return ((proprio::check_model<std::tuple_element_t<I, typename Cases::models>>() &&
           proprio::check_sensors<std::tuple_element_t<I, typename Cases::models>,
                                  std::tuple_element_t<I, typename Cases::sensors>>() &&
           std::tuple_element_t<I, typename Cases::models>::contact_case == static_cast<int>(I)) &&
          ...);
}
template <class Cases>
constexpr bool all_cases_satisfy_the_concepts() {
  return all_cases_satisfy_the_concepts<Cases>(std::make_index_sequence<Cases::count>{});
}
static_assert(all_cases_satisfy_the_concepts<tiny::cases>());
static_assert(tiny::mid::r == 6 && tiny::tip::r == 6, "tiny.yaml asks for r = 6");
#if PROPRIO_HAVE_COMMITTED_ROBOTS
static_assert(all_cases_satisfy_the_concepts<bar::cases>());
static_assert(all_cases_satisfy_the_concepts<pneunet::cases>());
static_assert(proprio::is_reduced_model_v<bar::seg3> && bar::cases::count == 10 && bar::info::case_count == 10);
static_assert(pneunet::tip::p == 2 && pneunet::tip_sensors::pressures == 2);
// The committed robots are observable by construction (docs/codegen.md): rank(H U_1) = r in every
// case, so no committed sensor set needs --allow-unobservable.
template <class Cases, std::size_t... I>
constexpr bool all_sensor_sets_observable(std::index_sequence<I...>) {
  return ((std::tuple_element_t<I, typename Cases::sensors>::observable &&
           std::tuple_element_t<I, typename Cases::sensors>::hu1_rank == std::tuple_element_t<I, typename Cases::models>::r) &&
          ...);
}
static_assert(all_sensor_sets_observable<bar::cases>(std::make_index_sequence<bar::cases::count>{}),
              "a committed bar sensor set is unobservable: regenerate generated/ (docs/codegen.md)");
static_assert(all_sensor_sets_observable<pneunet::cases>(std::make_index_sequence<pneunet::cases::count>{}),
              "the committed PneuNet sensor set is unobservable: regenerate generated/ (docs/codegen.md)");
#endif

const proprio::codegen::GeneratedRobot& offline_tiny() {
  static const proprio::codegen::GeneratedRobot g =
      proprio::codegen::generate(std::filesystem::path(PROPRIO_GENERATED_DATA_DIR) / "tiny.yaml");
  return g;
}

double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

// The generated model type, stepped with its fixed-size matrices, against the offline reduced
// model's own PMI matrices (discretize()) on a random force and the offline transfer to outputs.
template <class Model>
void expect_reproduces_offline(const proprio::codegen::GeneratedCase& c) {
  const proprio::codegen::ReducedDiscreteModel d = proprio::codegen::discretize(c.model);
  ASSERT_EQ(Model::r, c.model.r);
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  const auto A1 = Model::A1();
  const auto Af = Model::Af();
  const auto U1o = Model::U1_out();
  proprio::Vec<2 * Model::r> z = proprio::Vec<2 * Model::r>::Zero();
  Eigen::VectorXd zr = Eigen::VectorXd::Zero(2 * c.model.r);
  double err = 0.0, scale = 0.0;
  for (int k = 0; k < 400; ++k) {
    proprio::Vec<Model::q> f;
    for (int i = 0; i < Model::q; ++i) f(i) = 0.01 * n01(rng);
    z = (A1 * z + Af * f).eval();
    zr = d.A1 * zr + d.Af * Eigen::VectorXd(f);
    const Eigen::VectorXd y = U1o * z.template tail<Model::r>();
    const Eigen::VectorXd yr = c.U1_out * zr.tail(c.model.r);
    err = std::max(err, (y - yr).norm());
    scale = std::max(scale, yr.norm());
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LT(err / scale, 1e-12) << Model::name;
  EXPECT_EQ(Eigen::MatrixXd(Model::A1()), d.A1) << "A1 not emitted to the bit";
  EXPECT_EQ(Eigen::MatrixXd(Model::projection_gain()), c.projection_gain);
}

TEST(GeneratedModel, ReproducesTheOfflineReducedModel) {
  ASSERT_EQ(offline_tiny().cases.size(), 2u);
  expect_reproduces_offline<tiny::mid>(offline_tiny().cases[0]);
  expect_reproduces_offline<tiny::tip>(offline_tiny().cases[1]);
  EXPECT_STREQ(tiny::info::source_hash, offline_tiny().source_hash.c_str());
}

// StaticLeastSquares with the generated lambda and default R computes the generated static gain,
// and both reproduce a direct solve of (3.4).
TEST(GeneratedModel, StaticGainIsTheOnlineStrategysGainAndADirectSolve) {
  using M = tiny::tip;
  using S = tiny::tip_sensors;
  using N = proprio::NoiseFor<M, S>;
  const N noise = N::make(S::default_R_diagonal().asDiagonal(), S::default_Qz_diagonal().asDiagonal(),
                          S::default_Cf_diagonal().asDiagonal());
  ASSERT_EQ(noise.status(), proprio::Status::ok);
  proprio::StaticLeastSquaresOptions o;
  o.lambda = S::lambda;
  proprio::Estimator<M, S, N, proprio::strategies::StaticLeastSquares> est(noise, o);
  ASSERT_EQ(est.status(), proprio::Status::ok);
  EXPECT_LT(rel(est.core().gain(), S::static_gain()), 1e-12);
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  proprio::Vec<12 * S::imus> y;
  for (int i = 0; i < y.size(); ++i) y(i) = 1e-4 * n01(rng);
  ASSERT_EQ(est.step(y), proprio::Status::ok);
  const Eigen::VectorXd yd = y.tail<6 * S::imus>();
  const Eigen::MatrixXd HU1 = S::HU1();
  const Eigen::VectorXd w = S::default_R_diagonal().tail<6 * S::imus>().cwiseInverse();
  const Eigen::MatrixXd A = HU1.transpose() * w.asDiagonal() * HU1 + S::lambda * Eigen::MatrixXd(M::Kr());
  const Eigen::VectorXd direct = A.ldlt().solve(HU1.transpose() * w.asDiagonal() * yd);
  EXPECT_LT(rel(S::static_gain() * yd, direct), 1e-10);
  EXPECT_LT(rel(est.xi(), direct), 1e-10);
  EXPECT_LT(rel(est.force(), M::projection_gain() * direct), 1e-10);
}

template <class M, class S>
void expect_online_gain_matches() {
  using N = proprio::NoiseFor<M, S>;
  static_assert(S::has_steady_state_gain, "the generator found no steady-state gain");
  const N noise = N::make(S::default_R_diagonal().asDiagonal(), S::default_Qz_diagonal().asDiagonal(),
                          S::default_Cf_diagonal().asDiagonal());
  ASSERT_EQ(noise.status(), proprio::Status::ok) << M::name;
  proprio::Estimator<M, S, N, proprio::strategies::SteadyStateKalman> est(noise);
  ASSERT_EQ(est.status(), proprio::Status::ok) << M::name;
  EXPECT_LT(rel(est.core().gain(), S::steady_state_gain()), 1e-9) << M::name;
}

TEST(GeneratedModel, SteadyStateGainIsTheOnlineDareSolution) {
  expect_online_gain_matches<tiny::mid, tiny::mid_sensors>();
  expect_online_gain_matches<tiny::tip, tiny::tip_sensors>();
#if PROPRIO_HAVE_COMMITTED_ROBOTS
  expect_online_gain_matches<bar::seg3, bar::seg3_sensors>();
  expect_online_gain_matches<pneunet::tip, pneunet::tip_sensors>();
#endif
}

// The case list drives a SwitchingEstimator; a scheduled switch carries xi over by T_10.
TEST(GeneratedModel, CaseListDrivesTheSwitchingEstimator) {
  using K = proprio::strategies::SteadyStateKalman;
  using N0 = proprio::NoiseFor<tiny::mid, tiny::mid_sensors>;
  using N1 = proprio::NoiseFor<tiny::tip, tiny::tip_sensors>;
  using E0 = proprio::Estimator<tiny::mid, tiny::mid_sensors, N0, K>;
  using E1 = proprio::Estimator<tiny::tip, tiny::tip_sensors, N1, K>;
  const N0 n0 = N0::make(tiny::mid_sensors::default_R_diagonal().asDiagonal(),
                         tiny::mid_sensors::default_Qz_diagonal().asDiagonal(),
                         tiny::mid_sensors::default_Cf_diagonal().asDiagonal());
  const N1 n1 = N1::make(tiny::tip_sensors::default_R_diagonal().asDiagonal(),
                         tiny::tip_sensors::default_Qz_diagonal().asDiagonal(),
                         tiny::tip_sensors::default_Cf_diagonal().asDiagonal());
  proprio::SwitchingEstimator<tiny::cases, E0, E1> sw{E0(n0), E1(n1)};
  ASSERT_EQ(sw.status(), proprio::Status::ok);
  // A static tip load seen in case 0's model, then a switch to case 1.
  const Eigen::VectorXd x = offline_tiny().cases[1].Phi * Eigen::Vector3d(0.0, 0.002, 0.0);
  const Eigen::VectorXd xi0 = offline_tiny().cases[0].model.U1.colPivHouseholderQr().solve(x);
  proprio::Vec<24> y;
  y << tiny::mid_sensors::HU1() * proprio::Vec<6>::Zero(), tiny::mid_sensors::HU1() * proprio::Vec<6>(xi0);
  for (int k = 0; k < 300; ++k) ASSERT_TRUE(sw.step(y) == proprio::Status::ok);
  const Eigen::VectorXd before = sw.estimator<0>().xi();
  ASSERT_EQ(sw.switch_to(1), proprio::Status::ok);
  EXPECT_EQ(sw.active_case(), 1u);
  const Eigen::VectorXd after = sw.estimator<1>().xi();
  EXPECT_LT(rel(after, Eigen::MatrixXd(tiny::cases::transfer<1, 0>()) * before), 1e-12);
  EXPECT_LT(rel(Eigen::MatrixXd(tiny::cases::transfer<1, 0>()), offline_tiny().transfer[1][0]), 1e-15);
  EXPECT_EQ(Eigen::MatrixXd(tiny::cases::transfer<1, 1>()), Eigen::MatrixXd::Identity(6, 6));
}

TEST(GeneratedModel, MetadataDescribesTheRobot) {
#if PROPRIO_HAVE_COMMITTED_ROBOTS
  EXPECT_STREQ(bar::info::robot, "bar");
  EXPECT_STREQ(bar::info::source_file, "bar.yaml");
  EXPECT_EQ(bar::info::imus, 3);
  EXPECT_EQ(bar::info::outputs, 3 * 3 + 10);
  EXPECT_STREQ(bar::info::case_names[3], "seg3");
  EXPECT_STREQ(bar::info::output_names[9 + 3], "seg3.centre");
  EXPECT_EQ(pneunet::info::chambers, 2);
  EXPECT_DOUBLE_EQ(pneunet::info::dt, 0.001);
#endif
  EXPECT_EQ(tiny::info::n, offline_tiny().n);
  // Output positions are on the plates: IMU a's plate nodes are near its site.
  const auto pos = tiny::info::output_positions();
  const auto sites = tiny::info::imu_sites();
  for (int k = 0; k < 3; ++k) EXPECT_LT((pos.col(k) - sites.col(0)).norm(), 0.01);
}

}  // namespace
