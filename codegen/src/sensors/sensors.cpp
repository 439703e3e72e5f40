#include "proprio/codegen/sensors.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <limits>
#include <sstream>

#include "linalg/dense_algebra.hpp"
#include "proprio/codegen/distinguishability.hpp"
#include "geometry_detail.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::codegen {
namespace {

std::vector<int> boundary_nodes(const FemModel& model) {
  std::set<int> nodes;
  const auto& b = model.mesh.boundary;
  for (Eigen::Index f = 0; f < b.cols(); ++f)
    for (Eigen::Index r = 0; r < b.rows(); ++r) nodes.insert(b(r, f));
  std::vector<int> out;
  for (int n : nodes)
    if (model.free_of_global[3 * n] >= 0) out.push_back(n);
  return out;
}

// Numerical rank: singular values above `rel` times the largest (and above a tiny absolute floor).
int numerical_rank(const Eigen::VectorXd& sv, double rel) {
  if (sv.size() == 0) return 0;
  const double cut = std::max(rel * sv(0), 1e-300);
  return static_cast<int>((sv.array() > cut).count());
}

// The criterion of MATH.md §7: smallest eigenvalue of the (symmetric PSD) gramian; ties (e.g.
// all zero while too few IMUs are chosen) are broken by log det(W + eps I), which rewards
// information in the remaining directions.
struct Score {
  double sigma_min = 0.0;
  double logdet = 0.0;
};

Score score(const Eigen::MatrixXd& W) {
  const Eigen::VectorXd ev = dense_algebra::symmetric_eigen(W, false).values.cwiseMax(0.0);
  const double eps = 1e-12 * std::max(W.trace(), 1e-300);
  return {ev(0), (ev.array() + eps).log().sum()};
}

bool better(const Score& a, const Score& b, double scale) {
  const double tie = 1e-9 * scale;
  if (std::abs(a.sigma_min - b.sigma_min) > tie) return a.sigma_min > b.sigma_min;
  return a.logdet > b.logdet + 1e-12;
}

/// The longest edge of the mesh's boundary triangles (their corner nodes).
double longest_surface_edge(const Mesh& mesh) {
  double longest = 0.0;
  const auto& b = mesh.boundary;
  for (Eigen::Index f = 0; f < b.cols(); ++f)
    for (int k = 0; k < 3; ++k)
      longest = std::max(longest, (mesh.nodes.col(b(k, f)) - mesh.nodes.col(b((k + 1) % 3, f))).norm());
  return longest;
}

/// Throws ModelError naming the IMU unless `nearest` (its nearest unclamped surface node) lies
/// within one surface element of `site`: a site farther off is a typo, not a bonding place.
void check_site_near_surface(const FemModel& model, const std::string& name, const Eigen::Vector3d& site,
                             int nearest) {
  const double distance = (model.mesh.nodes.col(nearest) - site).norm();
  const double allowed = longest_surface_edge(model.mesh);
  if (!(distance <= allowed)) {
    std::ostringstream os;
    os << "IMU '" << name << "' at (" << site.x() << ", " << site.y() << ", " << site.z() << ") is " << distance
       << " m from the body's nearest unclamped surface node; a site must lie within " << allowed
       << " m of one (the mesh's longest surface edge; docs/robot-file.md, \"Limits\")";
    throw SiteError(os.str());
  }
}

// A candidate set's score: the observability criterion, and for identification first the
// number of cases meeting the rank condition and the worst pair's separation (MATH.md §11).
struct SetScore {
  int rank_ok = 0;
  double worst = 0.0;
  Score obs;
};

bool better_set(const SetScore& a, const SetScore& b, double scale, bool identification) {
  if (identification) {
    if (a.rank_ok != b.rank_ok) return a.rank_ok > b.rank_ok;
    if (std::abs(a.worst - b.worst) > 1e-9 * std::max({1.0, a.worst, b.worst})) return a.worst > b.worst;
  }
  return better(a.obs, b.obs, scale);
}

}  // namespace

Eigen::VectorXd plate_noise_variances(const std::vector<ImuPlate>& plates, double sigma) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(6 * plates.size()));
  for (std::size_t i = 0; i < plates.size(); ++i)
    v.segment<6>(static_cast<Eigen::Index>(6 * i)).setConstant(std::pow(sigma * plates[i].size(), 2));
  return v;
}

ImuPlate make_plate(const FemModel& model, const std::string& name, const Eigen::Vector3d& site) {
  std::vector<int> candidates = boundary_nodes(model);
  const auto& X = model.mesh.nodes;
  std::sort(candidates.begin(), candidates.end(), [&](int a, int b) {
    const double da = (X.col(a) - site).squaredNorm(), db = (X.col(b) - site).squaredNorm();
    return da != db ? da < db : a < b;
  });
  if (candidates.size() < 3)
    throw ModelError("IMU '" + name + "': fewer than three unclamped surface nodes for its plate");
  check_site_near_surface(model, name, site, candidates[0]);
  const int a = candidates[0];
  int b = -1, c = -1;
  for (std::size_t t = 1; t < candidates.size() && b < 0; ++t)
    if ((X.col(candidates[t]) - X.col(a)).norm() > 0) b = candidates[t];
  // Non-collinear: the third node makes an angle of at least ~10 degrees with the first edge.
  for (std::size_t t = 1; t < candidates.size() && c < 0 && b >= 0; ++t) {
    const int n = candidates[t];
    if (n == b) continue;
    const Eigen::Vector3d e1 = X.col(b) - X.col(a), e2 = X.col(n) - X.col(a);
    if (e1.cross(e2).norm() > 0.17 * e1.norm() * e2.norm()) c = n;
  }
  if (b < 0 || c < 0) throw ModelError("IMU '" + name + "': no three non-collinear surface nodes near its site");
  std::array<int, 3> nodes{a, b, c};
  std::sort(nodes.begin(), nodes.end());
  ImuPlate plate;
  plate.name = name;
  plate.site = site;
  plate.nodes = nodes;
  plate.p_ij = X.col(nodes[0]) - X.col(nodes[1]);
  plate.p_jk = X.col(nodes[1]) - X.col(nodes[2]);
  return plate;
}

SparseMatrix measurement_matrix(const FemModel& model, const std::vector<ImuPlate>& plates) {
  std::vector<Eigen::Triplet<double>> t;
  for (std::size_t m = 0; m < plates.size(); ++m) {
    const auto& nd = plates[m].nodes;
    const int pairs[2][2] = {{nd[0], nd[1]}, {nd[1], nd[2]}};  // eq. 4.3: [u_i - u_j; u_j - u_k]
    for (int block = 0; block < 2; ++block)
      for (int c = 0; c < 3; ++c) {
        const int row = static_cast<int>(6 * m) + 3 * block + c;
        const int plus = model.free_of_global[3 * pairs[block][0] + c];
        const int minus = model.free_of_global[3 * pairs[block][1] + c];
        if (plus >= 0) t.emplace_back(row, plus, 1.0);
        if (minus >= 0) t.emplace_back(row, minus, -1.0);
      }
  }
  SparseMatrix H(static_cast<Eigen::Index>(6 * plates.size()), model.n());
  H.setFromTriplets(t.begin(), t.end());
  return H;
}

Eigen::Matrix<double, 6, 6> rigid_projector(const ImuPlate& plate) {
  // The IMU's orientation is the rotation that best fits the plate's three nodes about their
  // centroid (Kabsch, imu_synthesis.cpp); linearized, theta = argmin sum_t |theta x c_t - e_t|^2
  // with c_t the rest nodes and e_t their displacements, both relative to the centroid. Written
  // on D = [u_i - u_j; u_j - u_k]: e = E D, the normal equations give theta = G^-1 B^T E D with
  // B = [-[c_t]_x] (9 x 3), G = B^T B, and the rows the IMU reports are A theta, A = [-[p_ij]_x;
  // -[p_jk]_x] (6 x 3, theta x p = -[p]_x theta). P = A G^-1 B^T E is a projector (E A = B:
  // rigid rotations are kept exactly), oblique in D's Euclidean metric: a plate's strain moves
  // the fitted rotation the way it moves Kabsch's, which is what makes H v agree with the gyro
  // (docs/demo.md, IMU consistency).
  using detail::cross_matrix;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 9, 6> E;  // node displacements about the centroid from D
  E << 2 * I, I, -I, I, -I, -2 * I;
  E /= 3.0;
  Eigen::Matrix<double, 6, 1> p;
  p << plate.p_ij, plate.p_jk;
  const Eigen::Matrix<double, 9, 1> c = E * p;  // rest nodes about the centroid
  Eigen::Matrix<double, 9, 3> B;
  Eigen::Matrix<double, 6, 3> A;
  for (int t = 0; t < 3; ++t) B.middleRows<3>(3 * t) = -cross_matrix(c.segment<3>(3 * t));
  A.topRows<3>() = -cross_matrix(plate.p_ij);
  A.bottomRows<3>() = -cross_matrix(plate.p_jk);
  // The plate's nodes are non-collinear (make_plate), so G is positive definite.
  const Eigen::Matrix3d G = B.transpose() * B;
  return A * G.ldlt().solve(B.transpose() * E);
}

SparseMatrix imu_measurement_matrix(const FemModel& model, const std::vector<ImuPlate>& plates) {
  const SparseMatrix H = measurement_matrix(model, plates);
  std::vector<Eigen::Triplet<double>> t;
  for (std::size_t m = 0; m < plates.size(); ++m) {
    const Eigen::Matrix<double, 6, 6> P = rigid_projector(plates[m]);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        if (P(i, j) != 0.0) t.emplace_back(static_cast<int>(6 * m) + i, static_cast<int>(6 * m) + j, P(i, j));
  }
  SparseMatrix Pi(H.rows(), H.rows());
  Pi.setFromTriplets(t.begin(), t.end());
  return Pi * H;
}

RotationVisibility rotation_visibility(const Eigen::Vector3d& gravity_direction) {
  if (!(gravity_direction.norm() > 0)) throw Error("gravity direction must be a non-zero vector");
  const Eigen::Vector3d g = gravity_direction.normalized();
  // A deterministic orthonormal pair spanning the plane orthogonal to gravity.
  Eigen::Index k;
  g.cwiseAbs().minCoeff(&k);
  const Eigen::Vector3d e1 = g.cross(Eigen::Vector3d::Unit(k)).normalized();
  const Eigen::Vector3d e2 = g.cross(e1).normalized();
  return {{e1, e2}, g};
}

std::string ObservabilityReport::describe() const {
  std::ostringstream s;
  s << "H U_1 has rank " << hu1_rank << " of r = " << r;
  if (hu1_rank < r) s << " (not observable: add IMUs or move them; MATH.md §7 needs full column rank)";
  s << "; augmented observability rank " << augmented_rank << " of " << augmented_dim << "; "
    << observable_force_basis.cols() << " of " << observable_force_basis.cols() + unobservable_force_directions.cols()
    << " force directions observable";
  if (unobservable_force_directions.cols() > 0) {
    s << ", not observable (null space of Af, no effect on the reduced motion):";
    for (Eigen::Index j = 0; j < unobservable_force_directions.cols(); ++j) {
      s << " [";
      for (Eigen::Index i = 0; i < unobservable_force_directions.rows(); ++i)
        s << (i ? ", " : "") << unobservable_force_directions(i, j);
      s << "]";
    }
  }
  return s.str();
}

ObservabilityReport analyze_observability(const Eigen::MatrixXd& hu1, const Eigen::MatrixXd& A1,
                                          const Eigen::MatrixXd& Af, bool with_rates, double relative_tolerance) {
  const Eigen::Index r = hu1.cols(), q = Af.cols();
  if (A1.rows() != 2 * r || A1.cols() != 2 * r || Af.rows() != 2 * r)
    throw Error("observability: A1 must be 2r x 2r and Af 2r x q for H U_1 with r = " + std::to_string(r) + " columns");
  ObservabilityReport rep;
  rep.r = static_cast<int>(r);
  rep.q = static_cast<int>(q);
  rep.hu1_singular_values = dense_algebra::jacobi_svd(hu1).values;
  rep.hu1_rank = numerical_rank(rep.hu1_singular_values, relative_tolerance);

  // Augmented pair (MATH.md §4): F = [[A1, Af], [0, I]], Hx = [[HU1, 0, 0], [0, HU1, 0]].
  const Eigen::Index dim = 2 * r + q;
  rep.augmented_dim = static_cast<int>(dim);
  Eigen::MatrixXd F = Eigen::MatrixXd::Identity(dim, dim);
  F.topLeftCorner(2 * r, 2 * r) = A1;
  F.topRightCorner(2 * r, q) = Af;
  const Eigen::Index rows = with_rates ? 2 * hu1.rows() : hu1.rows();
  Eigen::MatrixXd Hx = Eigen::MatrixXd::Zero(rows, dim);
  if (with_rates) {
    Hx.block(0, 0, hu1.rows(), r) = hu1;
    Hx.block(hu1.rows(), r, hu1.rows(), r) = hu1;
  } else {
    Hx.block(0, r, hu1.rows(), r) = hu1;
  }
  Eigen::MatrixXd O(rows * dim, dim);
  Eigen::MatrixXd HF = Hx;
  for (Eigen::Index k = 0; k < dim; ++k) {
    O.middleRows(k * rows, rows) = HF;
    HF = HF * F;
  }
  rep.augmented_rank = numerical_rank(dense_algebra::jacobi_svd(O).values, relative_tolerance);

  // Force directions in the null space of Af never reach the reduced state (MATH.md §7).
  const dense_algebra::Svd svd = dense_algebra::jacobi_svd(Af, Eigen::ComputeFullV);
  const int fr = numerical_rank(svd.values, relative_tolerance);
  rep.observable_force_basis = svd.V.leftCols(fr);
  rep.unobservable_force_directions = svd.V.rightCols(q - fr);
  // Deterministic signs: largest-magnitude entry positive.
  for (Eigen::MatrixXd* B : {&rep.observable_force_basis, &rep.unobservable_force_directions})
    for (Eigen::Index j = 0; j < B->cols(); ++j) {
      Eigen::Index i;
      B->col(j).cwiseAbs().maxCoeff(&i);
      if ((*B)(i, j) < 0) B->col(j) *= -1.0;
    }
  return rep;
}

Eigen::MatrixXd observability_gramian(const Eigen::MatrixXd& A1, const Eigen::MatrixXd& hu1, bool with_rates) {
  const Eigen::Index r = hu1.cols();
  if (A1.rows() != 2 * r || A1.cols() != 2 * r) throw Error("observability gramian: A1 must be 2r x 2r");
  const double rho = dense_algebra::spectral_radius(A1);
  if (!(rho < 1.0))
    throw Error("observability gramian: A1 is not Schur stable (spectral radius " + std::to_string(rho) +
                "); the model needs damping");
  // Cz^T Cz for Cz = [[HU1, 0], [0, HU1]] (or [0, HU1] without rates).
  const Eigen::MatrixXd G = hu1.transpose() * hu1;
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(2 * r, 2 * r);
  if (with_rates) W.topLeftCorner(r, r) = G;
  W.bottomRightCorner(r, r) = G;
  // Smith doubling: W <- W + A^T W A, A <- A^2 sums 2^k terms per iteration.
  Eigen::MatrixXd A = A1;
  for (int it = 0; it < 200; ++it) {
    const Eigen::MatrixXd inc = A.transpose() * W * A;
    W += inc;
    A = A * A;
    if (inc.norm() <= 1e-15 * W.norm()) break;
  }
  return 0.5 * (W + W.transpose());
}

std::vector<Eigen::Vector3d> surface_candidates(const FemModel& model, int max_candidates) {
  const std::vector<int> nodes = boundary_nodes(model);
  if (nodes.empty()) throw ModelError("placement: the model has no unclamped surface node");
  const auto& X = model.mesh.nodes;
  const std::size_t k = std::min<std::size_t>(nodes.size(), static_cast<std::size_t>(std::max(max_candidates, 1)));
  // Farthest-point sampling from the first node: spread-out, deterministic.
  std::vector<double> dist(nodes.size(), std::numeric_limits<double>::infinity());
  std::vector<Eigen::Vector3d> out;
  std::size_t next = 0;
  for (std::size_t s = 0; s < k; ++s) {
    out.push_back(X.col(nodes[next]));
    for (std::size_t t = 0; t < nodes.size(); ++t) dist[t] = std::min(dist[t], (X.col(nodes[t]) - out.back()).norm());
    next = static_cast<std::size_t>(std::max_element(dist.begin(), dist.end()) - dist.begin());
  }
  return out;
}

double placement_sigma_min(const FemModel& model, const PlacementCase& c, const std::vector<ImuPlate>& plates,
                           bool with_rates) {
  const Eigen::MatrixXd hu1 = imu_measurement_matrix(model, plates) * c.U1;
  return score(observability_gramian(c.A1, hu1, with_rates)).sigma_min;
}

Placement place_imus(const FemModel& model, const std::vector<PlacementCase>& cases, int count,
                     const std::vector<Eigen::Vector3d>& candidates, bool with_rates, PlacementObjective objective,
                     double orientation_std_rad) {
  if (count < 1) throw Error("placement: the number of IMUs must be at least 1, got " + std::to_string(count));
  if (cases.empty()) throw Error("placement: no contact case given");
  for (const auto& c : cases)
    if (c.U1.rows() != model.n() || c.A1.rows() != 2 * c.U1.cols())
      throw Error("placement: each case needs U_1 with n = " + std::to_string(model.n()) +
                  " rows and A1 of size 2r x 2r");
  const bool identification = objective == PlacementObjective::identification;
  if (identification) {
    if (!(orientation_std_rad > 0.0) || !std::isfinite(orientation_std_rad))
      throw Error("placement for identification: the orientation noise must be positive and finite");
    for (const auto& c : cases)
      if (c.static_response.rows() != model.n() || c.static_response.cols() == 0)
        throw Error("placement for identification: each case needs its static response K^-1 A_e f0 (n x q)");
  }
  // One plate per candidate and one gramian per (candidate, case); the gramian of a set of IMUs
  // is the sum of theirs because Cz^T Cz is a sum over IMUs. For identification also each
  // candidate's rows of H U_1 and of the whitened static response: a set's are the stacked rows.
  std::vector<ImuPlate> plates;
  std::vector<std::vector<Eigen::MatrixXd>> grams;     // [candidate][case]
  std::vector<std::vector<Eigen::MatrixXd>> hu1;       // [candidate][case], 6 x r
  std::vector<std::vector<Eigen::MatrixXd>> whitened;  // [candidate][case], 6 x q
  std::set<std::array<int, 3>> seen;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    ImuPlate plate;
    try {
      plate = make_plate(model, "candidate " + std::to_string(c + 1), candidates[c]);  // 1-based: the file's order
    } catch (const SiteError&) {
      throw;  // a candidate off the body is the user's typo: say so rather than drop it
    } catch (const ModelError&) {
      continue;
    }
    if (!seen.insert(plate.nodes).second) continue;  // same plate as an earlier candidate
    const SparseMatrix H = imu_measurement_matrix(model, {plate});
    std::vector<Eigen::MatrixXd> per_case, h_case, w_case;
    for (const auto& k : cases) {
      const Eigen::MatrixXd hu = H * k.U1;
      per_case.push_back(observability_gramian(k.A1, hu, with_rates));
      if (!identification) continue;
      h_case.push_back(hu);
      w_case.push_back(H * k.static_response / (orientation_std_rad * plate.size()));
    }
    grams.push_back(std::move(per_case));
    hu1.push_back(std::move(h_case));
    whitened.push_back(std::move(w_case));
    plates.push_back(std::move(plate));
  }
  const int N = static_cast<int>(plates.size());
  if (N < count)
    throw Error("placement: only " + std::to_string(N) + " distinct candidate plates for " + std::to_string(count) + " IMUs");
  // Per-case normalisation (several cases only): the trace of the gramian with every candidate.
  std::vector<double> norm(cases.size(), 1.0);
  if (cases.size() > 1)
    for (std::size_t k = 0; k < cases.size(); ++k) {
      double t = 0.0;
      for (const auto& g : grams) t += g[k].trace();
      norm[k] = t > 0 ? 1.0 / t : 1.0;
    }
  double scale = 0.0;
  for (const auto& g : grams)
    for (std::size_t k = 0; k < cases.size(); ++k) scale = std::max(scale, norm[k] * g[k].trace());

  auto evaluate = [&](const std::vector<int>& set) {
    SetScore worst{0, 0.0, {std::numeric_limits<double>::infinity(), 0.0}};
    for (std::size_t k = 0; k < cases.size(); ++k) {
      Eigen::MatrixXd W = Eigen::MatrixXd::Zero(cases[k].A1.rows(), cases[k].A1.cols());
      for (int i : set) W += grams[i][k];
      const Score s = score(norm[k] * W);
      worst.obs.sigma_min = std::min(worst.obs.sigma_min, s.sigma_min);
      worst.obs.logdet += s.logdet;
    }
    if (!identification) return worst;
    auto stack = [&](const std::vector<std::vector<Eigen::MatrixXd>>& blocks, std::size_t k) {
      Eigen::MatrixXd out(static_cast<Eigen::Index>(6 * set.size()), blocks[static_cast<std::size_t>(set[0])][k].cols());
      for (std::size_t t = 0; t < set.size(); ++t) out.middleRows(static_cast<Eigen::Index>(6 * t), 6) = blocks[static_cast<std::size_t>(set[t])][k];
      return out;
    };
    std::vector<Eigen::MatrixXd> responses;
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const Eigen::MatrixXd h = stack(hu1, k);
      if (numerical_rank(dense_algebra::jacobi_svd(h).values, 1e-9) == h.cols()) ++worst.rank_ok;
      responses.push_back(stack(whitened, k));
    }
    const auto pairs = whitened_case_separations(responses);
    worst.worst = pairs.empty() ? 0.0 : pairs.front().separation;
    return worst;
  };
  auto set_better = [&](const SetScore& a, const SetScore& b) { return better_set(a, b, scale, identification); };
  std::vector<std::pair<std::vector<int>, SetScore>> visited;
  auto remember = [&](std::vector<int> set, const SetScore& s) {
    std::sort(set.begin(), set.end());
    for (const auto& v : visited)
      if (v.first == set) return;
    visited.emplace_back(std::move(set), s);
  };

  std::vector<int> chosen;
  SetScore best{};
  double subsets = 1.0;
  for (int i = 0; i < count; ++i) subsets *= static_cast<double>(N - i) / (i + 1);
  if (subsets <= 30000.0) {
    std::vector<int> idx(count);
    std::iota(idx.begin(), idx.end(), 0);
    bool first = true;
    while (true) {
      const SetScore s = evaluate(idx);
      remember(idx, s);
      if (first || set_better(s, best)) {
        best = s;
        chosen = idx;
        first = false;
      }
      int i = count - 1;
      while (i >= 0 && idx[i] == N - count + i) --i;
      if (i < 0) break;
      ++idx[i];
      for (int j = i + 1; j < count; ++j) idx[j] = idx[j - 1] + 1;
    }
  } else {
    for (int step = 0; step < count; ++step) {
      int arg = -1;
      SetScore s_best{};
      for (int c = 0; c < N; ++c) {
        if (std::find(chosen.begin(), chosen.end(), c) != chosen.end()) continue;
        std::vector<int> trial = chosen;
        trial.push_back(c);
        const SetScore s = evaluate(trial);
        if (arg < 0 || set_better(s, s_best)) {
          arg = c;
          s_best = s;
        }
      }
      chosen.push_back(arg);
      best = s_best;
    }
    remember(chosen, best);
    for (bool improved = true; improved;) {
      improved = false;
      for (int pos = 0; pos < count; ++pos)
        for (int c = 0; c < N; ++c) {
          if (std::find(chosen.begin(), chosen.end(), c) != chosen.end()) continue;
          std::vector<int> trial = chosen;
          trial[pos] = c;
          const SetScore s = evaluate(trial);
          remember(trial, s);
          if (set_better(s, best)) {
            chosen = trial;
            best = s;
            improved = true;
          }
        }
    }
  }

  std::sort(chosen.begin(), chosen.end());
  Placement out;
  out.sigma_min = best.obs.sigma_min;
  out.worst_separation = best.worst;
  for (int i : chosen) {
    out.plates.push_back(plates[i]);
    out.sites.push_back(plates[i].site);
  }
  for (std::size_t m = 0; m < out.plates.size(); ++m) out.plates[m].name = "imu" + std::to_string(m);
  const SparseMatrix H = imu_measurement_matrix(model, out.plates);
  out.rank_condition = std::all_of(cases.begin(), cases.end(), [&](const PlacementCase& c) {
    return numerical_rank(dense_algebra::jacobi_svd(H * c.U1).values, 1e-9) == c.U1.cols();
  });
  std::sort(visited.begin(), visited.end(),
            [&](const auto& a, const auto& b) { return set_better(a.second, b.second); });
  for (const auto& [set, s] : visited) {
    if (set == chosen) continue;
    std::vector<Eigen::Vector3d> sites;
    for (int i : set) sites.push_back(plates[i].site);
    out.alternatives.emplace_back(std::move(sites), s.obs.sigma_min);
    if (out.alternatives.size() == 5) break;
  }
  return out;
}

}  // namespace proprio::codegen
