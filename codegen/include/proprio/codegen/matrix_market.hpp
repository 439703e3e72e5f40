#pragma once
// Matrix Market files (coordinate real general / symmetric) and the `proprio export` bundle: the
// clamped model of one contact case written so that anyone can check our numbers in MATLAB
// (mmread), Octave or SciPy (scipy.io.mmread). Numbers are written as the shortest decimal that
// parses back to the same double, so a write/read round trip is exact to the bit.
#include <filesystem>
#include <string>
#include <vector>

#include "proprio/codegen/fem.hpp"

namespace proprio::codegen {

enum class MatrixMarketSymmetry {
  general,    ///< every stored entry written
  symmetric,  ///< lower triangle (row >= column) written; the matrix must be exactly symmetric
};

/// Write a sparse matrix as "%%MatrixMarket matrix coordinate real general|symmetric", 1-based
/// indices, entries in column-major order. Explicitly stored zeros are written (the sparsity
/// pattern is kept). `comment` lines (split at '\n') follow the header, each prefixed with '%'.
/// Throws Error if the file cannot be written, or if `symmetric` is asked for a matrix that is
/// not square or not exactly symmetric (naming the first asymmetric entry).
void write_matrix_market(const std::filesystem::path& file, const SparseMatrix& matrix,
                         MatrixMarketSymmetry symmetry = MatrixMarketSymmetry::general,
                         const std::string& comment = {});

/// True if `matrix` is square and equal to its transpose entry by entry (bit for bit).
bool is_exactly_symmetric(const SparseMatrix& matrix);

/// Read a Matrix Market coordinate file (real or integer; general, symmetric or
/// skew-symmetric; "pattern" gives ones). Duplicate entries are summed, as the format says.
/// Throws Error naming the file and line of the first problem (bad header, index out of range,
/// wrong entry count, unparsable number).
SparseMatrix read_matrix_market(const std::filesystem::path& file);

/// What `export_model` wrote.
struct ExportedFiles {
  std::filesystem::path M, K, A_e, B_p, model_json;
};

/// `proprio export`: write the clamped model of contact case `case_name` to `out_dir` (created if
/// missing):
///   M.mtx, K.mtx   n x n (symmetric storage when exactly symmetric, general otherwise)
///   A_e.mtx        n x 3, that contact group's load matrix (MATH.md §1, eq. 2.2)
///   B_p.mtx        n x p, all chambers (n x 0 when the robot has none)
///   model.json     robot and case names, n, q, p, dt, rayleigh {mass, stiffness}, the material,
///                  the free-dof numbering (global_of_free; global dof = 3 node + component),
///                  node coordinates, element connectivity, clamped nodes, the contact group's
///                  nodes, chamber names and the file names above.
/// Documented in docs/simulate-output.md ("export"). Throws ModelError for an unknown case name
/// (listing the available ones) and Error if a file cannot be written.
ExportedFiles export_model(const FemModel& model, const std::string& case_name,
                           const std::filesystem::path& out_dir,
                           const std::string& robot_name = {});

}  // namespace proprio::codegen
