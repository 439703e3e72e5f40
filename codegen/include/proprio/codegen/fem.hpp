#pragma once
// Linear FEM (MATH.md §1): consistent mass M, isotropic linear-elastic stiffness K, Rayleigh
// damping C = alpha M + beta K, clamped nodes eliminated, contact-group load matrices A_e and
// chamber pressure load matrices B_p. Sparse storage, column-major, symmetric matrices stored full.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/sparse_cholesky.hpp"

namespace proprio::codegen {

using SparseMatrix = Eigen::SparseMatrix<double>;  // column-major, int indices

/// One contact case's input: a 3D force on a node group, A_e is n x 3, resultant = f (eq. 2.2).
/// The force is a uniform traction f / area over the boundary faces the region selects (all of a
/// face's nodes selected), distributed consistently with the face's shape functions (tri3/tri6):
/// node a gets f * integral(N_a dA) / area. A region that selects nodes but no whole face splits
/// f equally over them. Rows of clamped dofs are dropped (that part goes into the support).
struct ContactGroup {
  std::string name;
  std::vector<int> nodes;  ///< mesh node indices of the group (nodes of its faces, sorted)
  SparseMatrix A_e;        ///< n x 3 (free dofs)
};

struct Chamber {
  std::string name;
  std::vector<int> faces;  ///< columns of mesh.boundary on which the pressure acts
};

struct FemModel {
  Mesh mesh;
  Material material;
  double dt = 1e-3;
  /// dof numbering: global dof 3*node + c (c = 0,1,2 for x,y,z); free_of_global[g] = free index
  /// or -1 if clamped; global_of_free[i] = global dof of free index i.
  std::vector<int> free_of_global;
  std::vector<int> global_of_free;
  std::vector<int> clamped_nodes;
  SparseMatrix M, K;  ///< n x n, SPD
  std::vector<ContactGroup> contacts;
  std::vector<Chamber> chambers;
  /// n x p: column c is the consistent load of unit pressure on chamber c (integral of N_i n dA,
  /// n pointing into the material, i.e. pressure pushes the cavity wall outward).
  SparseMatrix B_p;
  /// n: the consistent body load M g of the robot file's `gravity` (integral of rho N_i g dV,
  /// clamped neighbours included); empty without gravity. Every simulation from this model adds
  /// it to its load, and starts from the static equilibrium under it (the robot at rest).
  Eigen::VectorXd body_load;

  int n() const { return static_cast<int>(global_of_free.size()); }
  int q() const { return 3; }
  int p() const { return static_cast<int>(chambers.size()); }
  SparseMatrix C() const { return material.rayleigh_mass * M + material.rayleigh_stiffness * K; }
  /// Index of a contact case by name; throws ModelError listing the available names.
  int contact_index(const std::string& name) const;
  /// Index of a chamber by name; throws ModelError listing the available names.
  int chamber_index(const std::string& name) const;
  /// B_u = [A_e(case), B_p] (n x (3 + p)), the inputs of one contact case (MATH.md §3).
  SparseMatrix input_matrix(int contact_case) const;

  /// The sparse Cholesky factor of K, made on first use and kept, so that K is factored once per
  /// robot: the reduction, the projection gain K^-1 A_e, static responses (`proprio static`, the
  /// force scale, a static equilibrium) and the demo share it, and so do copies of the model. If
  /// K has changed since (size, pattern or values), it is factored again. Throws ModelError if K
  /// is not positive definite (is the model clamped?).
  std::shared_ptr<const SparseCholesky> K_factor() const;

 private:
  mutable std::shared_ptr<const SparseCholesky> K_factor_;
  mutable std::uint64_t K_factor_key_ = 0;  ///< fingerprint of the K it was made from
};

/// Full (unclamped) matrices, for tests: rigid-body modes, mass, patch tests. 3N x 3N.
struct UnclampedMatrices {
  SparseMatrix M, K;
};
UnclampedMatrices assemble_unclamped(const Mesh& mesh, const Material& material);

/// Assemble the clamped model of a robot on a mesh. Throws ModelError (no clamped node, a region
/// that selects nothing, ...).
FemModel assemble(const RobotSpec& robot, const Mesh& mesh);

/// Robot file -> mesh -> clamped FEM model (load_robot, make_mesh with `mesh`, assemble). `stage`,
/// if given, is told what is being done before each step ("reading FILE", "meshing NAME", ...).
/// The robot spec is stored in `robot_out` when not null.
FemModel load_model(const std::filesystem::path& robot_file, RobotSpec* robot_out = nullptr,
                    const std::function<void(const std::string&)>& stage = {}, const MeshOptions& mesh = {});

/// The model's matrices as linear functions of the material (MATH.md §10, notes): isotropic linear
/// elasticity is linear in the Lame parameters and the mass in the density, so
///   K(E, nu) = lambda K_lambda + mu K_mu,  lambda = E nu / ((1 + nu)(1 - 2 nu)),  mu = E / (2 (1 + nu)),
///   M(rho) = rho M_1,   body load f_g = rho G_1 g,
/// on the model's free dofs (n x n, n x 3). Two assemblies; throws ModelError as assemble() does.
struct MaterialBasis {
  SparseMatrix K_lambda, K_mu, M_1;
  Eigen::MatrixXd G_1;  ///< column c: the body load of unit density under unit acceleration along c
  /// K for Young's modulus E (Pa) and Poisson ratio nu (the caller keeps nu in (-1, 0.5)).
  SparseMatrix K(double youngs_modulus, double poisson_ratio) const;
};
MaterialBasis material_basis(const FemModel& model);

/// The robot's length L: the largest distance of a node from the clamped nodes' centroid (the
/// origin when nothing is clamped). The scale of DefaultNoise's force f0 (docs/codegen.md).
double robot_length(const FemModel& model);

/// Force scale f0_k of each column k of a static response Phi = K^-1 A_e (n x q, free dofs):
/// f0_k = displacement / max_node |Phi_node,k|, the force that moves the farthest-moving node by
/// `displacement` (m). Both the generator's default noise and the distinguishability of contact
/// cases (MATH.md §11) measure forces in these units. Throws ModelError naming `what` and the
/// column if a column moves no node.
Eigen::VectorXd static_force_scales(const FemModel& model, const Eigen::MatrixXd& Phi, double displacement,
                                    const std::string& what);

/// Sparse 3 x n interpolation operator giving the displacement at a point from the free dofs
/// (shape functions of the element containing the point, found through the inverse of its
/// isoparametric map, so curved tet10 work too). A point outside every element but within
/// `tolerance` (m) of the boundary is evaluated at its nearest boundary point; `tolerance` < 0
/// means half the mean boundary edge length (covers the chord error of a faceted curved
/// surface). Clamped dofs have no column (their displacement is zero). Throws ModelError if the
/// point is outside the mesh or not finite. Cost: a scan over the elements (offline use).
SparseMatrix point_interpolation(const FemModel& model, const Eigen::Vector3d& point,
                                 double tolerance = -1.0);

}  // namespace proprio::codegen
