#include "proprio/codegen/sparse_cholesky.hpp"

#include <Eigen/CholmodSupport>
#include <cholmod.h>

#include <cstring>
#include <string>

#include "proprio/codegen/error.hpp"

namespace proprio::codegen {

struct SparseCholesky::Impl {
  cholmod_common common{};
  cholmod_factor* L = nullptr;
  // Workspace of cholmod_solve2, reused across solves (allocated by CHOLMOD on first use).
  mutable cholmod_dense* X = nullptr;
  mutable cholmod_dense* Y = nullptr;
  mutable cholmod_dense* E = nullptr;
  int n = 0;
  Impl() { cholmod_start(&common); }
  ~Impl() {
    if (X) cholmod_free_dense(&X, &common);
    if (Y) cholmod_free_dense(&Y, &common);
    if (E) cholmod_free_dense(&E, &common);
    if (L) cholmod_free_factor(&L, &common);
    cholmod_finish(&common);
  }
};

SparseCholesky::SparseCholesky(const Eigen::SparseMatrix<double>& A, const std::string& what, const std::string& hint,
                               Form form)
    : impl_(std::make_unique<Impl>()) {
  if (A.rows() != A.cols() || A.rows() == 0)
    throw Error(what + ": matrix to factor must be square and non-empty, it is " + std::to_string(A.rows()) + " x " +
                std::to_string(A.cols()));
  Impl& s = *impl_;
  s.n = static_cast<int>(A.rows());
  s.common.supernodal = CHOLMOD_SUPERNODAL;
  s.common.final_asis = 1;
  s.common.print = 0;  // failures are reported by the exceptions below
  cholmod_sparse view = Eigen::viewAsCholmod(A.selfadjointView<Eigen::Lower>());
  s.L = cholmod_analyze(&view, &s.common);
  if (!s.L) throw Error(what + ": CHOLMOD analysis failed");
  const int ok = cholmod_factorize(&view, s.L, &s.common);
  if (!ok || s.common.status != CHOLMOD_OK || s.L->minor < s.L->n)
    throw Error(what + " is not positive definite (CHOLMOD stopped at column " + std::to_string(s.L->minor) + " of " +
                std::to_string(s.L->n) + ")" + (hint.empty() ? "" : ": " + hint));
  // Supernodal -> simplicial LL' (same numbers, one column at a time): faster solves here.
  if (form == Form::simplicial && !cholmod_change_factor(CHOLMOD_REAL, 1, 0, 1, 1, s.L, &s.common))
    throw Error(what + ": CHOLMOD could not convert the factor");
}

SparseCholesky::~SparseCholesky() = default;

int SparseCholesky::rows() const { return impl_->n; }

double SparseCholesky::factor_nonzeros() const {
  const cholmod_factor* L = impl_->L;
  if (L->is_super) return static_cast<double>(L->xsize);
  const int* colcount = static_cast<const int*>(L->nz);
  double nnz = 0.0;
  for (std::size_t j = 0; j < L->n; ++j) nnz += colcount[j];
  return nnz;
}

void SparseCholesky::solve(const double* bx, double* x, int cols) const {
  Impl& s = *impl_;
  cholmod_dense b{};
  b.nrow = static_cast<std::size_t>(s.n);
  b.ncol = static_cast<std::size_t>(cols);
  b.nzmax = b.nrow * b.ncol;
  b.d = b.nrow;
  b.x = const_cast<double*>(bx);  // read only
  b.z = nullptr;
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  if (!cholmod_solve2(CHOLMOD_A, s.L, &b, nullptr, &s.X, nullptr, &s.Y, &s.E, &s.common))
    throw Error("sparse Cholesky: CHOLMOD solve failed");
  std::memcpy(x, s.X->x, sizeof(double) * b.nzmax);
}

void SparseCholesky::solve(const Eigen::MatrixXd& B, Eigen::MatrixXd& X) const {
  if (B.rows() != impl_->n) throw Error("sparse Cholesky: right-hand side has the wrong number of rows");
  X.resize(B.rows(), B.cols());
  solve(B.data(), X.data(), static_cast<int>(B.cols()));
}

Eigen::MatrixXd SparseCholesky::solve(const Eigen::MatrixXd& B) const {
  Eigen::MatrixXd X;
  solve(B, X);
  return X;
}

}  // namespace proprio::codegen
