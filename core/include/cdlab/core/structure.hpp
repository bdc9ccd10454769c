#pragma once
// Steady-state interaction structures of CD processes (docs/DESIGN.md §3, paper Eq. 4).
//
// A structure maps a parameter vector c (m entries, dimensionless gain per unit actuator move)
// to the n x n interaction matrix G = P(0) and is linear in c: for any input u,
//     G(c) u = Phi(u) c,
// where Phi(u) is the n x m regressor least squares needs (docs/DESIGN.md §4).

#include <Eigen/Dense>
#include <cstddef>
#include <memory>
#include <string>

namespace cdlab::core {

enum class StructureKind { circulant, toeplitz, general };

std::string to_string(StructureKind kind);
/// Parses "circulant", "toeplitz" or "general"; throws std::invalid_argument naming the value.
StructureKind structure_kind_from_string(const std::string& name);

class Structure {
 public:
  virtual ~Structure() = default;
  virtual StructureKind kind() const = 0;
  /// Number of actuators = number of measurement points.
  virtual int size() const = 0;
  /// Number of parameters m.
  virtual int parameter_count() const = 0;
  /// G = P(0) for the parameters c (length parameter_count()).
  virtual Eigen::MatrixXd matrix(const Eigen::VectorXd& c) const = 0;
  /// Phi(u), n x m, with G(c) u = Phi(u) c for every c.
  virtual Eigen::MatrixXd regressor(const Eigen::VectorXd& u) const = 0;
};

/// Circulant symmetric (circular die, paper Eq. 4): G_ij = c_{dist(i,j)+1} with
/// dist(i,j) = min(|i-j|, n-|i-j|), zero when dist >= m. Requires 1 <= m <= n/2 + 1.
class CirculantStructure final : public Structure {
 public:
  CirculantStructure(int n, int m);
  StructureKind kind() const override { return StructureKind::circulant; }
  int size() const override { return n_; }
  int parameter_count() const override { return m_; }
  Eigen::MatrixXd matrix(const Eigen::VectorXd& c) const override;
  Eigen::MatrixXd regressor(const Eigen::VectorXd& u) const override;

 private:
  int n_;
  int m_;
};

/// Toeplitz symmetric banded (flat web with edges): G_ij = c_{|i-j|+1}, zero when |i-j| >= m,
/// no wrap-around. Requires 1 <= m <= n.
class ToeplitzStructure final : public Structure {
 public:
  ToeplitzStructure(int n, int m);
  StructureKind kind() const override { return StructureKind::toeplitz; }
  int size() const override { return n_; }
  int parameter_count() const override { return m_; }
  Eigen::MatrixXd matrix(const Eigen::VectorXd& c) const override;
  Eigen::MatrixXd regressor(const Eigen::VectorXd& u) const override;

 private:
  int n_;
  int m_;
};

/// A general n x n matrix; its parameters are the n*n entries in row-major order, so
/// c = vec_row(G). Loaded from a whitespace/comma separated text file, one row per line.
class GeneralStructure final : public Structure {
 public:
  explicit GeneralStructure(int n);
  StructureKind kind() const override { return StructureKind::general; }
  int size() const override { return n_; }
  int parameter_count() const override { return n_ * n_; }
  Eigen::MatrixXd matrix(const Eigen::VectorXd& c) const override;
  Eigen::MatrixXd regressor(const Eigen::VectorXd& u) const override;
  /// Largest matrix file load_matrix reads by default: a 2000 x 2000 matrix with 16 digits
  /// per entry fits.
  static constexpr std::size_t kMaxFileBytes = std::size_t{96} << 20;
  /// Reads a square matrix from a regular file of at most max_bytes (checked before reading:
  /// a device, FIFO or directory is refused without blocking). Throws std::runtime_error
  /// naming the file, line, entry and problem; the message never quotes the file's contents.
  static Eigen::MatrixXd load_matrix(const std::string& path,
                                     std::size_t max_bytes = kMaxFileBytes);
  /// Row-major parameters of a matrix.
  static Eigen::VectorXd parameters_of(const Eigen::MatrixXd& g);

 private:
  int n_;
};

/// Factory; throws std::invalid_argument for an invalid (n, m) naming the values.
std::unique_ptr<Structure> make_structure(StructureKind kind, int n, int m);

}  // namespace cdlab::core
