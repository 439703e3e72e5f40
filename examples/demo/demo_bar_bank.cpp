// proprio-demo, bar moving-contact study: the static bank it is compared with, a SwitchingEstimator
// over the 10 generated cases' StaticLeastSquares estimators in identify mode (the quasi-static
// likelihood ratio with a force prior; docs/demo.md, "Moving contact").
#include "demo_bar.hpp"

#include <memory>
#include <utility>

namespace proprio::demo {
namespace {

template <class Model, class Sensors>
using BankEstimator = Estimator<Model, Sensors, NoiseFor<Model, Sensors>, strategies::StaticLeastSquares>;

template <std::size_t I>
BankEstimator<CaseModel<I>, CaseSensors<I>> bank_member(double heading_drift_rad, double force_sigma) {
  StaticLeastSquaresOptions o;
  o.lambda = CaseSensors<I>::lambda;
  o.compute_likelihood = true;  // the quasi-static likelihood ratio: the identification score
  o.identification_force_sigma = force_sigma;
  auto noise = default_noise<CaseModel<I>, CaseSensors<I>>();
  if (heading_drift_rad > 0.0) noise = with_heading_drift<bar::info, CaseModel<I>, CaseSensors<I>>(noise, heading_drift_rad);
  return BankEstimator<CaseModel<I>, CaseSensors<I>>(noise, o);
}

template <std::size_t... I>
auto make_bank(std::index_sequence<I...>, const SwitchingOptions& options, double heading_drift_rad, double force_sigma) {
  using Bank = SwitchingEstimator<bar::cases, BankEstimator<CaseModel<I>, CaseSensors<I>>...>;
  return std::make_unique<Bank>(bank_member<I>(heading_drift_rad, force_sigma)..., options);
}

}  // namespace

Trace bar_bank_replay(const BarRecord& rec, const SwitchingOptions& so, double heading_drift_rad, double force_sigma) {
  auto bank = make_bank(std::make_index_sequence<bar::cases::count>{}, so, heading_drift_rad, force_sigma);
  if (bank->status() != Status::ok) throw codegen::Error(std::string("bar switching estimator: ") + to_string(bank->status()));
  return replay_record(*bank, rec);
}

}  // namespace proprio::demo
