// Test robot with a full-order model, for switching and case identification: a clamped chain
// of 10 nodes x 3 directions (n = 30), lumped masses, springs of different stiffness per
// direction, Rayleigh damping. A contact case loads one node with a 3-component force (A_e = the
// node's three unit columns); nodes are numbered from 0 (node 0 next to the clamp, node 9 the
// tip): case 0 loads node 2, case 1 node 7, case 2 node 9. Each case's basis U (n x 9) is the
// Ritz basis of MATH.md §3: the 6 lowest modes plus the static correction K^-1 A_e,
// M-orthonormalized. Two IMUs on plates (nodes 1,2,3) and (6,7,8): H rows u_i - u_j, u_j - u_k
// (MATH.md (4.3)). Output node: the tip. Transfers T_ji = (U_j^T M U_j)^-1 U_j^T M U_i (§8).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include <tuple>

#include "models/pmi.hpp"

namespace proprio_test {

struct ChainFull {
  static constexpr int nodes = 10, n = 30, r = 9;
  Eigen::MatrixXd M, K, C, H;
  static const ChainFull& get();  // models.cpp
  static Eigen::MatrixXd Ae(int node) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, 3);
    A.block(3 * node, 0, 3, 3).setIdentity();
    return A;
  }
  /// Ritz basis of the case loading `node` (models.cpp).
  static Eigen::MatrixXd basis(int node);
};

/// The reduced model of the case loading `node` (models.cpp): Mr, Cr, Kr, Brf by the case's basis,
/// the (3.5) projection gain of the full-order Phi = K^-1 A_e, the tip as the output node.
proprio::DynamicModel chain_case_model(int node, int contact_case, double dt);
/// T_ji = (U_j^T M U_j)^-1 U_j^T M U_i of §8 between the cases loading these nodes (models.cpp).
Eigen::MatrixXd chain_transfer(int to_node, int from_node);

template <int Node, int Index>
struct ChainCase : ModelFromData<ChainCase<Node, Index>, 9, 3, 0, 1> {
  using Data = proprio::ModelData<9, 3, 0, 1>;
  static constexpr double dt = 1e-3;
  static constexpr const char* name = "chain";
  static constexpr int contact_case = Index;
  static constexpr int node = Node;
  static const Data& data() {
    static const Data d = fixed_model<Data>(chain_case_model(Node, Index, dt));
    return d;
  }
  static const Eigen::MatrixXd& U() {
    static const Eigen::MatrixXd u = ChainFull::basis(Node);
    return u;
  }
};

template <class Case>
struct ChainImus {
  using model = Case;
  static constexpr int imus = 2;
  static constexpr bool rates = true;
  static constexpr bool observable = true;
  static constexpr int pressures = 0;
  static Eigen::Matrix<double, 12, 9> HU1() { return ChainFull::get().H * Case::U(); }
};

// The contact nodes are chosen so that the IMUs tell the cases apart. An IMU sees only the strain
// across its plate, and the static response of this clamped chain to a load at node c grows
// linearly up to c and is flat beyond it: loads at nodes 3 and 6 (the session-1 choice) both strain
// all of plate (1,2,3) and none of plate (6,7,8), so those two cases were indistinguishable and
// case identification picked either. Node 2 strains only the first pair of plate 1, node 7 all of
// plate 1 and the first pair of plate 2, node 9 both plates: three independent patterns.
using Chain0 = ChainCase<2, 0>;
using Chain1 = ChainCase<7, 1>;
using Chain2 = ChainCase<9, 2>;

struct ChainCases {
  using models = std::tuple<Chain0, Chain1, Chain2>;
  template <std::size_t To, std::size_t From>
  static Eigen::Matrix<double, 9, 9> transfer() {
    using T = std::tuple_element_t<To, models>;
    using F = std::tuple_element_t<From, models>;
    return chain_transfer(T::node, F::node);
  }
};

/// Full-order PMI simulator of the chain (MATH.md §2): M1 v+ + M2 v + K x = u.
struct ChainSimulator {
  Eigen::MatrixXd M1, M2;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::VectorXd x, v;
  double T;
  explicit ChainSimulator(double dt);  // models.cpp
  void step(const Eigen::VectorXd& u);
  /// y = [H v; H x] (rates first, MATH.md (3.12)).
  Eigen::Matrix<double, 24, 1> measure() const {
    const Eigen::MatrixXd& H = ChainFull::get().H;
    Eigen::Matrix<double, 24, 1> y;
    y << H * v, H * x;
    return y;
  }
};

/// The cases with their sensor sets, for MovingContactEstimator.
struct ChainMovingCases {
  using models = std::tuple<Chain0, Chain1, Chain2>;
  using sensors = std::tuple<ChainImus<Chain0>, ChainImus<Chain1>, ChainImus<Chain2>>;
};

/// The reduced models as the truth: each case's state driven by the force while the load is on
/// it, free otherwise (the superposition the estimator assumes; no static correction: ChainImus
/// has no static_response()).
struct ChainReducedSuperposition {
  Eigen::Matrix<double, 18, 1> z[3] = {Eigen::Matrix<double, 18, 1>::Zero(), Eigen::Matrix<double, 18, 1>::Zero(),
                                       Eigen::Matrix<double, 18, 1>::Zero()};
  template <class C>
  static Eigen::Matrix<double, 24, 1> measure_one(const Eigen::Matrix<double, 18, 1>& z) {
    Eigen::Matrix<double, 24, 1> y;
    y << ChainImus<C>::HU1() * z.head<9>(), ChainImus<C>::HU1() * z.tail<9>();
    return y;
  }
  Eigen::Matrix<double, 24, 1> step(int loaded, const Eigen::Vector3d& f) {
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    z[0] = Chain0::A1() * z[0] + Chain0::Af() * (loaded == 0 ? f : zero);
    z[1] = Chain1::A1() * z[1] + Chain1::Af() * (loaded == 1 ? f : zero);
    z[2] = Chain2::A1() * z[2] + Chain2::Af() * (loaded == 2 ? f : zero);
    return measure_one<Chain0>(z[0]) + measure_one<Chain1>(z[1]) + measure_one<Chain2>(z[2]);
  }
};

}  // namespace proprio_test
