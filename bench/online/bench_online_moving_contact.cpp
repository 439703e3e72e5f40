// MovingContactEstimator step latency (include/proprio/moving_contact.hpp) on the generated bar's
// 10 contact cases (3 IMUs with rates, r = 6-9) and on the 3-case test chain (2 IMUs, r = 9). The
// record: the reduced models themselves as the truth (superposition), the load moved every 0.5 s
// through the cases, so that the timed steps include the spawns and the switches; white noise of
// the generator's default R; the estimator's R is that default, or with the rate rows' variance
// x 1000 as in the demo. Counters as every online benchmark (bench_common.hpp). Not part of the
// fixed-size grid: the grid's one-point translation units compile nothing of this program.
#include "bench_common.hpp"

#ifndef PROPRIO_BENCH_FIXED_R
#include <memory>
#include <tuple>

#include "models/chain.hpp"
#include "proprio/moving_contact.hpp"
#include "proprio/robots/bar/cases.hpp"

PROPRIO_BENCH_COUNT_ALLOCATIONS

namespace {

namespace bar = proprio::robots::bar;
using proprio::NoiseFor;

template <class Cases, std::size_t I>
using CaseModel = std::tuple_element_t<I, typename Cases::models>;
template <class Cases, std::size_t I>
using CaseSensors = std::tuple_element_t<I, typename Cases::sensors>;

/// y of the superposed reduced responses (the estimator's own model, with the static correction
/// of generated sensor sets) plus white noise of the default R's diagonal, `samples` long.
template <class Cases, std::size_t... I>
std::vector<Eigen::VectorXd> bar_record(int samples, int dwell, std::index_sequence<I...>) {
  constexpr std::size_t n = sizeof...(I);
  std::array<Eigen::MatrixXd, n> A1{Eigen::MatrixXd(CaseModel<Cases, I>::A1())...};
  std::array<Eigen::MatrixXd, n> Af{Eigen::MatrixXd(CaseModel<Cases, I>::Af())...};
  std::array<Eigen::MatrixXd, n> HU1{Eigen::MatrixXd(CaseSensors<Cases, I>::HU1())...};
  std::array<Eigen::MatrixXd, n> D{(Eigen::MatrixXd(CaseSensors<Cases, I>::static_response()) -
                                    HU1[I] * Eigen::MatrixXd(CaseModel<Cases, I>::Kr()).llt().solve(Eigen::MatrixXd(CaseModel<Cases, I>::Brf())))...};
  std::array<Eigen::VectorXd, n> z{Eigen::VectorXd::Zero(2 * CaseModel<Cases, I>::r)...};
  const Eigen::VectorXd sigma = CaseSensors<Cases, 0>::default_R_diagonal().cwiseSqrt();
  const Eigen::Index nd = HU1[0].rows();
  std::mt19937 gen(4);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int order[6] = {9, 5, 7, 3, 8, 6};
  const Eigen::Vector3d f(2e-3, 2e-3, 0.0);
  std::vector<Eigen::VectorXd> ys;
  for (int k = 0; k < samples; ++k) {
    const std::size_t c = static_cast<std::size_t>(order[(k / dwell) % 6]);
    Eigen::VectorXd y = Eigen::VectorXd::Zero(2 * nd);
    for (std::size_t j = 0; j < n; ++j) {
      z[j] = A1[j] * z[j] + (j == c ? Eigen::VectorXd(Af[j] * f) : Eigen::VectorXd::Zero(z[j].size()));
      const Eigen::Index r = HU1[j].cols();
      y.head(nd) += HU1[j] * z[j].head(r);
      y.tail(nd) += HU1[j] * z[j].tail(r);
      if (j == c) y.tail(nd) += D[j] * f;
    }
    for (Eigen::Index i = 0; i < y.size(); ++i) y(i) += sigma(i) * normal(gen);
    ys.push_back(y);
  }
  return ys;
}

template <class Cases, std::size_t... I>
typename proprio::MovingContactEstimator<Cases>::NoiseTuple bar_noises(double rate_scale, std::index_sequence<I...>) {
  const auto r = [&](auto R) {  // the rate rows' variance x rate_scale
    R.head(R.size() / 2) *= rate_scale;
    return R;
  };
  return {NoiseFor<CaseModel<Cases, I>, CaseSensors<Cases, I>>::make(
      r(CaseSensors<Cases, I>::default_R_diagonal()).asDiagonal(), CaseSensors<Cases, I>::default_Qz_diagonal().asDiagonal(),
      (CaseSensors<Cases, I>::default_Cf_diagonal().cwiseProduct(Eigen::Vector3d(1e-2, 1e-2, 1e-8))).asDiagonal())...};
}

void BarTenCases(benchmark::State& state) {
  using Est = proprio::MovingContactEstimator<bar::cases>;
  constexpr auto seq = std::make_index_sequence<bar::cases::count>{};
  const std::vector<Eigen::VectorXd> record = bar_record<bar::cases>(3000, 500, seq);
  std::vector<Est::Measurement> ys(record.begin(), record.end());
  proprio::MovingContactOptions o;
  o.initial_case = 9;
  o.challenger_force_sigma = 1e-3;
  o.initial_force_variance = 1e-5;
  // the rate rows' variance x state.range(0): at x 1 the wrong challengers drop within a few
  // samples; at the demo's x 1000 most live their whole window, as on the demo's record (docs/performance.md)
  auto est = std::make_unique<Est>(bar_noises<bar::cases>(static_cast<double>(state.range(0)), seq), o);
  if (est->status() != proprio::Status::ok) {
    state.SkipWithError("estimator not constructed");
    return;
  }
  double switches = 0.0, records = 0.0;
  proprio_bench::timed_loop(state, static_cast<int>(ys.size()), [&](int i) {
    if (i == 0) {  // the record restarts: so does the estimator
      switches += static_cast<double>(est->switches()), records += 1.0;
      est->reset();
    }
    return est->step(ys[static_cast<std::size_t>(i)]);
  });
  state.counters["switches_per_record"] = switches / std::max(1.0, records - 1.0);  // 5 moves
}

void ChainThreeCases(benchmark::State& state) {
  using Est = proprio::MovingContactEstimator<proprio_test::ChainMovingCases>;
  using CN = NoiseFor<proprio_test::Chain0, proprio_test::ChainImus<proprio_test::Chain0>>;
  proprio_test::ChainReducedSuperposition truth;
  std::mt19937 gen(4);
  std::normal_distribution<double> normal(0.0, 1e-6);
  std::vector<Est::Measurement> ys;
  for (int k = 0; k < 3000; ++k) {
    Est::Measurement y = truth.step((k / 500) % 3, Eigen::Vector3d(0.3, 0.1, -0.25));
    for (int i = 0; i < y.size(); ++i) y(i) += normal(gen);
    ys.push_back(y);
  }
  const CN n = proprio_test::diagonal_noise<CN>(1e-6, 1e-14, 1e-8);
  proprio::MovingContactOptions o;
  o.challenger_force_sigma = 0.1;
  o.initial_force_variance = 0.25;
  auto est = std::make_unique<Est>(Est::NoiseTuple{n, n, n}, o);
  double switches = 0.0, records = 0.0;
  proprio_bench::timed_loop(state, static_cast<int>(ys.size()), [&](int i) {
    if (i == 0) {
      switches += static_cast<double>(est->switches()), records += 1.0;
      est->reset();
    }
    return est->step(ys[static_cast<std::size_t>(i)]);
  });
  state.counters["switches_per_record"] = switches / std::max(1.0, records - 1.0);  // 5 moves
}

}  // namespace

BENCHMARK(BarTenCases)->Name("MovingContact/Fixed/bar:10cases/imus:3/rate_variance_x")->Arg(1)->Arg(1000);
BENCHMARK(ChainThreeCases)->Name("MovingContact/Fixed/chain:3cases/imus:2");
BENCHMARK_MAIN();
#endif
