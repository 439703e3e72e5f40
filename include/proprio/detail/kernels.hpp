// proprio online side, internal: the hot-path linear algebra of the strategies (products,
// Cholesky factorization and triangular solves as column axpys at fixed or dynamic sizes, no
// allocation, noexcept). Eigen/Core only. Not a public concept.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace proprio::detail {

/// Forces a lambda inline (GCC, Clang): the term lambdas of matvec_fixed() hold the partial sums
/// by reference, and an outlined lambda keeps them in memory (GCC outlined the prediction's
/// two-product lambda at 32 rows; docs/performance.md).
#if defined(__GNUC__) || defined(__clang__)
#define PROPRIO_LAMBDA_INLINE __attribute__((always_inline))
#else
#define PROPRIO_LAMBDA_INLINE
#endif

/// Unrolls a loop over the (at most 4) partial sums of a matrix-vector product: unrolled, each
/// partial's index is a constant and its accumulator a set of registers; left a loop (GCC's
/// heuristics did so for the 27 + 2 terms of a 33-row prediction), the accumulators are an
/// array in memory, loaded and stored around every multiply-add (docs/performance.md).
#if defined(__clang__)
#define PROPRIO_UNROLL_PARTIALS _Pragma("unroll 4")
#elif defined(__GNUC__)
#define PROPRIO_UNROLL_PARTIALS _Pragma("GCC unroll 4")
#else
#define PROPRIO_UNROLL_PARTIALS
#endif

/// How product_into() combines a * b with its destination.
enum class Accumulate { assign, add, subtract };

/// A fixed-length column held as segments of 8k, 4, 2 and 1 entries. Eigen vectorizes a
/// fixed-size vector with the largest packet whose size divides its length, so a 15-vector runs
/// in 2-double (SSE) packets even with AVX-512 (7 packets and a scalar per operation); split as
/// 8 + 4 + 2 + 1 it takes one AVX-512, one AVX and one SSE packet and a scalar. With SSE2 only
/// the operation count is unchanged. Columns are read and written through a pointer to their
/// first entry (a column stored contiguously), as maps of the segments' own types: whatever
/// matrix or block the column belongs to, the expressions are the same few types per length.
template <int Rows>
struct SplitColumn {
  static constexpr int H = Rows - Rows % 8, R4 = (Rows % 8) >= 4 ? 4 : 0, R2 = (Rows % 4) >= 2 ? 2 : 0, R1 = Rows % 2;
  static constexpr int O4 = H, O2 = H + R4, O1 = H + R4 + R2;
  template <int N>
  using In = Eigen::Map<const Eigen::Matrix<double, N, 1>>;
  template <int N>
  using Out = Eigen::Map<Eigen::Matrix<double, N, 1>>;
  Eigen::Matrix<double, H, 1> h;
  Eigen::Matrix<double, R4, 1> q4;
  Eigen::Matrix<double, R2, 1> q2;
  Eigen::Matrix<double, R1, 1> q1;

  EIGEN_ALWAYS_INLINE void zero() noexcept {
    if constexpr (H > 0) h.setZero();
    if constexpr (R4 > 0) q4.setZero();
    if constexpr (R2 > 0) q2.setZero();
    if constexpr (R1 > 0) q1.setZero();
  }
  EIGEN_ALWAYS_INLINE void load(const double* c) noexcept {
    if constexpr (H > 0) h = In<H>(c);
    if constexpr (R4 > 0) q4 = In<R4>(c + O4);
    if constexpr (R2 > 0) q2 = In<R2>(c + O2);
    if constexpr (R1 > 0) q1 = In<R1>(c + O1);
  }
  /// c = this * s (s = 1: a plain store)
  EIGEN_ALWAYS_INLINE void store(double* c, double s = 1.0) const noexcept {
    if constexpr (H > 0) Out<H>{c} = h * s;
    if constexpr (R4 > 0) Out<R4>{c + O4} = q4 * s;
    if constexpr (R2 > 0) Out<R2>{c + O2} = q2 * s;
    if constexpr (R1 > 0) Out<R1>{c + O1} = q1 * s;
  }
  /// this = s * c
  EIGEN_ALWAYS_INLINE void set(const double* c, double s) noexcept {
    if constexpr (H > 0) h = In<H>(c) * s;
    if constexpr (R4 > 0) q4 = In<R4>(c + O4) * s;
    if constexpr (R2 > 0) q2 = In<R2>(c + O2) * s;
    if constexpr (R1 > 0) q1 = In<R1>(c + O1) * s;
  }
  /// this += s * c
  EIGEN_ALWAYS_INLINE void add(const double* c, double s) noexcept {
    if constexpr (H > 0) h += In<H>(c) * s;
    if constexpr (R4 > 0) q4 += In<R4>(c + O4) * s;
    if constexpr (R2 > 0) q2 += In<R2>(c + O2) * s;
    if constexpr (R1 > 0) q1 += In<R1>(c + O1) * s;
  }
  /// this += o
  EIGEN_ALWAYS_INLINE void add(const SplitColumn& o) noexcept {
    if constexpr (H > 0) h += o.h;
    if constexpr (R4 > 0) q4 += o.q4;
    if constexpr (R2 > 0) q2 += o.q2;
    if constexpr (R1 > 0) q1 += o.q1;
  }
  double operator()(Eigen::Index i) const noexcept {
    if (i < O4) return h.coeff(i);
    if (i < O2) return q4.coeff(i - O4);
    if (i < O1) return q2.coeff(i - O2);
    return q1.coeff(i - O1);
  }
};

/// Column j of a matrix stored by columns (a plain matrix, a block of one, a view): its first
/// entry, the others follow it.
template <class D>
EIGEN_ALWAYS_INLINE double* column_data(D& m, Eigen::Index j) noexcept {
  return &m.coeffRef(0, j);
}
template <class D>
EIGEN_ALWAYS_INLINE const double* column_data(const D& m, Eigen::Index j) noexcept {
  return &m.coeffRef(0, j);
}

/// Columns of dst that product_into() accumulates together at fixed sizes: enough independent
/// multiply-add chains to hide their latency (each column is rows / packet-size vector chains)
/// while all accumulators stay in vector registers (SSE2, 16 registers: 1 column of 15 doubles;
/// AVX2: 2; AVX-512, 32 registers: 4).
template <int Rows>
constexpr int product_block_columns() {
  constexpr int packet = Eigen::internal::packet_traits<double>::size;
  constexpr int regs = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS;
  constexpr int per_column = (Rows + packet - 1) / packet;
  constexpr int fit = (regs / 2) / (per_column > 0 ? per_column : 1);
  return fit < 1 ? 1 : (fit > 4 ? 4 : fit);
}

/// Independent partial sums over k that product_into() keeps for a matrix-vector product with
/// `rows` rows: one column of dst is a chain of a.cols() dependent multiply-adds (4 cycles each
/// on this machine), so a 24 x 24 gain times a vector waited ~100 cycles on its own chain;
/// nk chains cut that nk-fold while their accumulators fit in half the vector registers (at
/// most 4). A function of the row count only, so that fixed and dynamic sizes split alike.
constexpr int product_split_k(Eigen::Index rows) {
  constexpr int packet = Eigen::internal::packet_traits<double>::size;
  constexpr int regs = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS;
  const Eigen::Index per_column = (rows + packet - 1) / packet;
  const Eigen::Index fit = (regs / 2) / (per_column > 0 ? per_column : 1);
  return fit < 1 ? 1 : (fit > 4 ? 4 : static_cast<int>(fit));
}

/// The order of product_into()'s matrix-vector partial sums: axpy(c, k, first) adds term k to
/// partial c = k % nk, k increasing within each partial; `first` marks each partial's first term
/// (which may assign instead: 0 + t rounds as t, and the accumulators start in registers rather
/// than as zeros stored and loaded back). Partials c >= n get no term. The fixed- and
/// dynamic-size paths both run through this, so that they round alike.
template <class Axpy>
EIGEN_ALWAYS_INLINE void for_each_term_by_partial(int nk, Eigen::Index n, Axpy&& axpy) noexcept {
  const int first = static_cast<int>(std::min<Eigen::Index>(nk, n));
  PROPRIO_UNROLL_PARTIALS
  for (int c = 0; c < first; ++c) axpy(c, c, true);
  Eigen::Index k = nk;
  for (; k + nk <= n; k += nk) {
    PROPRIO_UNROLL_PARTIALS
    for (int c = 0; c < nk; ++c) axpy(c, k + c, false);
  }
  const int rest = static_cast<int>(std::max<Eigen::Index>(n - k, 0));
  PROPRIO_UNROLL_PARTIALS
  for (int c = 0; c < rest; ++c) axpy(c, k + c, false);
}

/// Sums the nk partial sums of product_into()'s matrix-vector path in its one order:
/// (p0 + p1) + (p2 + p3), (p0 + p1) + p2, p0 + p1. T: SplitColumn or an Eigen vector.
template <class T>
EIGEN_ALWAYS_INLINE void reduce_partials(T* p, int nk) noexcept {
  auto add = [](T& x, const T& y) {
    if constexpr (std::is_base_of_v<Eigen::MatrixBase<T>, T>) x += y;
    else x.add(y);
  };
  if (nk == 4) {
    add(p[0], p[1]);
    add(p[2], p[3]);
    add(p[0], p[2]);
  } else if (nk == 3) {
    add(p[0], p[1]);
    add(p[0], p[2]);
  } else if (nk == 2) {
    add(p[0], p[1]);
  }
}

/// The views every product kernel takes: one type per shape, whatever expression (a member, a
/// block of one, a transposed block) the call site passes, so that the kernels are instantiated
/// once per shape and Mode, not once per call site's expression type. `ColumnsView`: stored by
/// columns (unit row stride, any column stride), the left factor and the destination;
/// `StridedView`: any row and column strides (a transposed block), the right factor, which is
/// read one coefficient at a time.
template <int R, int C>
using ColumnsView = Eigen::Map<Eigen::Matrix<double, R, C>, 0, Eigen::OuterStride<>>;
template <int R, int C>
using ConstColumnsView = Eigen::Map<const Eigen::Matrix<double, R, C>, 0, Eigen::OuterStride<>>;
template <int R, int C>
using StridedView = Eigen::Map<const Eigen::Matrix<double, R, C>, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;

/// The column stride of a column-major (or single-column) expression with direct access.
template <class D>
EIGEN_ALWAYS_INLINE Eigen::Index column_stride(const D& x) noexcept {
  static_assert(!(D::Flags & Eigen::RowMajorBit) || D::ColsAtCompileTime == 1 || D::RowsAtCompileTime == 1,
                "proprio kernels: the left factor and the destination must be stored by columns");
  return D::ColsAtCompileTime == 1 ? x.rows() : x.colStride();
}
template <class D>
EIGEN_ALWAYS_INLINE ColumnsView<D::RowsAtCompileTime, D::ColsAtCompileTime> columns_view(D& x) noexcept {
  return {x.data(), x.rows(), x.cols(), Eigen::OuterStride<>(column_stride(x))};
}
template <class D>
EIGEN_ALWAYS_INLINE ConstColumnsView<D::RowsAtCompileTime, D::ColsAtCompileTime> const_columns_view(const D& x) noexcept {
  return {x.data(), x.rows(), x.cols(), Eigen::OuterStride<>(column_stride(x))};
}
template <class D>
EIGEN_ALWAYS_INLINE StridedView<D::RowsAtCompileTime, D::ColsAtCompileTime> strided_view(const D& x) noexcept {
  return {x.data(), x.rows(), x.cols(), Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(x.colStride(), x.rowStride())};
}

/// A right factor as the argument of a view: the expression itself when it has direct access
/// (a matrix, block, map, Ref, their transposes), else its value at a fixed size, on the stack
/// (an expression like Vec<2>::Zero() passed to a step).
template <class D>
EIGEN_ALWAYS_INLINE decltype(auto) direct_access(const D& x) noexcept {
  if constexpr (bool(Eigen::internal::traits<D>::Flags & Eigen::DirectAccessBit)) {
    return (x);
  } else {
    static_assert(D::RowsAtCompileTime != Eigen::Dynamic && D::ColsAtCompileTime != Eigen::Dynamic,
                  "proprio kernels: a right factor of dynamic size must be a matrix, a block, a map or a Ref (no temporary on the heap)");
    return typename D::PlainObject(x);
  }
}

/// Columns j0 .. j0 + NB - 1 of dst (Mode) a * b: each column of a is loaded once for the NB
/// accumulators (product_kernel()).
template <int NB, Accumulate Mode, int R, int K, int C>
EIGEN_ALWAYS_INLINE void product_columns(ColumnsView<R, C>& dst, const ConstColumnsView<R, K>& a, const StridedView<K, C>& b,
                                         Eigen::Index j0) noexcept {
  SplitColumn<R> acc[NB];
  for (int c = 0; c < NB; ++c) {
    if constexpr (Mode == Accumulate::assign) acc[c].zero();
    else acc[c].load(column_data(dst, j0 + c));
  }
  for (Eigen::Index k = 0; k < a.cols(); ++k) {
    const double* ak = column_data(a, k);
    for (int c = 0; c < NB; ++c) acc[c].add(ak, Mode == Accumulate::subtract ? -b(k, j0 + c) : b(k, j0 + c));
  }
  for (int c = 0; c < NB; ++c) acc[c].store(column_data(dst, j0 + c));
}

/// The terms of a matrix-vector product as a visitor: terms(k, f) calls f(column k's first
/// entry, coefficient k) for k < n. One product (a, b) or two stacked (a1 b1 + a2 b2, product_pair_into()).
template <int R, int K>
struct ProductTerms {
  ConstColumnsView<R, K> a;
  StridedView<K, 1> b;
  Eigen::Index cols() const noexcept { return a.cols(); }
  template <class F>
  EIGEN_ALWAYS_INLINE void operator()(Eigen::Index k, F&& f) const noexcept { f(column_data(a, k), b(k, 0)); }
};
template <class T1, class T2>
struct PairTerms {
  T1 first;
  T2 second;
  Eigen::Index cols() const noexcept { return first.cols() + second.cols(); }
  template <class F>
  EIGEN_ALWAYS_INLINE void operator()(Eigen::Index k, F&& f) const noexcept {
    const Eigen::Index n1 = first.cols();
    if (k < n1) first(k, f);
    else second(k - n1, f);
  }
};

/// Rows i0 .. i0 + len - 1 (len <= 8) of dst (Mode) sum_k terms(k), in the partial sums of
/// matvec_fixed() (the dynamic-size path; rows: the product's row count, which sets the split).
template <Accumulate Mode, class Chunk, int R, class Terms>
void matvec_chunk(ColumnsView<R, 1>& dst, Eigen::Index rows, const Terms& terms, Eigen::Index i0,
                  Eigen::Index len) noexcept {
  const int nk = product_split_k(rows);
  const Eigen::Index n = terms.cols();
  const int used = static_cast<int>(std::min<Eigen::Index>(n, nk));
  Chunk acc[4];
  if (used == 0) acc[0].setZero(len);
  using In = Eigen::Map<const Chunk>;
  if constexpr (Mode != Accumulate::assign) acc[0] = In(dst.data() + i0, len);
  for_each_term_by_partial(nk, n, [&](int c, Eigen::Index k, bool first) {
    terms(k, [&](const double* col, double bk) {
      if (Mode == Accumulate::subtract) bk = -bk;
      if (first && (Mode == Accumulate::assign || c > 0)) acc[c] = In(col + i0, len) * bk;
      else acc[c] += In(col + i0, len) * bk;
    });
  });
  reduce_partials(acc, used);
  Eigen::Map<Chunk>(dst.data() + i0, len) = acc[0];
}

/// dst (Mode) sum_k terms(k) for a fixed number of rows: nk partial sums over k
/// (product_split_k(), for_each_term_by_partial()), reduced over the partials that got a term.
template <Accumulate Mode, int R, class Terms>
EIGEN_ALWAYS_INLINE void matvec_fixed(ColumnsView<R, 1>& dst, const Terms& terms) noexcept {
  constexpr int nk = product_split_k(R);
  const Eigen::Index n = terms.cols();
  const int used = static_cast<int>(std::min<Eigen::Index>(n, nk));
  SplitColumn<R> acc[nk];
  if (used == 0) acc[0].zero();
  if constexpr (Mode != Accumulate::assign) acc[0].load(dst.data());
  for_each_term_by_partial(nk, n, [&](int c, Eigen::Index k, bool first) PROPRIO_LAMBDA_INLINE {
    terms(k, [&](const double* col, double bk) PROPRIO_LAMBDA_INLINE {
      if (Mode == Accumulate::subtract) bk = -bk;
      if (first && (Mode == Accumulate::assign || c > 0)) acc[c].set(col, bk);
      else acc[c].add(col, bk);
    });
  });
  reduce_partials(acc, used);
  acc[0].store(dst.data());
}

/// dst (Mode) sum_k terms(k) at dynamic sizes: the fixed path's partial sums in its order, over
/// chunks of 8 rows held in stack vectors (no heap), so that every entry rounds as at fixed sizes.
template <Accumulate Mode, int R, class Terms>
void matvec_dynamic(ColumnsView<R, 1>& dst, Eigen::Index rows, const Terms& terms) noexcept {
  Eigen::Index i0 = 0;
  for (; i0 + 8 <= rows; i0 += 8) matvec_chunk<Mode, Eigen::Matrix<double, 8, 1>>(dst, rows, terms, i0, 8);
  if (i0 < rows) matvec_chunk<Mode, Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1>>(dst, rows, terms, i0, rows - i0);
}

/// The kernel of product_into() for one shape: dst (R x C) (Mode) a (R x K) * b (K x C).
template <Accumulate Mode, int R, int K, int C>
EIGEN_ALWAYS_INLINE void product_kernel(ColumnsView<R, C> dst, ConstColumnsView<R, K> a, StridedView<K, C> b) noexcept {
  constexpr bool fixed = R != Eigen::Dynamic && K != Eigen::Dynamic && C != Eigen::Dynamic;
  if constexpr (K == 0) {  // e.g. Ap of a model without chambers
    if constexpr (Mode == Accumulate::assign) dst.setZero();
  } else if constexpr (fixed && C == 1) {
    matvec_fixed<Mode>(dst, ProductTerms<R, K>{a, b});
  } else if constexpr (fixed) {
    constexpr int nb = product_block_columns<R>();
    Eigen::Index j = 0;
    for (; j + nb <= b.cols(); j += nb) product_columns<nb, Mode>(dst, a, b, j);
    for (; j < b.cols(); ++j) product_columns<1, Mode>(dst, a, b, j);
  } else if (b.cols() == 1) {
    ColumnsView<R, 1> d{dst.data(), dst.rows(), 1, Eigen::OuterStride<>(dst.rows())};
    matvec_dynamic<Mode>(d, a.rows(), ProductTerms<R, K>{a, StridedView<K, 1>{b.data(), b.rows(), 1, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(b.outerStride(), b.innerStride())}});
  } else {
    // Dynamic sizes: the same column axpys in the same order, in place (no workspace, no heap),
    // so that the fixed- and dynamic-size paths round alike (they agree to 1e-12, tested).
    for (Eigen::Index j = 0; j < b.cols(); ++j) {
      if constexpr (Mode == Accumulate::assign) dst.col(j).setZero();
      for (Eigen::Index k = 0; k < a.cols(); ++k)
        dst.col(j) += a.col(k) * (Mode == Accumulate::subtract ? -b(k, j) : b(k, j));
    }
  }
}

/// dst = a * b, dst += a * b or dst -= a * b on the hot path.
/// Why not Eigen's operator*: Eigen sends every product with a dimension >= 8
/// (EIGEN_CACHEFRIENDLY_PRODUCT_THRESHOLD) whose sizes sum to >= 20 to its blocked GEMM/GEMV
/// kernels, which pack both operands and loop over run-time sizes even for fixed-size matrices:
/// at r = 6 (12 x 15 blocks) that took 75,000 instructions per AugmentedKalman step, 52 % of them
/// in the GEMM micro-kernel and the packing (callgrind); Eigen's lazy (coefficient-based)
/// product at these odd sizes broadcasts each coefficient of b once per packet of rows, about
/// 3.4 instructions per multiply-add. Here, at fixed sizes, each column of dst is accumulated
/// as axpys of whole columns of a (fixed-length vector operations: every coefficient of b is
/// broadcast once, the column stays in registers). Dynamic sizes run the same axpys in place.
/// dst and `a` must be stored by columns (not transposed views), b any expression with direct
/// access (a transposed block too) or of fixed size (direct_access()); dst must not alias a or b. Each call becomes the shape's
/// one product_kernel() (views above).
template <Accumulate Mode, class DD, class DA, class DB>
EIGEN_ALWAYS_INLINE void product_into(const Eigen::MatrixBase<DD>& dst_, const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b) noexcept {
  auto& dst = const_cast<DD&>(dst_.derived());  // Eigen's idiom for writable block arguments
  const auto& bd = direct_access(b.derived());
  product_kernel<Mode, DA::RowsAtCompileTime, DA::ColsAtCompileTime, DB::ColsAtCompileTime>(
      columns_view(dst), const_columns_view(a.derived()), strided_view(bd));
}

/// The kernel of product_pair_into() for one shape.
template <Accumulate Mode, int R, int K1, int K2>
EIGEN_ALWAYS_INLINE void product_pair_kernel(ColumnsView<R, 1> dst, ConstColumnsView<R, K1> a1, StridedView<K1, 1> b1,
                                             ConstColumnsView<R, K2> a2, StridedView<K2, 1> b2) noexcept {
  if constexpr (K2 == 0) {  // e.g. G_p of a model without chambers
    product_kernel<Mode, R, K1, 1>(dst, a1, b1);
  } else {
    using Terms = PairTerms<ProductTerms<R, K1>, ProductTerms<R, K2>>;
    const Terms terms{{a1, b1}, {a2, b2}};
    if constexpr (R != Eigen::Dynamic && K1 != Eigen::Dynamic && K2 != Eigen::Dynamic) matvec_fixed<Mode>(dst, terms);
    else matvec_dynamic<Mode>(dst, a1.rows(), terms);
  }
}

/// dst (Mode) a1 * b1 + a2 * b2 for vectors b1, b2 (a prediction F x + G p), the columns of a1
/// and then a2 as the terms of one product: one set of partial sums, so the second product does
/// not wait for the first one's sum (and, at fixed sizes, its terms fill partials the first left
/// empty). a1 and a2 have the same rows, stored by columns; dst must not alias any operand.
template <Accumulate Mode, class DD, class DA1, class DB1, class DA2, class DB2>
EIGEN_ALWAYS_INLINE void product_pair_into(const Eigen::MatrixBase<DD>& dst_, const Eigen::MatrixBase<DA1>& a1,
                                           const Eigen::MatrixBase<DB1>& b1, const Eigen::MatrixBase<DA2>& a2,
                                           const Eigen::MatrixBase<DB2>& b2) noexcept {
  static_assert(DB1::ColsAtCompileTime == 1 && DB2::ColsAtCompileTime == 1, "product_pair_into: vector factors");
  static_assert(int(DA1::RowsAtCompileTime) == int(DA2::RowsAtCompileTime), "product_pair_into: a1 and a2 differ in rows");
  auto& dst = const_cast<DD&>(dst_.derived());  // Eigen's idiom for writable block arguments
  const auto& b1d = direct_access(b1.derived());
  const auto& b2d = direct_access(b2.derived());
  product_pair_kernel<Mode, DA1::RowsAtCompileTime, DA1::ColsAtCompileTime, DA2::ColsAtCompileTime>(
      columns_view(dst), const_columns_view(a1.derived()), strided_view(b1d), const_columns_view(a2.derived()), strided_view(b2d));
}

/// Column i of K in place: K.col(i) = (K.col(i) - sum_{k0 <= k < k1} coef(k) K.col(k)) * scale,
/// in a fixed-size accumulator when the column length is known (dynamic sizes update in place:
/// no allocation in a step). The column operation of the triangular solves below.
template <class DK, class Coef>
void column_axpys(Eigen::MatrixBase<DK>& K, Eigen::Index i, Eigen::Index k0, Eigen::Index k1, Coef&& coef,
                  double scale) noexcept {
  if constexpr (DK::RowsAtCompileTime != Eigen::Dynamic) {
    SplitColumn<DK::RowsAtCompileTime> acc;
    acc.load(column_data(K, i));
    for (Eigen::Index k = k0; k < k1; ++k) acc.add(column_data(K, k), -coef(k));
    acc.store(column_data(K, i), scale);
  } else {
    for (Eigen::Index k = k0; k < k1; ++k) K.col(i) += K.col(k) * (-coef(k));
    K.col(i) *= scale;
  }
}

/// Solves V L^T = B for V in place (V holds B on entry), L the lower triangle of `llt`
/// (cholesky_in_place() or an Eigen LLT's matrixLLT()): V = B L^-T, column i of V from the columns
/// before it, each accumulated as axpys of whole columns (fixed length at fixed sizes; Eigen's
/// matrix-right-hand-side triangular solve goes through the GEMM blocking, see product_into()).
/// With B = P H^T and S = H P H^T + R = L L^T this is the factor of the update P - V V^T.
/// `inv_diag` receives 1 / L(i, i).
template <class DK, class DL, class DD>
void solve_right_lower_transposed(Eigen::MatrixBase<DK>& V, const Eigen::MatrixBase<DL>& llt,
                                  Eigen::MatrixBase<DD>& inv_diag) noexcept {
  const Eigen::Index n = llt.rows();
  for (Eigen::Index i = 0; i < n; ++i) inv_diag(i) = 1.0 / llt(i, i);
  for (Eigen::Index i = 0; i < n; ++i)
    column_axpys(V, i, 0, i, [&](Eigen::Index k) { return llt(i, k); }, inv_diag(i));
}

/// Solves K S = B for K in place (K holds B on entry), S = L L^T with L the lower triangle of
/// `llt`: K = B L^-T L^-1, solve_right_lower_transposed() and then K L = (B L^-T) column by
/// column from the last. `inv_diag` receives 1 / L(i, i).
template <class DK, class DL, class DD>
void solve_right_llt(Eigen::MatrixBase<DK>& K, const Eigen::MatrixBase<DL>& llt, Eigen::MatrixBase<DD>& inv_diag) noexcept {
  const Eigen::Index n = llt.rows();
  solve_right_lower_transposed(K, llt, inv_diag);
  for (Eigen::Index i = n - 1; i >= 0; --i)
    column_axpys(K, i, i + 1, n, [&](Eigen::Index k) { return llt(k, i); }, inv_diag(i));
}

/// Copies the strict lower triangle of a square M onto its upper triangle: M exactly
/// symmetric, whatever rounding (or fused multiply-adds) made the two triangles differ.
template <class D>
void mirror_lower(const Eigen::MatrixBase<D>& M_) noexcept {
  auto& M = const_cast<Eigen::MatrixBase<D>&>(M_);  // Eigen's idiom for writable block arguments
  for (Eigen::Index c = 1; c < M.cols(); ++c)
    for (Eigen::Index i = 0; i < c; ++i) M(i, c) = M(c, i);
}

/// P = B - V V^T for a symmetric B (n x n) and V (n x m): the lower triangle in two
/// product_into() blocks, columns [0, j) over all rows and the square [j, n) x [j, n)
/// (j = n - n/2: 169 of the 225 entries at n = 15, each an m-term sum), then the strict upper
/// triangle copied from the lower one, so that P is exactly symmetric whatever the compiler
/// contracts into fused multiply-adds. P must not alias B or V.
template <class DP, class DB, class DV>
void symmetric_downdate(const Eigen::MatrixBase<DP>& P_, const Eigen::MatrixBase<DB>& B,
                        const Eigen::MatrixBase<DV>& V) noexcept {
  auto& P = const_cast<Eigen::MatrixBase<DP>&>(P_);  // Eigen's idiom for writable block arguments
  constexpr int N = DV::RowsAtCompileTime;
  constexpr int J = N == Eigen::Dynamic ? Eigen::Dynamic : N - N / 2;
  constexpr int NJ = N == Eigen::Dynamic ? Eigen::Dynamic : N / 2;
  const Eigen::Index n = V.rows(), j = n - n / 2, nj = n / 2;
  P.template leftCols<J>(j) = B.template leftCols<J>(j);
  product_into<Accumulate::subtract>(P.template leftCols<J>(j), V, V.template topRows<J>(j).transpose());
  if (nj > 0) {
    P.template block<NJ, NJ>(j, j, nj, nj) = B.template block<NJ, NJ>(j, j, nj, nj);
    const auto Vb = V.template bottomRows<NJ>(nj);
    product_into<Accumulate::subtract>(P.template block<NJ, NJ>(j, j, nj, nj), Vb, Vb.transpose());
  }
  mirror_lower(P);
}

/// In-place Cholesky factorization A = L L^T of a symmetric matrix (lower triangle read, L
/// written over it; at fixed sizes the strict upper triangle is overwritten with intermediate
/// values, so only the lower triangle of the result means anything). False when A is not
/// numerically positive definite (a pivot <= 0 or NaN). Column by column (left-looking), each
/// column accumulated as axpys of whole earlier columns in a fixed-size vector, so rows proceed
/// in parallel: Eigen's LLT at these sizes runs its blocked GEMV for every column (4,400
/// instructions for a 12 x 12 factor, about 300 multiply-adds), a scalar loop is bound by the
/// latency of its dot products. The column is stored whole (vector stores): copying only its
/// rows below the diagonal entry by entry cost a third of the factorization (callgrind).
/// A taller A (m x n, m > n) is the first n columns of a larger symmetric matrix
/// [[A11, .], [A21, .]]: its rows below n become A21 L^-T, exactly what the factorization of the
/// larger matrix computes there (row i: (A21(i, j) - sum_{k<j} A21(i, k) L(j, k)) / L(j, j), k
/// increasing), so a right-hand side solved against L^T rides along in the same pass.
template <class D>
bool cholesky_in_place(Eigen::MatrixBase<D>& A) noexcept {
  const Eigen::Index n = A.cols();
  for (Eigen::Index j = 0; j < n; ++j) {
    if constexpr (D::RowsAtCompileTime != Eigen::Dynamic) {
      // rows above j of acc mix L with the upper triangle: stored, never read (rows i >= j of
      // acc combine rows i >= j > k of the earlier columns, all in the lower triangle)
      SplitColumn<D::RowsAtCompileTime> acc;
      acc.load(column_data(A, j));
      for (Eigen::Index k = 0; k < j; ++k) acc.add(column_data(A, k), -A(j, k));
      const double d = acc(j);
      if (!(d > 0.0)) return false;
      const double ljj = std::sqrt(d), inv = 1.0 / ljj;
      acc.store(column_data(A, j), inv);
      A(j, j) = ljj;
    } else {
      const Eigen::Index m = A.rows() - j;
      for (Eigen::Index k = 0; k < j; ++k) A.col(j).tail(m) += A.col(k).tail(m) * (-A(j, k));
      const double d = A(j, j);
      if (!(d > 0.0)) return false;
      const double ljj = std::sqrt(d), inv = 1.0 / ljj;
      A(j, j) = ljj;
      A.col(j).tail(m - 1) *= inv;
    }
  }
  return true;
}

/// w = L^-1 w in place, L the lower triangle of `llt` (whitening of an innovation). Column
/// oriented: after w(k) is final, its multiple of column k leaves all later entries at once (a
/// vector operation), so the serial chain is n steps long, not n^2 / 2 dependent multiply-adds;
/// Eigen's vector triangular solve runs its blocked GEMV at these sizes (see product_into()).
template <class DL, class DW>
void forward_substitute(const Eigen::MatrixBase<DL>& llt, Eigen::MatrixBase<DW>& w) noexcept {
  const Eigen::Index n = llt.rows();
  for (Eigen::Index k = 0; k < n; ++k) {
    w(k) /= llt(k, k);
    w.tail(n - k - 1) -= llt.col(k).tail(n - k - 1) * w(k);
  }
}

/// w = L^-T w in place, L the lower triangle of `llt` (the second half of a Cholesky solve;
/// reads the lower triangle only, as forward_substitute()).
template <class DL, class DW>
void back_substitute_transposed(const Eigen::MatrixBase<DL>& llt, Eigen::MatrixBase<DW>& w) noexcept {
  const Eigen::Index n = llt.rows();
  for (Eigen::Index k = n - 1; k >= 0; --k)
    w(k) = (w(k) - llt.col(k).tail(n - k - 1).dot(w.tail(n - k - 1))) / llt(k, k);
}

/// v^T v summed in one fixed order (four interleaved partial sums, (s0 + s1) + (s2 + s3)), the
/// same at fixed and dynamic sizes: Eigen's squaredNorm() reduces fixed- and dynamic-size vectors
/// in different orders, and the last-bit difference of the innovation statistic, through the
/// forced update's inflation factor (augmented_kalman.hpp), moved the fixed and dynamic estimates
/// 1e-8 apart after a state jump of the benchmark data (measured). Four chains, not one: the
/// statistic of 24 rows is otherwise a chain of 24 dependent multiply-adds on the step's path.
template <class D>
EIGEN_ALWAYS_INLINE double sum_of_squares(const Eigen::MatrixBase<D>& v) noexcept {
  // chain c = i % 4 as one 4-wide vector (the same order at fixed and dynamic sizes)
  Eigen::Array4d s = Eigen::Array4d::Zero();
  Eigen::Index i = 0;
  if constexpr (D::SizeAtCompileTime == Eigen::Dynamic || D::SizeAtCompileTime >= 4)  // no 4-segment of a shorter vector
    for (; i + 3 < v.size(); i += 4) s += v.template segment<4>(i).array().square();
  for (int c = 0; i + c < v.size(); ++c) s(c) += v(i + c) * v(i + c);
  return (s(0) + s(1)) + (s(2) + s(3));
}

}  // namespace proprio::detail
