// Test and benchmark models of any size: Synthetic<R, Q, P, NO, Seed> is a reduced model with
// M-orthonormal coordinates (Mr = I), modal frequencies 5, 10, 15, ... Hz rotated by a random
// orthogonal matrix, Rayleigh damping, random input matrices; SyntheticImus<Model, M, Rates>
// a random H U_1 (full column rank when 6M >= R, and marked unobservable otherwise, as the
// generator would).
#pragma once

#include <Eigen/Core>

#include "models/pmi.hpp"
#include "proprio/model.hpp"

namespace proprio_test {

/// Entries drawn from N(0, 1) by std::mt19937 with the given seed (models.cpp).
Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, unsigned seed);

/// The synthetic reduced model as dynamic-size data: one code path (and one instantiation) for
/// every size; the fixed-size model types below copy it, so both paths see identical numbers.
proprio::DynamicModel synthetic_model(int r, int q, int p, int no, unsigned seed, double dt = 1e-3);

/// H U_1 of a synthetic sensor set with m IMUs (6m x r).
Eigen::MatrixXd synthetic_hu1(int m, int r, unsigned seed);

template <int R, int Q, int P, int NO = 1, unsigned Seed = 1>
struct Synthetic : ModelFromData<Synthetic<R, Q, P, NO, Seed>, R, Q, P, NO> {
  using Data = proprio::ModelData<R, Q, P, NO>;
  static constexpr double dt = 1e-3;
  static constexpr const char* name = "synthetic";
  static constexpr int contact_case = 0;
  static constexpr bool pmi_structured = true;  // pmi_discretize(), as a generated model declares it
  static const Data& data() {
    static const Data d = fixed_model<Data>(synthetic_model(R, Q, P, NO, Seed, dt));
    return d;
  }
};

template <class Model, int M, bool Rates, unsigned Seed = 7>
struct SyntheticImus {
  using model = Model;
  static constexpr int imus = M;
  static constexpr bool rates = Rates;
  static constexpr bool observable = 6 * M >= Model::r;
  static constexpr int pressures = Model::p;
  static const Eigen::Matrix<double, 6 * M, Model::r>& HU1() {
    static const Eigen::Matrix<double, 6 * M, Model::r> h = synthetic_hu1(M, Model::r, Seed);
    return h;
  }
};

}  // namespace proprio_test
