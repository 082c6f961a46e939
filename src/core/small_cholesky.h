// Cholesky factorisation and solves for small fixed-size SPD systems (the 8x8 mass matrix and
// the 5x5 Schur complement). Eigen's LLT sends matrix right-hand sides through its blocked
// large-matrix path, which costs more than the arithmetic at these sizes.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace odd {

template <int N>
class SmallCholesky {
 public:
  using Matrix = Eigen::Matrix<double, N, N>;

  /// Factors a = L L^T. Returns false if a is not (numerically) positive definite.
  bool compute(const Matrix& a) {
    for (int j = 0; j < N; ++j) {
      double d = a(j, j);
      for (int k = 0; k < j; ++k) d -= l_[j][k] * l_[j][k];
      if (!(d > 0.0)) return false;
      l_[j][j] = std::sqrt(d);
      const double inv = 1.0 / l_[j][j];
      inv_[j] = inv;
      for (int i = j + 1; i < N; ++i) {
        double s = a(i, j);
        for (int k = 0; k < j; ++k) s -= l_[i][k] * l_[j][k];
        l_[i][j] = s * inv;
      }
    }
    return true;
  }

  /// b <- L^-1 b for K right-hand sides.
  template <int K>
  void forwardInPlace(Eigen::Matrix<double, N, K>& b) const {
    for (int c = 0; c < K; ++c) {
      for (int i = 0; i < N; ++i) {
        double s = b(i, c);
        for (int k = 0; k < i; ++k) s -= l_[i][k] * b(k, c);
        b(i, c) = s * inv_[i];
      }
    }
  }

  /// b <- L^-T b for K right-hand sides.
  template <int K>
  void backwardInPlace(Eigen::Matrix<double, N, K>& b) const {
    for (int c = 0; c < K; ++c) {
      for (int i = N - 1; i >= 0; --i) {
        double s = b(i, c);
        for (int k = i + 1; k < N; ++k) s -= l_[k][i] * b(k, c);
        b(i, c) = s * inv_[i];
      }
    }
  }

  /// Solves a x = b in place for K right-hand sides.
  template <int K>
  void solveInPlace(Eigen::Matrix<double, N, K>& b) const {
    forwardInPlace(b);
    backwardInPlace(b);
  }

  template <int K>
  Eigen::Matrix<double, N, K> solve(Eigen::Matrix<double, N, K> b) const {
    solveInPlace(b);
    return b;
  }

 private:
  double l_[N][N] = {};
  double inv_[N] = {};  // 1 / L(i, i)
};

}  // namespace odd
