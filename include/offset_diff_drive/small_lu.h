// LU factorisation with partial pivoting for small fixed-size systems (the dynamics' 5x5
// constraint blocks, the limiter's 3x3 torque map). Eigen's PartialPivLU runs its general
// blocked algorithm even at fixed sizes: a 5x5 factored and solved once took 1390 instructions
// against 830 here (callgrind).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <utility>

namespace odd {

template <int N>
class SmallLu {
 public:
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;

  SmallLu() = default;
  explicit SmallLu(const Matrix& a) { compute(a); }

  /// Factors P a = L U (L unit lower triangular), each column's pivot the largest in magnitude
  /// on or below the diagonal. A singular a leaves a zero pivot, and solve then gives non-finite
  /// values (as Eigen's PartialPivLU does).
  void compute(const Matrix& a) {
    for (int i = 0; i < N; ++i) {
      perm_[i] = i;
      for (int j = 0; j < N; ++j) lu_[i][j] = a(i, j);
    }
    for (int k = 0; k < N; ++k) {
      int pivot = k;
      for (int i = k + 1; i < N; ++i) {
        if (std::abs(lu_[i][k]) > std::abs(lu_[pivot][k])) pivot = i;
      }
      if (pivot != k) {
        std::swap(lu_[pivot], lu_[k]);
        std::swap(perm_[pivot], perm_[k]);
      }
      const double inv = inv_[k] = 1.0 / lu_[k][k];
      for (int i = k + 1; i < N; ++i) {
        const double l = lu_[i][k] *= inv;
        for (int j = k + 1; j < N; ++j) lu_[i][j] -= l * lu_[k][j];
      }
    }
  }

  /// x with a x = b.
  Vector solve(const Vector& b) const {
    Vector x;
    for (int i = 0; i < N; ++i) {  // L y = P b
      double s = b[perm_[i]];
      for (int k = 0; k < i; ++k) s -= lu_[i][k] * x[k];
      x[i] = s;
    }
    for (int i = N - 1; i >= 0; --i) {  // U x = y
      double s = x[i];
      for (int k = i + 1; k < N; ++k) s -= lu_[i][k] * x[k];
      x[i] = s * inv_[i];
    }
    return x;
  }

 private:
  double lu_[N][N] = {};  // L below the diagonal, U on and above it, rows in P's order
  double inv_[N] = {};    // 1 / U(i, i): a solve multiplies (a division costs many products)
  int perm_[N] = {};      // row i of P a is row perm_[i] of a
};

}  // namespace odd
