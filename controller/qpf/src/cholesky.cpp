#include "cdlab/qpf/cholesky.hpp"

#include <algorithm>
#include <cmath>

namespace cdlab::qpf {

namespace {

constexpr Eigen::Index kPanel = 64;  // columns factored per block step
constexpr Eigen::Index kTile = 128;  // rows/columns of one trailing-update product

bool unblocked(Eigen::Block<Eigen::MatrixXd> a) {
  const Eigen::Index b = a.rows();
  for (Eigen::Index j = 0; j < b; ++j) {
    const double d = a(j, j) - a.row(j).head(j).squaredNorm();
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double l = std::sqrt(d);
    a(j, j) = l;
    const Eigen::Index below = b - j - 1;
    if (below > 0) {
      a.col(j).tail(below).noalias() -= a.block(j + 1, 0, below, j) * a.row(j).head(j).transpose();
      a.col(j).tail(below) /= l;
    }
  }
  return true;
}

}  // namespace

bool cholesky_in_place(Eigen::MatrixXd& m) {
  const Eigen::Index n = m.rows();
  for (Eigen::Index k = 0; k < n; k += kPanel) {
    const Eigen::Index b = std::min(kPanel, n - k);
    const Eigen::Index rest = n - k - b;
    if (!unblocked(m.block(k, k, b, b))) return false;
    if (rest == 0) break;
    const auto l11 = m.block(k, k, b, b);
    // A21 <- A21 L11^{-T}, in row chunks so each triangular solve packs small buffers.
    for (Eigen::Index i = 0; i < rest; i += kTile) {
      const Eigen::Index ti = std::min(kTile, rest - i);
      auto chunk = m.block(k + b + i, k, ti, b);
      l11.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(chunk);
    }
    // A22 <- A22 - A21 A21^T on the lower tiles.
    const auto a21 = m.block(k + b, k, rest, b);
    for (Eigen::Index j = 0; j < rest; j += kTile) {
      const Eigen::Index tj = std::min(kTile, rest - j);
      for (Eigen::Index i = j; i < rest; i += kTile) {
        const Eigen::Index ti = std::min(kTile, rest - i);
        m.block(k + b + i, k + b + j, ti, tj).noalias() -=
            a21.middleRows(i, ti) * a21.middleRows(j, tj).transpose();
      }
    }
  }
  return true;
}

void cholesky_solve_in_place(const Eigen::MatrixXd& factor, Eigen::VectorXd& b) {
  factor.triangularView<Eigen::Lower>().solveInPlace(b);
  factor.triangularView<Eigen::Lower>().transpose().solveInPlace(b);
}

}  // namespace cdlab::qpf
