// Test models: PMI discretization of a reduced model (MATH.md §4) and a CRTP base turning a
// proprio::ModelData built once at run time into a type satisfying the model concept. The
// numerical helpers are compiled once, in models.cpp (library proprio_test_models), not in every
// test's translation unit.
#pragma once

#include <Eigen/Core>

#include "proprio/model.hpp"

namespace proprio_test {

/// MATH.md §4: A1, Af, Ap from Mr, Cr, Kr, Brf = U_1^T A_e, Brp = U_1^T B_p and T (models.cpp).
void pmi_discretize(proprio::DynamicModel& d);

/// Copies dynamic model data into fixed-size data (sizes must match).
template <class Data>
Data fixed_model(const proprio::DynamicModel& d) {
  Data m;
#define PROPRIO_TEST_COPY(name, rows, cols, rows_text, cols_text, doc) m.name = d.name;
  PROPRIO_MODEL_MATRICES(PROPRIO_TEST_COPY)
#undef PROPRIO_TEST_COPY
  m.dt = d.dt;
  m.contact_case = d.contact_case;
  return m;
}

/// Gives a model type the static member functions of the concept from `D::data()`.
template <class D, int R, int Q, int P, int NO>
struct ModelFromData {
  static constexpr int r = R, q = Q, p = P, outputs = NO;
  using Data = proprio::ModelData<R, Q, P, NO>;
  static const proprio::Mat<2 * R, 2 * R>& A1() { return D::data().A1; }
  static const proprio::Mat<2 * R, Q>& Af() { return D::data().Af; }
  static const proprio::Mat<2 * R, P>& Ap() { return D::data().Ap; }
  static const proprio::Mat<R, R>& Mr() { return D::data().Mr; }
  static const proprio::Mat<R, R>& Cr() { return D::data().Cr; }
  static const proprio::Mat<R, R>& Kr() { return D::data().Kr; }
  static const proprio::Mat<R, Q>& Brf() { return D::data().Brf; }
  static const proprio::Mat<R, P>& Brp() { return D::data().Brp; }
  static const proprio::Mat<Q, R>& projection_gain() { return D::data().projection_gain; }
  static const proprio::Mat<3 * NO, R>& U1_out() { return D::data().U1_out; }
  static const proprio::Mat<3 * NO, Q>& Phi_out() { return D::data().Phi_out; }
};

}  // namespace proprio_test
