#include "cdlab/core/structure.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace cdlab::core {

namespace {

int circular_distance(int i, int j, int n) {
  const int d = std::abs(i - j);
  return d < n - d ? d : n - d;
}

void check_length(const Eigen::VectorXd& v, int expected, const char* what) {
  if (v.size() != expected) {
    throw std::invalid_argument(std::string(what) + ": length " + std::to_string(v.size()) +
                                ", expected " + std::to_string(expected));
  }
}

}  // namespace

std::string to_string(StructureKind kind) {
  switch (kind) {
    case StructureKind::circulant:
      return "circulant";
    case StructureKind::toeplitz:
      return "toeplitz";
    case StructureKind::general:
      return "general";
  }
  return "unknown";
}

StructureKind structure_kind_from_string(const std::string& name) {
  if (name == "circulant") return StructureKind::circulant;
  if (name == "toeplitz") return StructureKind::toeplitz;
  if (name == "general") return StructureKind::general;
  throw std::invalid_argument("structure: unknown kind '" + name +
                              "' (expected circulant, toeplitz or general)");
}

// ---------------------------------------------------------------- circulant

CirculantStructure::CirculantStructure(int n, int m) : n_(n), m_(m) {
  if (n < 1) throw std::invalid_argument("circulant structure: n = " + std::to_string(n) + " < 1");
  if (m < 1 || m > n / 2 + 1) {
    throw std::invalid_argument("circulant structure: m = " + std::to_string(m) +
                                " outside 1..n/2+1 = " + std::to_string(n / 2 + 1) +
                                " for n = " + std::to_string(n));
  }
}

Eigen::MatrixXd CirculantStructure::matrix(const Eigen::VectorXd& c) const {
  check_length(c, m_, "circulant structure parameters c");
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n_, n_);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      const int d = circular_distance(i, j, n_);
      if (d < m_) g(i, j) = c(d);
    }
  }
  return g;
}

Eigen::MatrixXd CirculantStructure::regressor(const Eigen::VectorXd& u) const {
  check_length(u, n_, "circulant structure regressor input u");
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(n_, m_);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      const int d = circular_distance(i, j, n_);
      if (d < m_) phi(i, d) += u(j);
    }
  }
  return phi;
}

// ---------------------------------------------------------------- toeplitz

ToeplitzStructure::ToeplitzStructure(int n, int m) : n_(n), m_(m) {
  if (n < 1) throw std::invalid_argument("toeplitz structure: n = " + std::to_string(n) + " < 1");
  if (m < 1 || m > n) {
    throw std::invalid_argument("toeplitz structure: m = " + std::to_string(m) +
                                " outside 1..n = " + std::to_string(n));
  }
}

Eigen::MatrixXd ToeplitzStructure::matrix(const Eigen::VectorXd& c) const {
  check_length(c, m_, "toeplitz structure parameters c");
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n_, n_);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      const int d = std::abs(i - j);
      if (d < m_) g(i, j) = c(d);
    }
  }
  return g;
}

Eigen::MatrixXd ToeplitzStructure::regressor(const Eigen::VectorXd& u) const {
  check_length(u, n_, "toeplitz structure regressor input u");
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(n_, m_);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      const int d = std::abs(i - j);
      if (d < m_) phi(i, d) += u(j);
    }
  }
  return phi;
}

// ---------------------------------------------------------------- general

GeneralStructure::GeneralStructure(int n) : n_(n) {
  if (n < 1) throw std::invalid_argument("general structure: n = " + std::to_string(n) + " < 1");
}

Eigen::MatrixXd GeneralStructure::matrix(const Eigen::VectorXd& c) const {
  check_length(c, n_ * n_, "general structure parameters c");
  Eigen::MatrixXd g(n_, n_);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) g(i, j) = c(i * n_ + j);
  }
  return g;
}

Eigen::MatrixXd GeneralStructure::regressor(const Eigen::VectorXd& u) const {
  check_length(u, n_, "general structure regressor input u");
  // (G u)_i = sum_j c_{i n + j} u_j: row i of Phi holds u in the block of row i's parameters.
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(n_, n_ * n_);
  for (int i = 0; i < n_; ++i) phi.block(i, i * n_, 1, n_) = u.transpose();
  return phi;
}

namespace {

// The file's bytes, read only after the opened file is known to be a regular file below the
// limit: a device (/dev/zero) would grow memory forever and a FIFO would block. The checks run
// on the opened descriptor (fstat), so a path swapped after a check cannot slip through, and
// O_NONBLOCK keeps the open itself from blocking on a FIFO.
std::string read_bounded(const std::string& path, std::size_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0)
    throw std::runtime_error("general structure: cannot open '" + path +
                             "': " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw std::runtime_error("general structure: cannot stat '" + path + "'");
  if (!S_ISREG(st.st_mode))
    throw std::runtime_error("general structure: '" + path +
                             "' is not a regular file (a directory, device or FIFO)");
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes)
    throw std::runtime_error("general structure: '" + path + "' has " + std::to_string(st.st_size) +
                             " bytes, more than the limit of " + std::to_string(max_bytes));
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw std::runtime_error("general structure: cannot read '" + path + "'");
    if (got == 0) break;
    // The file may grow after fstat: the bound holds for what is read, not what was seen.
    if (bytes.size() + static_cast<std::size_t>(got) > max_bytes)
      throw std::runtime_error("general structure: '" + path + "' grew beyond the limit of " +
                               std::to_string(max_bytes) + " bytes while being read");
    bytes.append(buf, static_cast<std::size_t>(got));
  }
  return bytes;
}

}  // namespace

// Error texts name the file, line and entry but never quote the file's contents: the path may
// come from a scenario someone else wrote, and a message must not turn cdlab into a reader of
// files it was never meant to show.
Eigen::MatrixXd GeneralStructure::load_matrix(const std::string& path, std::size_t max_bytes) {
  std::istringstream in(read_bounded(path, max_bytes));
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    for (char& ch : line) {
      if (ch == ',' || ch == ';' || ch == '\t' || ch == '\r') ch = ' ';
    }
    std::istringstream ss(line);
    std::vector<double> row;
    std::string token;
    while (ss >> token) {
      const std::string where = "general structure: " + path + ":" + std::to_string(line_no) +
                                ": entry " + std::to_string(row.size() + 1);
      char* end = nullptr;
      const double value = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0')
        throw std::runtime_error(where + " is not a number");
      if (!std::isfinite(value)) throw std::runtime_error(where + " is not finite");
      row.push_back(value);
    }
    if (row.empty()) continue;
    if (!rows.empty() && row.size() != rows.front().size()) {
      throw std::runtime_error("general structure: " + path + ":" + std::to_string(line_no) +
                               ": row has " + std::to_string(row.size()) +
                               " entries, previous rows " + std::to_string(rows.front().size()));
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw std::runtime_error("general structure: " + path + ": no matrix rows");
  if (rows.size() != rows.front().size()) {
    throw std::runtime_error("general structure: " + path + ": matrix is " +
                             std::to_string(rows.size()) + " x " +
                             std::to_string(rows.front().size()) + ", not square");
  }
  const int n = static_cast<int>(rows.size());
  Eigen::MatrixXd g(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) g(i, j) = rows[static_cast<size_t>(i)][static_cast<size_t>(j)];
  }
  return g;
}

Eigen::VectorXd GeneralStructure::parameters_of(const Eigen::MatrixXd& g) {
  if (g.rows() != g.cols()) {
    throw std::invalid_argument("general structure: matrix is " + std::to_string(g.rows()) + " x " +
                                std::to_string(g.cols()) + ", not square");
  }
  const auto n = g.rows();
  Eigen::VectorXd c(n * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) c(i * n + j) = g(i, j);
  }
  return c;
}

std::unique_ptr<Structure> make_structure(StructureKind kind, int n, int m) {
  switch (kind) {
    case StructureKind::circulant:
      return std::make_unique<CirculantStructure>(n, m);
    case StructureKind::toeplitz:
      return std::make_unique<ToeplitzStructure>(n, m);
    case StructureKind::general:
      // m is implied (n*n); 0 is accepted as "implied" too.
      if (m != 0 && m != n * n) {
        throw std::invalid_argument("general structure: m = " + std::to_string(m) +
                                    " must be n*n = " + std::to_string(n * n) + " (or 0)");
      }
      return std::make_unique<GeneralStructure>(n);
  }
  throw std::invalid_argument("make_structure: unknown structure kind");
}

}  // namespace cdlab::core
