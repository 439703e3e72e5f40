// A model type missing one of the concept's matrices.
#include "common.hpp"

#ifdef PROPRIO_KO
struct Broken {
  static constexpr int r = 2, q = 1, p = 0, outputs = 1, contact_case = 0;
  static constexpr double dt = 1e-3;
  static constexpr const char* name = "broken";
  // A1() missing
  static const proprio::Mat<4, 1>& Af() { return cf::Oscillator::Af(); }
  static const proprio::Mat<4, 0>& Ap() { return cf::Oscillator::Ap(); }
  static const proprio::Mat<2, 2>& Mr() { return cf::Oscillator::Mr(); }
  static const proprio::Mat<2, 2>& Cr() { return cf::Oscillator::Cr(); }
  static const proprio::Mat<2, 2>& Kr() { return cf::Oscillator::Kr(); }
  static const proprio::Mat<2, 1>& Brf() { return cf::Oscillator::Brf(); }
  static const proprio::Mat<2, 0>& Brp() { return cf::Oscillator::Brp(); }
  static const proprio::Mat<1, 2>& projection_gain() { return cf::Oscillator::projection_gain(); }
  static const proprio::Mat<3, 2>& U1_out() { return cf::Oscillator::U1_out(); }
  static const proprio::Mat<3, 1>& Phi_out() { return cf::Oscillator::Phi_out(); }
};
#else
using Broken = cf::Oscillator;
#endif

int main() {
  static_assert(proprio::check_model<Broken>(), "");
  return proprio::is_reduced_model_v<Broken> ? 0 : 1;
}
