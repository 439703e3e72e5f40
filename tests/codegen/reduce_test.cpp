// Balanced model reduction (MATH.md §3, §4): exact gramians, the dense and Ritz routes, the
// reduced model's properties, a-posteriori errors, the reduction file and bad input.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "proprio/codegen/reduce.hpp"
#include "support/scratch_files.hpp"

namespace pc = proprio::codegen;

namespace {

/// A clamped 3D spring lattice nx x ny x nz (spacing h, layer z = 0 clamped): every node is tied
/// to its 26 neighbours by axial springs, so K is SPD after clamping, with the spectrum of a
/// slender solid. M = m I plus a positive consistent-like coupling, SPD and not diagonal.
struct Lattice {
  pc::StructuralModel model;
  std::vector<pc::CaseInputs> cases;
  std::vector<int> tip_nodes;  // free-node indices of the top layer
  int nx = 0, ny = 0, nz = 0;
};

Lattice make_lattice(int nx, int ny, int nz, double alpha = 2.0, double beta = 2e-4) {
  Lattice L;
  L.nx = nx;
  L.ny = ny;
  L.nz = nz;
  const double k = 50.0, m = 1e-3, c = 1e-4;
  auto free_node = [&](int i, int j, int l) { return l < 1 ? -1 : ((l - 1) * ny + j) * nx + i; };
  const int nodes = nx * ny * (nz - 1), n = 3 * nodes;
  std::vector<Eigen::Triplet<double>> kt, mt;
  for (int a = 0; a < nodes; ++a)
    for (int d = 0; d < 3; ++d) mt.emplace_back(3 * a + d, 3 * a + d, m);
  for (int l = 0; l < nz; ++l)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (int dl = -1; dl <= 1; ++dl)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              const int i2 = i + di, j2 = j + dj, l2 = l + dl;
              if (i2 < 0 || j2 < 0 || l2 < 0 || i2 >= nx || j2 >= ny || l2 >= nz) continue;
              const int a = free_node(i, j, l), b = free_node(i2, j2, l2);
              // each pair once
              const long ka = (static_cast<long>(l) * ny + j) * nx + i, kb = (static_cast<long>(l2) * ny + j2) * nx + i2;
              if (kb <= ka) continue;
              Eigen::Vector3d e(di, dj, dl);
              const double len = e.norm();
              e /= len;
              const Eigen::Matrix3d ke = (k / len) * e * e.transpose();
              for (int p = 0; p < 3; ++p)
                for (int q = 0; q < 3; ++q) {
                  if (a >= 0) kt.emplace_back(3 * a + p, 3 * a + q, ke(p, q));
                  if (b >= 0) kt.emplace_back(3 * b + p, 3 * b + q, ke(p, q));
                  if (a >= 0 && b >= 0) {
                    kt.emplace_back(3 * a + p, 3 * b + q, -ke(p, q));
                    kt.emplace_back(3 * b + p, 3 * a + q, -ke(p, q));
                  }
                }
              if (a >= 0 && b >= 0)
                for (int p = 0; p < 3; ++p) {
                  mt.emplace_back(3 * a + p, 3 * a + p, c);
                  mt.emplace_back(3 * b + p, 3 * b + p, c);
                  mt.emplace_back(3 * a + p, 3 * b + p, c);
                  mt.emplace_back(3 * b + p, 3 * a + p, c);
                }
            }
  L.model.M.resize(n, n);
  L.model.K.resize(n, n);
  L.model.M.setFromTriplets(mt.begin(), mt.end());
  L.model.K.setFromTriplets(kt.begin(), kt.end());
  L.model.alpha = alpha;
  L.model.beta = beta;
  L.model.dt = 1e-3;
  // Case "tip": a 3D force spread evenly over the top layer, plus one "chamber" pushing the
  // y = 0 face in +y with a small per-node load (so its raw scale differs from the force's).
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) L.tip_nodes.push_back(free_node(i, j, nz - 1));
  pc::CaseInputs tip;
  tip.name = "tip";
  tip.B_u = Eigen::MatrixXd::Zero(n, 4);
  tip.force_inputs = 3;
  for (int a : L.tip_nodes)
    for (int d = 0; d < 3; ++d) tip.B_u(3 * a + d, d) = 1.0 / static_cast<double>(L.tip_nodes.size());
  for (int l = 1; l < nz; ++l)
    for (int i = 0; i < nx; ++i) tip.B_u(3 * free_node(i, 0, l) + 1, 3) = 1e-4;
  L.cases.push_back(tip);
  // Case "side": a force on the middle layer's x = 0 nodes, same chamber.
  pc::CaseInputs side = tip;
  side.name = "side";
  side.B_u.leftCols(3).setZero();
  const int mid = nz / 2;
  for (int j = 0; j < ny; ++j)
    for (int d = 0; d < 3; ++d) side.B_u(3 * free_node(0, j, mid) + d, d) = 1.0 / ny;
  L.cases.push_back(side);
  return L;
}

double rel_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / b.norm(); }

bool spd(const Eigen::MatrixXd& A) {
  if ((A - A.transpose()).norm() > 1e-12 * A.norm()) return false;
  return Eigen::LLT<Eigen::MatrixXd>(A).info() == Eigen::Success;
}

}  // namespace

// Two decoupled Rayleigh-damped oscillators m_i x_i'' + (alpha m_i + beta k_i) x_i' + k_i x_i = b_i u,
// all positions observed. By hand (docs/reduction.md), with l_i = k_i / m_i, c_i = alpha + beta l_i,
// S = c_1 + c_2, d = S (c_2 l_1 + c_1 l_2) + (l_1 - l_2)^2:
//   W_c,ii = b_i^2 / (2 c_i k_i m_i)        W_c,12 = b_1 b_2 S / (d sqrt(m_1 m_2) sqrt(m_1 m_2))
//   W_o,ii = (c_i^2 + l_i) / (2 c_i l_i)     W_o,12 = 0 (the outputs are independent)
TEST(ReduceGramians, TwoModeClosedForm) {
  const double m1 = 2.0, m2 = 0.5, k1 = 8.0, k2 = 50.0, alpha = 0.3, beta = 0.01, b1 = 1.5, b2 = -0.7;
  pc::StructuralModel sys;
  sys.M.resize(2, 2);
  sys.K.resize(2, 2);
  sys.M.insert(0, 0) = m1;
  sys.M.insert(1, 1) = m2;
  sys.K.insert(0, 0) = k1;
  sys.K.insert(1, 1) = k2;
  sys.alpha = alpha;
  sys.beta = beta;
  Eigen::MatrixXd B(2, 1);
  B << b1, b2;
  const double l1 = k1 / m1, l2 = k2 / m2, c1 = alpha + beta * l1, c2 = alpha + beta * l2;
  const double S = c1 + c2, d = S * (c2 * l1 + c1 * l2) + (l1 - l2) * (l1 - l2);
  Eigen::Matrix2d Wc, Wo;
  Wc << b1 * b1 / (2 * c1 * k1 * m1), b1 * b2 * S / (d * m1 * m2), b1 * b2 * S / (d * m1 * m2),
      b2 * b2 / (2 * c2 * k2 * m2);
  Wo << (c1 * c1 + l1) / (2 * c1 * l1), 0.0, 0.0, (c2 * c2 + l2) / (2 * c2 * l2);
  // Hankel values: sqrt(eig(Wc Wo)).
  Eigen::EigenSolver<Eigen::Matrix2d> es(Wc * Wo);
  Eigen::Vector2d hv = es.eigenvalues().real().cwiseSqrt();
  std::sort(hv.data(), hv.data() + 2, std::greater<>());

  const pc::PositionGramians modal = pc::modal_position_gramians(sys, B);
  const pc::PositionGramians bs = pc::lyapunov_position_gramians(sys, B);
  EXPECT_LT(rel_diff(modal.W_c, Wc), 1e-12);
  EXPECT_LT(rel_diff(modal.W_o, Wo), 1e-12);
  EXPECT_LT(rel_diff(bs.W_c, Wc), 1e-10);
  EXPECT_LT(rel_diff(bs.W_o, Wo), 1e-10);
  ASSERT_EQ(modal.hankel_values.size(), 2);
  EXPECT_NEAR(modal.hankel_values(0), hv(0), 1e-12 * hv(0));
  EXPECT_NEAR(modal.hankel_values(1), hv(1), 1e-10 * hv(0));
}

TEST(ReduceGramians, ModalMatchesBartelsStewartOnCoupledSystem) {
  const Lattice L = make_lattice(2, 2, 5);  // n = 48, first-order 96
  const Eigen::MatrixXd& B = L.cases[0].B_u;
  const pc::PositionGramians modal = pc::modal_position_gramians(L.model, B);
  const pc::PositionGramians bs = pc::lyapunov_position_gramians(L.model, B);
  EXPECT_LT(rel_diff(modal.W_c, bs.W_c), 1e-8);
  EXPECT_LT(rel_diff(modal.W_o, bs.W_o), 1e-8);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(modal.hankel_values(i), bs.hankel_values(i), 1e-7 * bs.hankel_values(i));
  // A sensor output (the displacement of one tip node) instead of all positions.
  pc::StructuralModel sensed = L.model;
  sensed.C_o.resize(3, L.model.n());
  for (int d = 0; d < 3; ++d) sensed.C_o.insert(d, 3 * L.tip_nodes[0] + d) = 1.0;
  const pc::PositionGramians ms = pc::modal_position_gramians(sensed, B);
  const pc::PositionGramians bss = pc::lyapunov_position_gramians(sensed, B);
  EXPECT_LT(rel_diff(ms.W_o, bss.W_o), 1e-8);
  EXPECT_NEAR(ms.hankel_values(0), bss.hankel_values(0), 1e-8 * bss.hankel_values(0));
}

TEST(ReduceGramians, LyapunovSolverResidual) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(30, 30);
  A -= (A.eigenvalues().real().maxCoeff() + 1.0) * Eigen::MatrixXd::Identity(30, 30);  // Hurwitz
  const Eigen::MatrixXd B = Eigen::MatrixXd::Random(30, 2);
  const Eigen::MatrixXd Q = B * B.transpose();
  const Eigen::MatrixXd X = pc::solve_lyapunov(A, Q);
  EXPECT_LT((A * X + X * A.transpose() + Q).norm(), 1e-10 * Q.norm() * (1 + X.norm()));
  EXPECT_THROW(pc::solve_lyapunov(-A, Q), pc::ReductionError);
}

TEST(ReduceRoutes, RitzMatchesDense) {
  const Lattice L = make_lattice(3, 3, 26);  // n = 675
  pc::ReductionOptions opt;
  opt.energy = 0.999;
  opt.max_order = 6;
  opt.route = pc::ReductionRoute::dense;
  const auto dense = pc::reduce_cases(L.model, L.cases, opt);
  opt.route = pc::ReductionRoute::ritz;
  const auto ritz = pc::reduce_cases(L.model, L.cases, opt);
  pc::ErrorOptions eo;
  eo.duration_s = 3.0;  // several periods of the lattice's first mode (the default stops at 1 s)
  const auto ed = pc::reduction_errors(L.model, L.cases, dense, eo);
  const auto er = pc::reduction_errors(L.model, L.cases, ritz, eo);
  for (std::size_t c = 0; c < L.cases.size(); ++c) {
    SCOPED_TRACE(L.cases[c].name);
    EXPECT_EQ(dense[c].route, pc::ReductionRoute::dense);
    EXPECT_EQ(ritz[c].route, pc::ReductionRoute::ritz);
    // The dense route has every numerically nonzero Hankel value (the rank of the gramians).
    EXPECT_GE(dense[c].hankel_values.size(), ritz[c].hankel_values.size() / 2);
    EXPECT_EQ(dense[c].basis_size, L.model.n());
    EXPECT_LT(ritz[c].basis_size, L.model.n());  // a subspace, not the whole space
    // The leading values above the convergence test's floor (ritz_floor sigma_1).
    int lead = 0;
    while (lead < dense[c].r + 4 && dense[c].hankel_values(lead) >= opt.ritz_floor * dense[c].hankel_values(0)) ++lead;
    EXPECT_GE(lead, 2);
    for (int i = 0; i < lead; ++i)
      EXPECT_NEAR(ritz[c].hankel_values(i), dense[c].hankel_values(i), 1e-6 * dense[c].hankel_values(i)) << i;
    EXPECT_EQ(ritz[c].r, dense[c].r);
    EXPECT_GE(dense[c].r, 4);
    EXPECT_LT(ritz[c].ritz_change, opt.ritz_tolerance);
    EXPECT_LT(ritz[c].ritz_abs_change, opt.ritz_abs_tolerance);
    EXPECT_NEAR(er[c].freq_error_max, ed[c].freq_error_max, 0.1 * ed[c].freq_error_max);
    EXPECT_NEAR(er[c].time_error_rel_rms, ed[c].time_error_rel_rms, 0.1 * ed[c].time_error_rel_rms);
    EXPECT_GT(ed[c].freq_error_max, 0.0);
    EXPECT_LT(ed[c].freq_error_max, 0.5);
    EXPECT_LT(ed[c].time_error_rel_rms, 0.5);
  }
}

// The Ritz route computes the robot's modes once for all cases, growing k by doubling with only
// the new modes computed, and stops each case when its retained Hankel values converge.
TEST(ReduceRoutes, RitzSharesModesAcrossCasesAndStopsOnConvergence) {
  const Lattice L = make_lattice(3, 3, 26);  // n = 675
  pc::ReductionOptions opt;
  opt.max_order = 6;
  opt.route = pc::ReductionRoute::ritz;
  pc::ReductionWorkspace ws(L.model);
  const auto models = pc::reduce_cases(L.model, L.cases, opt, ws);
  int kmax = 0;
  for (const auto& m : models) {
    SCOPED_TRACE(m.name);
    // k runs 24, 48, 96, ...: at least one doubling (a convergence test needs two k).
    EXPECT_GE(m.modes_used, 48);
    EXPECT_EQ(m.modes_used % 24, 0);
    EXPECT_LT(m.ritz_change, opt.ritz_tolerance);
    EXPECT_LT(m.ritz_abs_change, opt.ritz_abs_tolerance);
    kmax = std::max(kmax, m.modes_used);
  }
  // One set of modes for both cases, as many as the case that needed most.
  EXPECT_GE(ws.modes_computed(), kmax);
  EXPECT_LT(ws.modes_computed(), 2 * kmax);
  std::vector<std::string> phases;
  for (const auto& p : ws.phases()) {
    phases.push_back(p.phase);
    EXPECT_GE(p.wall_s, 0.0);
  }
  for (const char* name : {"factor K", "static corrections", "modes (Lanczos)", "balancing"})
    EXPECT_NE(std::find(phases.begin(), phases.end(), name), phases.end()) << name;
  // A tolerance the subspace cannot meet within ritz_max_modes is a clear error.
  opt.ritz_tolerance = 1e-300;
  opt.ritz_max_modes = 60;
  try {
    pc::reduce_cases(L.model, L.cases, opt);
    ADD_FAILURE() << "no error";
  } catch (const pc::ReductionError& e) {
    EXPECT_NE(std::string(e.what()).find("ritz_max_modes"), std::string::npos) << e.what();
  }
}

// With the reduction's workspace, the full model's frequency response is solved with the modes
// and K's factor (modal part + series on the rest); it must agree with one complex sparse LU per
// sample, on both routes.
TEST(ReductionErrors, ModalSolvesMatchDirectLU) {
  const Lattice L = make_lattice(3, 3, 14);  // n = 351
  for (auto route : {pc::ReductionRoute::ritz, pc::ReductionRoute::dense}) {
    SCOPED_TRACE(pc::route_name(route));
    pc::ReductionOptions opt;
    opt.max_order = 6;
    opt.route = route;
    pc::ReductionWorkspace ws(L.model);
    const auto models = pc::reduce_cases(L.model, L.cases, opt, ws);
    pc::ErrorOptions eo;
    eo.time = false;
    const auto modal = pc::reduction_errors(L.model, L.cases, models, eo, ws);
    const auto direct = pc::reduction_errors(L.model, L.cases, models, eo);
    eo.direct_frequency_solves = true;
    const auto forced = pc::reduction_errors(L.model, L.cases, models, eo, ws);
    for (std::size_t c = 0; c < models.size(); ++c) {
      EXPECT_EQ(modal[c].direct_samples, 0);
      EXPECT_EQ(modal[c].modal_samples, static_cast<int>(modal[c].sample_hz.size()));
      EXPECT_LT(modal[c].modal_backward_error, 1e-12);
      EXPECT_EQ(direct[c].modal_samples, 0);
      EXPECT_EQ(forced[c].modal_samples, 0);
      EXPECT_GT(direct[c].freq_error_max, 1e-6);
      EXPECT_NEAR(modal[c].freq_error_max, direct[c].freq_error_max, 1e-8 * direct[c].freq_error_max);
      EXPECT_NEAR(forced[c].freq_error_max, direct[c].freq_error_max, 1e-12 * direct[c].freq_error_max);
      EXPECT_DOUBLE_EQ(modal[c].freq_error_at_hz, direct[c].freq_error_at_hz);
    }
  }
}

TEST(ReducedModel, PropertiesAndPassivity) {
  const Lattice L = make_lattice(3, 3, 10);
  pc::ReductionOptions opt;
  opt.max_order = 10;
  const auto models = pc::reduce_cases(L.model, L.cases, opt);
  for (const auto& m : models) {
    SCOPED_TRACE(m.name);
    ASSERT_GE(m.r, 4);
    EXPECT_EQ(m.U1.rows(), L.model.n());
    EXPECT_EQ(m.U1.cols(), m.r);
    EXPECT_EQ(m.U2.cols(), opt.extra_columns);
    EXPECT_TRUE(spd(m.Mr));
    EXPECT_TRUE(spd(m.Kr));
    EXPECT_LT((m.Cr - (L.model.alpha * m.Mr + L.model.beta * m.Kr)).norm(), 1e-14 * m.Cr.norm());
    const Eigen::MatrixXd& B = (m.name == "tip" ? L.cases[0] : L.cases[1]).B_u;
    EXPECT_LT((m.Br_f - m.U1.transpose() * B.leftCols(3)).norm(), 1e-12 * m.Br_f.norm());
    EXPECT_LT((m.Br_p - m.U1.transpose() * B.rightCols(1)).norm(), 1e-12 * m.Br_p.norm());
    if (m.r < opt.max_order) EXPECT_GE(m.energy_retained, opt.energy);
    else EXPECT_GE(m.energy_order, opt.max_order);  // capped
    EXPECT_GE(m.hankel_values(m.r - 1), m.sigma2(0));  // U2 holds the next, smaller values
    // The reduced model's own Hankel values: close to the full model's leading ones, not equal.
    ASSERT_EQ(m.reduced_hankel_values.size(), m.r);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(m.reduced_hankel_values(i), m.hankel_values(i), 0.2 * m.hankel_values(i));
    EXPECT_GT((m.reduced_hankel_values - m.hankel_values.head(m.r)).norm(), 1e-10 * m.hankel_values(0));
    // Reduced PMI model (MATH.md §4) is passive; breaking the damping's sign makes it not.
    const pc::ReducedDiscreteModel d = pc::discretize(m);
    EXPECT_TRUE(pc::is_passive(m, d));
    EXPECT_LE(pc::energy_gain(m, d), 1.0 + 1e-10);
    pc::ReducedModel bad = m;
    bad.Cr = -0.5 * m.Cr;
    EXPECT_FALSE(pc::is_passive(bad, pc::discretize(bad)));
    // One step of A1/Af/Ap equals the PMI step R1 v1 + R2 v0 + Kr x0 = Br u directly.
    const double T = m.dt;
    const Eigen::MatrixXd R1 = m.Mr / T + m.Cr / 2 + m.Kr * T / 4, R2 = -m.Mr / T + m.Cr / 2 + m.Kr * T / 4;
    const Eigen::VectorXd v0 = Eigen::VectorXd::LinSpaced(m.r, -1, 1), x0 = Eigen::VectorXd::LinSpaced(m.r, 2, 0);
    const Eigen::VectorXd f = Eigen::Vector3d(0.3, -0.2, 0.1), p = Eigen::VectorXd::Constant(1, 5e3);
    const Eigen::VectorXd v1 = R1.llt().solve(m.Br_f * f + m.Br_p * p - R2 * v0 - m.Kr * x0);
    const Eigen::VectorXd x1 = x0 + T / 2 * (v0 + v1);
    Eigen::VectorXd Z0(2 * m.r);
    Z0 << v0, x0;
    const Eigen::VectorXd Z1 = d.A1 * Z0 + d.Af * f + d.Ap * p;
    EXPECT_LT((Z1.head(m.r) - v1).norm(), 1e-10 * v1.norm());
    EXPECT_LT((Z1.tail(m.r) - x1).norm(), 1e-10 * x1.norm());
  }
}

TEST(ReductionErrors, ExactWhenNothingIsTruncated) {
  const Lattice L = make_lattice(2, 2, 4);  // n = 36: keep all of U
  pc::ReductionOptions opt;
  opt.energy = 1.0;
  opt.max_order = L.model.n();
  opt.extra_columns = 0;
  const auto models = pc::reduce_cases(L.model, L.cases, opt);
  // Every numerically nonzero Hankel value kept: the whole reachable and observable part.
  ASSERT_EQ(models[0].r, models[0].hankel_values.size());
  const auto e = pc::reduction_errors(L.model, L.cases, models, {});
  for (const auto& x : e) {
    EXPECT_LT(x.freq_error_max, 1e-8);
    EXPECT_LT(x.time_error_rel_rms, 1e-8);
    EXPECT_GT(x.time_steps, 0);
    EXPECT_GT(x.sample_hz.size(), 20u);
  }
}

TEST(ReductionErrors, FallAsOrderGrows) {
  const Lattice L = make_lattice(3, 3, 12);
  pc::ReductionOptions opt;
  opt.energy = 1.0;
  double last_f = 1e300, last_t = 1e300;
  for (int r : {4, 8, 16}) {
    opt.max_order = r;
    const auto m = pc::reduce_cases(L.model, {L.cases[0]}, opt);
    ASSERT_EQ(m[0].r, r);
    const auto e = pc::reduction_errors(L.model, {L.cases[0]}, m, {});
    EXPECT_LT(e[0].freq_error_max, last_f) << "r = " << r;
    EXPECT_LT(e[0].time_error_rel_rms, last_t) << "r = " << r;
    last_f = e[0].freq_error_max;
    last_t = e[0].time_error_rel_rms;
  }
  EXPECT_LT(last_f, 0.05);
}

TEST(ReduceBadInput, ClearErrors) {
  const Lattice L = make_lattice(2, 2, 5);
  auto expect_error = [&](const pc::ReductionOptions& o, const std::string& needle) {
    try {
      pc::reduce_cases(L.model, L.cases, o);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const pc::ReductionError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  pc::ReductionOptions o;
  for (double bad : {0.0, -0.5, 1.5, std::nan("")}) {
    o.energy = bad;
    expect_error(o, "energy");
  }
  o = {};
  o.max_order = 0;
  expect_error(o, "max_order");
  o.max_order = 3;  // 3 force components + 1 pressure need 4
  expect_error(o, "max_order 3 is smaller than 4");
  EXPECT_THROW(pc::parse_route("adi"), pc::ReductionError);
  EXPECT_THROW(pc::parse_route("fast"), pc::ReductionError);
  EXPECT_EQ(pc::parse_route("ritz"), pc::ReductionRoute::ritz);
  pc::StructuralModel undamped = L.model;
  undamped.alpha = undamped.beta = 0.0;
  EXPECT_THROW(pc::reduce_cases(undamped, L.cases, {}), pc::ReductionError);
  pc::CaseInputs wrong = L.cases[0];
  wrong.B_u.conservativeResize(10, Eigen::NoChange);
  EXPECT_THROW(pc::reduce_cases(L.model, {wrong}, {}), pc::ReductionError);
}

namespace {
/// A FemModel around the lattice, for the robot layer (no mesh needed by the reduction).
pc::FemModel lattice_fem(const Lattice& L) {
  pc::FemModel f;
  f.M = L.model.M;
  f.K = L.model.K;
  f.material.rayleigh_mass = L.model.alpha;
  f.material.rayleigh_stiffness = L.model.beta;
  f.dt = L.model.dt;
  for (int i = 0; i < L.model.n(); ++i) {
    f.global_of_free.push_back(i + 3 * L.nx * L.ny);
  }
  for (const auto& c : L.cases) {
    pc::ContactGroup g;
    g.name = c.name;
    g.A_e = c.B_u.leftCols(3).sparseView();
    f.contacts.push_back(g);
  }
  f.chambers.push_back({"chamber_0", {}});
  f.B_p = L.cases[0].B_u.rightCols(1).sparseView();
  return f;
}
}  // namespace

TEST(ReduceRobot, ReportFileRoundTripAndUnknownCase) {
  const Lattice L = make_lattice(2, 3, 8);
  const pc::FemModel fem = lattice_fem(L);
  pc::RobotReductionOptions o;
  o.robot = "lattice";
  o.reduction.max_order = 8;
  o.errors.duration_s = 0.2;
  o.errors.freq_samples = 8;
  std::vector<std::string> stages;
  const pc::ReductionResult res =
      pc::reduce_robot(fem, o, [&](std::string_view s, double) { stages.emplace_back(s); });
  ASSERT_EQ(res.cases.size(), 2u);
  EXPECT_FALSE(stages.empty());
  for (const auto& c : res.cases) {
    EXPECT_EQ(c.n, L.model.n());
    EXPECT_GT(c.r, 0);
    EXPECT_EQ(c.route, "dense");
    EXPECT_GT(c.peak_memory_bytes, 1 << 20);
    EXPECT_GT(c.time_s, 0.0);
    EXPECT_GE(c.freq_error_max, 0.0);
    EXPECT_GE(c.time_error_rel_rms, 0.0);
  }
  const std::string js = pc::reduction_report_json(res);
  for (const char* key : {"\"robot\"", "\"case\"", "\"n\"", "\"r\"", "\"route\"", "\"hankel_values\"",
                          "\"energy_retained\"", "\"time_s\"", "\"peak_memory_bytes\"", "\"freq_error_max\"",
                          "\"time_error_rel_rms\""})
    EXPECT_NE(js.find(key), std::string::npos) << key;

  const proprio::test::ScratchFolder dir("proprio_reduce_test");
  const auto file = dir / "lattice.reduction.json";
  const pc::ReductionFile written = pc::make_reduction_file(res, fem);
  pc::write_reduction_file(file, written);
  const pc::ReductionFile read = pc::read_reduction_file(file);
  ASSERT_EQ(read.models.size(), 2u);
  EXPECT_EQ(read.robot, "lattice");
  EXPECT_EQ(read.global_of_free, fem.global_of_free);
  for (std::size_t c = 0; c < 2; ++c) {
    const auto &a = written.models[c], &b = read.models[c];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ((a.U1 - b.U1).cwiseAbs().maxCoeff(), 0.0);  // round-trip doubles: bit-identical
    EXPECT_EQ((a.Kr - b.Kr).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((a.hankel_values - b.hankel_values).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((written.discrete[c].A1 - read.discrete[c].A1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(a.Br_p.cols(), 1);
    EXPECT_EQ(read.errors[c].freq_error_max, written.errors[c].freq_error_max);
  }
  // A damaged file names the key.
  {
    std::ifstream in(file);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto pos = text.find("\"Kr\"");
    ASSERT_NE(pos, std::string::npos);
    text.replace(pos, 4, "\"Kx\"");
    std::ofstream(dir / "broken.json") << text;
  }
  try {
    pc::read_reduction_file(dir / "broken.json");
    ADD_FAILURE() << "no error";
  } catch (const pc::ReductionError& e) {
    EXPECT_NE(std::string(e.what()).find("'Kr'"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);

  o.cases = {"nope"};
  try {
    pc::reduce_robot(fem, o);
    ADD_FAILURE() << "no error";
  } catch (const pc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos) << e.what();
  }
}
