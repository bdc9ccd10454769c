#pragma once
// In-place Cholesky factorisation H = L L^T of a symmetric positive definite matrix that never
// touches the heap, for the QPF's per-scan Newton steps.
//
// Why not Eigen::LLT: its blocked path hands panel products of up to 128 x (n - k) to the
// general matrix product, whose packing buffers exceed Eigen's stack limit (128 KiB) for
// n of a few hundred and then come from malloc on every factorisation. Here the same
// right-looking blocked algorithm runs on 64-wide panels and 128 x 128 tiles, so every packed
// buffer (at most 64 x 128 doubles = 64 KiB) stays on the stack. Cost n^3/3 flops as LLT.

#include <Eigen/Dense>

namespace cdlab::qpf {

/// Overwrites the lower triangle of `m` (square) with L; reads only the lower triangle; the
/// strict upper triangle is left with unspecified values. Returns false (and leaves `m`
/// partly overwritten) when a pivot is not positive or not finite.
bool cholesky_in_place(Eigen::MatrixXd& m);

/// Solves L L^T x = b in place with the factor from cholesky_in_place (no allocation).
void cholesky_solve_in_place(const Eigen::MatrixXd& factor, Eigen::VectorXd& b);

}  // namespace cdlab::qpf
