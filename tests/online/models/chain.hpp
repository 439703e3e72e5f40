// Test robot with a full-order model, for switching and case identification: a clamped chain
// of 10 nodes x 3 directions (n = 30), lumped masses, springs of different stiffness per
// direction, Rayleigh damping. A contact case loads one node with a 3-component force (A_e = the
// node's three unit columns); nodes are numbered from 0 (node 0 next to the clamp, node 9 the
// tip): case 0 loads node 2, case 1 node 7, case 2 node 9. Each case's basis U (n x 9) is the
// Ritz basis of MATH.md §3: the 6 lowest modes plus the static correction K^-1 A_e,
// M-orthonormalized. Two IMUs on plates (nodes 1,2,3) and (6,7,8): H rows u_i - u_j, u_j - u_k
// (MATH.md (4.3)). Output node: the tip. Transfers T_ji = (U_j^T M U_j)^-1 U_j^T M U_i (§8).
#pragma once

#include <Eigen/Dense>

#include <tuple>

#include "models/pmi.hpp"

namespace proprio_test {

struct ChainFull {
  static constexpr int nodes = 10, n = 30, r = 9;
  Eigen::MatrixXd M, K, C, H;
  static const ChainFull& get() {
    static const ChainFull c = [] {
      ChainFull f;
      Eigen::MatrixXd K1 = Eigen::MatrixXd::Zero(nodes, nodes);
      for (int i = 0; i < nodes; ++i) {
        K1(i, i) = (i == nodes - 1) ? 1.0 : 2.0;
        if (i + 1 < nodes) K1(i, i + 1) = K1(i + 1, i) = -1.0;
      }
      const Eigen::Vector3d kdir(1.0, 1.7, 2.9);
      f.K = Eigen::MatrixXd::Zero(n, n);
      for (int a = 0; a < nodes; ++a)
        for (int b = 0; b < nodes; ++b)
          for (int d = 0; d < 3; ++d) f.K(3 * a + d, 3 * b + d) = 2000.0 * kdir(d) * K1(a, b);
      f.M = 0.05 * Eigen::MatrixXd::Identity(n, n);
      f.C = 0.8 * f.M + 1e-4 * f.K;
      const int plates[2][3] = {{1, 2, 3}, {6, 7, 8}};  // 0-based nodes
      f.H = Eigen::MatrixXd::Zero(12, n);
      for (int m = 0; m < 2; ++m)
        for (int d = 0; d < 3; ++d) {
          f.H(6 * m + d, 3 * plates[m][0] + d) = 1.0;
          f.H(6 * m + d, 3 * plates[m][1] + d) = -1.0;
          f.H(6 * m + 3 + d, 3 * plates[m][1] + d) = 1.0;
          f.H(6 * m + 3 + d, 3 * plates[m][2] + d) = -1.0;
        }
      return f;
    }();
    return c;
  }
  static Eigen::MatrixXd Ae(int node) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, 3);
    A.block(3 * node, 0, 3, 3).setIdentity();
    return A;
  }
  /// Ritz basis of the case loading `node`.
  static Eigen::MatrixXd basis(int node) {
    const ChainFull& f = get();
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(f.K, f.M);
    Eigen::MatrixXd V(n, r);
    V.leftCols(6) = es.eigenvectors().leftCols(6);
    V.rightCols(3) = f.K.llt().solve(Ae(node));
    // M-orthonormalize (Gram-Schmidt in the M inner product, twice for stability)
    for (int pass = 0; pass < 2; ++pass)
      for (int j = 0; j < r; ++j) {
        for (int i = 0; i < j; ++i) V.col(j) -= (V.col(i).transpose() * f.M * V.col(j)).value() * V.col(i);
        V.col(j) /= std::sqrt((V.col(j).transpose() * f.M * V.col(j)).value());
      }
    return V;
  }
};

template <int Node, int Index>
struct ChainCase : ModelFromData<ChainCase<Node, Index>, 9, 3, 0, 1> {
  using Data = proprio::ModelData<9, 3, 0, 1>;
  static constexpr double dt = 1e-3;
  static constexpr const char* name = "chain";
  static constexpr int contact_case = Index;
  static constexpr int node = Node;
  static const Data& data() {
    static const Data d = [] {
      const ChainFull& f = ChainFull::get();
      const Eigen::MatrixXd U = ChainFull::basis(Node), Ae = ChainFull::Ae(Node);
      Data m;
      m.dt = dt;
      m.Mr = U.transpose() * f.M * U;
      m.Kr = U.transpose() * f.K * U;
      m.Cr = U.transpose() * f.C * U;
      m.Brf = U.transpose() * Ae;
      m.Brp.setZero();
      const Eigen::MatrixXd Phi = f.K.llt().solve(Ae);
      m.projection_gain = (Phi.transpose() * Phi).ldlt().solve(Phi.transpose() * U);
      m.U1_out = U.middleRows(3 * (ChainFull::nodes - 1), 3);
      m.Phi_out = Phi.middleRows(3 * (ChainFull::nodes - 1), 3);
      pmi_discretize(m);
      return m;
    }();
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
    const Eigen::MatrixXd& M = ChainFull::get().M;
    const Eigen::MatrixXd Ut = T::U(), Uf = F::U();
    return (Ut.transpose() * M * Ut).ldlt().solve(Ut.transpose() * M * Uf);
  }
};

/// Full-order PMI simulator of the chain (MATH.md §2): M1 v+ + M2 v + K x = u.
struct ChainSimulator {
  Eigen::MatrixXd M1, M2;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::VectorXd x, v;
  double T;
  explicit ChainSimulator(double dt) : T(dt) {
    const ChainFull& f = ChainFull::get();
    M1 = f.M / T + f.C / 2.0 + f.K * T / 4.0;
    M2 = -f.M / T + f.C / 2.0 + f.K * T / 4.0;
    lu.compute(M1);
    x = Eigen::VectorXd::Zero(ChainFull::n);
    v = Eigen::VectorXd::Zero(ChainFull::n);
  }
  void step(const Eigen::VectorXd& u) {
    const Eigen::VectorXd vn = lu.solve(u - M2 * v - ChainFull::get().K * x);
    x += T / 2.0 * (v + vn);
    v = vn;
  }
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
