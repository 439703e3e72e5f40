// Assembly of the linear FEM (MATH.md §1): M, K on the free dofs (clamped nodes eliminated),
// contact-group load matrices A_e and chamber pressure loads B_p.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "fem_detail.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/fem.hpp"

namespace proprio::codegen {
namespace {

void check_material(const Material& material) {
  if (!(material.youngs_modulus > 0.0))
    throw ModelError("material: youngs_modulus must be > 0 (got " + std::to_string(material.youngs_modulus) + ")");
  if (!(material.poisson_ratio > -1.0 && material.poisson_ratio < 0.5))
    throw ModelError("material: poisson_ratio must be in (-1, 0.5) (got " + std::to_string(material.poisson_ratio) +
                     ")");
  if (!(material.density > 0.0))
    throw ModelError("material: density must be > 0 (got " + std::to_string(material.density) + ")");
}

void check_mesh(const Mesh& mesh) {
  if (mesh.elements.rows() != mesh.nodes_per_element())
    throw ModelError("mesh: elements have " + std::to_string(mesh.elements.rows()) + " rows but the element type needs " +
                     std::to_string(mesh.nodes_per_element()));
  if (mesh.element_count() == 0) throw ModelError("mesh: no element");
  if (mesh.elements.size() > 0 && (mesh.elements.minCoeff() < 0 || mesh.elements.maxCoeff() >= mesh.node_count()))
    throw ModelError("mesh: an element refers to a node index outside [0, " + std::to_string(mesh.node_count()) + ")");
  const int face_nodes = mesh.element == ElementType::tet4 ? 3 : 6;
  if (mesh.boundary.cols() > 0 && mesh.boundary.rows() != face_nodes)
    throw ModelError("mesh: boundary faces have " + std::to_string(mesh.boundary.rows()) + " nodes but " +
                     (face_nodes == 3 ? "tet4 needs tri3 (3)" : "tet10 needs tri6 (6)"));
  if (mesh.boundary.size() > 0 && (mesh.boundary.minCoeff() < 0 || mesh.boundary.maxCoeff() >= mesh.node_count()))
    throw ModelError("mesh: a boundary face refers to a node index outside [0, " + std::to_string(mesh.node_count()) +
                     ")");
}

/// Sparsity pattern of the assembled matrices on the free dofs: column j holds the free dofs of
/// every node sharing an element with j's node, in increasing order (the free numbering is
/// increasing in the global dof, so this is sorted).
SparseMatrix pattern(const Mesh& mesh, const std::vector<int>& free_of_global, int n) {
  const int nodes = mesh.node_count(), k = mesh.nodes_per_element();
  std::vector<std::vector<int>> adjacent(static_cast<std::size_t>(nodes));
  for (int e = 0; e < mesh.element_count(); ++e)
    for (int b = 0; b < k; ++b)
      for (int a = 0; a < k; ++a) adjacent[static_cast<std::size_t>(mesh.elements(b, e))].push_back(mesh.elements(a, e));
  SparseMatrix A(n, n);
  std::vector<int> outer(static_cast<std::size_t>(n) + 1, 0), inner;
  for (int node = 0; node < nodes; ++node) {
    auto& list = adjacent[static_cast<std::size_t>(node)];
    if (list.empty() && free_of_global[static_cast<std::size_t>(3 * node)] >= 0)
      throw ModelError("mesh: node " + std::to_string(node) +
                       " belongs to no element, so nothing holds it and K would be singular");
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    for (int c = 0; c < 3; ++c) {
      const int j = free_of_global[static_cast<std::size_t>(3 * node + c)];
      if (j < 0) continue;
      for (int other : list)
        for (int c2 = 0; c2 < 3; ++c2) {
          const int i = free_of_global[static_cast<std::size_t>(3 * other + c2)];
          if (i >= 0) inner.push_back(i);
        }
      outer[static_cast<std::size_t>(j) + 1] = static_cast<int>(inner.size());
    }
    list = {};  // release as we go
  }
  A.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), A.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), A.innerIndexPtr());
  std::fill(A.valuePtr(), A.valuePtr() + inner.size(), 0.0);
  return A;
}

/// K and M on the free dofs: element matrices scattered into the pattern (no triplet list, so
/// memory stays at the size of the result also at 10^5 dofs). With `G`, also the n x 3 body load
/// of unit acceleration: G(i, c) = sum over the element's dofs b along c of Me(i, b), clamped dofs
/// included (the consistent load integral of rho N_i dV).
void assemble_matrices(const Mesh& mesh, const fem_detail::Lame& lame, double density,
                       const std::vector<int>& free_of_global, int n, SparseMatrix& K, SparseMatrix& M,
                       Eigen::MatrixXd* G = nullptr) {
  check_mesh(mesh);
  K = pattern(mesh, free_of_global, n);
  M = K;
  if (G) G->setZero(n, 3);
  const int k = mesh.nodes_per_element();
  Eigen::MatrixXd Ke, Me;
  std::vector<int> dofs(static_cast<std::size_t>(3 * k));
  const int* outer = K.outerIndexPtr();
  const int* inner = K.innerIndexPtr();
  for (int e = 0; e < mesh.element_count(); ++e) {
    fem_detail::element_matrices(mesh, e, lame, density, Ke, Me);
    for (int a = 0; a < k; ++a)
      for (int c = 0; c < 3; ++c)
        dofs[static_cast<std::size_t>(3 * a + c)] = free_of_global[static_cast<std::size_t>(3 * mesh.elements(a, e) + c)];
    if (G)
      for (int la = 0; la < 3 * k; ++la) {
        const int i = dofs[static_cast<std::size_t>(la)];
        if (i < 0) continue;
        for (int lb = 0; lb < 3 * k; ++lb) (*G)(i, lb % 3) += Me(la, lb);
      }
    for (int lb = 0; lb < 3 * k; ++lb) {
      const int j = dofs[static_cast<std::size_t>(lb)];
      if (j < 0) continue;
      const int* begin = inner + outer[j];
      const int* end = inner + outer[j + 1];
      for (int la = 0; la < 3 * k; ++la) {
        const int i = dofs[static_cast<std::size_t>(la)];
        if (i < 0) continue;
        const auto p = std::lower_bound(begin, end, i) - inner;
        K.valuePtr()[p] += Ke(la, lb);
        M.valuePtr()[p] += Me(la, lb);
      }
    }
  }
}

/// Union of the nodes selected by the robot's `fixed` regions (MATH.md §1: clamped nodes are
/// eliminated). Throws ModelError if none is selected or the clamp leaves a rigid-body rotation.
std::vector<int> clamped_nodes(const RobotSpec& robot, const Mesh& mesh) {
  std::vector<int> clamped;
  std::string reasons;
  for (std::size_t r = 0; r < robot.fixed.size(); ++r) {
    try {
      const auto nodes = select_nodes(mesh, robot.fixed[r], "fixed region " + std::to_string(r));
      clamped.insert(clamped.end(), nodes.begin(), nodes.end());
    } catch (const ModelError& error) {
      reasons += std::string("; ") + error.what();
    }
  }
  if (clamped.empty())
    throw ModelError("no clamped node: the model is free-floating (K is singular); the robot's `fixed` regions must "
                     "select at least three non-collinear mesh nodes" +
                     (robot.fixed.empty() ? std::string("; `fixed` is empty") : reasons));
  if (!reasons.empty()) throw ModelError("fixed region selects no node" + reasons);
  std::sort(clamped.begin(), clamped.end());
  clamped.erase(std::unique(clamped.begin(), clamped.end()), clamped.end());
  // Clamped nodes all on one line (or one point) leave a rotation about that line free.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int node : clamped) mean += mesh.nodes.col(node);
  mean /= static_cast<double>(clamped.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int node : clamped) {
    const Eigen::Vector3d d = mesh.nodes.col(node) - mean;
    scatter += d * d.transpose();
  }
  const Eigen::Vector3d spread = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();
  if (!(spread[1] > 1e-12 * spread[2]))
    throw ModelError("the clamped nodes (" + std::to_string(clamped.size()) +
                     ") are collinear: a rigid rotation about their line is free, K is singular; clamp a surface");
  return clamped;
}

std::string list_names(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& name : names) out += (out.empty() ? "'" : ", '") + name + "'";
  return out.empty() ? "none" : out;
}

}  // namespace

UnclampedMatrices assemble_unclamped(const Mesh& mesh, const Material& material) {
  const int n = 3 * mesh.node_count();
  std::vector<int> identity(static_cast<std::size_t>(n));
  for (int g = 0; g < n; ++g) identity[static_cast<std::size_t>(g)] = g;
  UnclampedMatrices out;
  check_material(material);
  assemble_matrices(mesh, fem_detail::lame(material), material.density, identity, n, out.K, out.M);
  return out;
}

FemModel assemble(const RobotSpec& robot, const Mesh& mesh) {
  if (!(robot.simulation.dt > 0.0))
    throw ModelError("simulation.dt must be > 0 (got " + std::to_string(robot.simulation.dt) + ")");
  FemModel model;
  model.mesh = mesh;
  model.material = robot.material;
  model.dt = robot.simulation.dt;
  model.clamped_nodes = clamped_nodes(robot, mesh);

  // Free numbering: global dof 3 * node + c in increasing order, clamped dofs skipped.
  const int total = 3 * mesh.node_count();
  model.free_of_global.assign(static_cast<std::size_t>(total), 0);
  for (int node : model.clamped_nodes)
    for (int c = 0; c < 3; ++c) model.free_of_global[static_cast<std::size_t>(3 * node + c)] = -1;
  for (int g = 0; g < total; ++g) {
    auto& slot = model.free_of_global[static_cast<std::size_t>(g)];
    if (slot < 0) continue;
    slot = static_cast<int>(model.global_of_free.size());
    model.global_of_free.push_back(g);
  }
  const int n = model.n();
  check_material(model.material);
  Eigen::MatrixXd G;
  assemble_matrices(mesh, fem_detail::lame(model.material), model.material.density, model.free_of_global, n, model.K,
                    model.M, robot.gravity ? &G : nullptr);
  if (robot.gravity) model.body_load = G * *robot.gravity;

  for (const auto& spec : robot.contacts)
    model.contacts.push_back(fem_detail::contact_group(mesh, spec, model.free_of_global, n));

  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(robot.actuation.size()));
  for (std::size_t c = 0; c < robot.actuation.size(); ++c) {
    Chamber chamber;
    B.col(static_cast<Eigen::Index>(c)) =
        fem_detail::chamber_load(mesh, robot.actuation[c], model.free_of_global, n, chamber);
    model.chambers.push_back(std::move(chamber));
  }
  // Vertex nodes of flat tri6 faces carry exactly zero pressure load: drop round-off entries.
  model.B_p = B.sparseView(B.size() > 0 ? B.cwiseAbs().maxCoeff() : 1.0, 1e-14);
  return model;
}

MaterialBasis material_basis(const FemModel& model) {
  MaterialBasis b;
  SparseMatrix M_unused;
  assemble_matrices(model.mesh, {1.0, 0.0}, 1.0, model.free_of_global, model.n(), b.K_lambda, b.M_1, &b.G_1);
  assemble_matrices(model.mesh, {0.0, 1.0}, 1.0, model.free_of_global, model.n(), b.K_mu, M_unused);
  return b;
}

SparseMatrix MaterialBasis::K(double youngs_modulus, double poisson_ratio) const {
  const fem_detail::Lame l = fem_detail::lame({youngs_modulus, poisson_ratio, 1.0, 0.0, 0.0});
  return l.lambda * K_lambda + l.mu * K_mu;
}

FemModel load_model(const std::filesystem::path& robot_file, RobotSpec* robot_out,
                    const std::function<void(const std::string&)>& stage, const MeshOptions& mesh_options) {
  const auto tell = [&](const std::string& what) {
    if (stage) stage(what);
  };
  tell("reading " + robot_file.string());
  RobotSpec robot = load_robot(robot_file);
  tell("meshing " + robot.name);
  const Mesh mesh = make_mesh(robot, mesh_options);
  tell("assembling " + robot.name + " (" + std::to_string(mesh.node_count()) + " nodes)");
  FemModel model = assemble(robot, mesh);
  if (robot_out) *robot_out = std::move(robot);
  return model;
}

namespace {

// FNV-1a over K's size, pattern and value bits: tells whether K changed since it was factored
// (a pass over the nonzeros, far cheaper than a solve with the factor).
std::uint64_t fingerprint(const SparseMatrix& A) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  const auto mix = [&h](std::uint64_t word) {
    h ^= word;
    h *= 0x100000001b3ull;
  };
  mix(static_cast<std::uint64_t>(A.rows()));
  mix(static_cast<std::uint64_t>(A.cols()));
  for (int j = 0; j < A.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
      std::uint64_t bits = 0;
      const double value = it.value();
      std::memcpy(&bits, &value, sizeof bits);
      mix(static_cast<std::uint64_t>(it.index()) << 32 | static_cast<std::uint32_t>(j));
      mix(bits);
    }
  return h;
}

}  // namespace

std::shared_ptr<const SparseCholesky> FemModel::K_factor() const {
  const std::uint64_t key = fingerprint(K);
  if (!K_factor_ || key != K_factor_key_) {
    try {
      K_factor_ = std::make_shared<const SparseCholesky>(K, "K", "is the model clamped?");
    } catch (const Error& e) {
      throw ModelError(e.what());
    }
    K_factor_key_ = key;
  }
  return K_factor_;
}

int FemModel::contact_index(const std::string& name) const {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    if (contacts[i].name == name) return static_cast<int>(i);
    names.push_back(contacts[i].name);
  }
  throw ModelError("no contact case named '" + name + "'; available: " + list_names(names));
}

int FemModel::chamber_index(const std::string& name) const {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < chambers.size(); ++i) {
    if (chambers[i].name == name) return static_cast<int>(i);
    names.push_back(chambers[i].name);
  }
  throw ModelError("no chamber named '" + name + "'; available: " + list_names(names));
}

SparseMatrix FemModel::input_matrix(int contact_case) const {
  if (contact_case < 0 || contact_case >= static_cast<int>(contacts.size()))
    throw ModelError("contact case " + std::to_string(contact_case) + " out of range: the model has " +
                     std::to_string(contacts.size()) + " contact cases");
  // B_u = [A_e, B_p] (MATH.md §3), stacked column-wise.
  const SparseMatrix& A = contacts[static_cast<std::size_t>(contact_case)].A_e;
  SparseMatrix B(n(), 3 + p());
  B.reserve(A.nonZeros() + B_p.nonZeros());
  for (int j = 0; j < 3; ++j) {
    B.startVec(j);
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) B.insertBack(it.row(), j) = it.value();
  }
  for (int j = 0; j < p(); ++j) {
    B.startVec(3 + j);
    for (SparseMatrix::InnerIterator it(B_p, j); it; ++it) B.insertBack(it.row(), 3 + j) = it.value();
  }
  B.finalize();
  return B;
}

double robot_length(const FemModel& model) {
  const auto& X = model.mesh.nodes;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int n : model.clamped_nodes) c += X.col(n);
  if (!model.clamped_nodes.empty()) c /= static_cast<double>(model.clamped_nodes.size());
  return (X.colwise() - c).colwise().norm().maxCoeff();
}

Eigen::VectorXd static_force_scales(const FemModel& model, const Eigen::MatrixXd& Phi, double displacement,
                                    const std::string& what) {
  if (Phi.rows() != model.n())
    throw ModelError(what + ": a static response needs n = " + std::to_string(model.n()) + " rows, got " +
                     std::to_string(Phi.rows()));
  Eigen::VectorXd f0(Phi.cols());
  for (Eigen::Index k = 0; k < Phi.cols(); ++k) {
    double dmax = 0.0;
    for (int node = 0; node < model.mesh.node_count(); ++node) {
      Eigen::Vector3d u = Eigen::Vector3d::Zero();
      for (int a = 0; a < 3; ++a) {
        const int f = model.free_of_global[static_cast<std::size_t>(3 * node + a)];
        if (f >= 0) u(a) = Phi(f, k);
      }
      dmax = std::max(dmax, u.norm());
    }
    if (!(dmax > 0.0))
      throw ModelError(what + ": force component " + std::to_string(k) + " moves no node (K^-1 A_e column is zero)");
    f0(k) = displacement / dmax;
  }
  return f0;
}

}  // namespace proprio::codegen
