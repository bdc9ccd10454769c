// Structures: hand-written matrices, the regressor identity Phi(u) c = G(c) u, file loading
// (bounded, never quoting the file).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "cdlab/core/structure.hpp"

namespace cdlab::core {
namespace {

Eigen::VectorXd random_vector(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = uni(rng);
  return v;
}

TEST(CoreStructure, CirculantOddMatchesPaperEq4) {
  // n = 5, c = (1, 0.9, 0.7): first row 1, 0.9, 0.7, 0.7, 0.9.
  const Eigen::Vector3d c(1.0, 0.9, 0.7);
  const Eigen::MatrixXd g = CirculantStructure(5, 3).matrix(c);
  Eigen::MatrixXd expected(5, 5);
  expected << 1.0, 0.9, 0.7, 0.7, 0.9,  //
      0.9, 1.0, 0.9, 0.7, 0.7,          //
      0.7, 0.9, 1.0, 0.9, 0.7,          //
      0.7, 0.7, 0.9, 1.0, 0.9,          //
      0.9, 0.7, 0.7, 0.9, 1.0;
  EXPECT_EQ((g - expected).cwiseAbs().maxCoeff(), 0.0);
}

TEST(CoreStructure, CirculantEvenDistanceHalfAppearsOncePerRow) {
  // n = 6, m = 4: the distance-3 parameter sits opposite the diagonal, once per row.
  const Eigen::Vector4d c(4.0, 3.0, 2.0, 1.0);
  const Eigen::MatrixXd g = CirculantStructure(6, 4).matrix(c);
  Eigen::RowVectorXd row0(6);
  row0 << 4.0, 3.0, 2.0, 1.0, 2.0, 3.0;
  EXPECT_EQ((g.row(0) - row0).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(g.sum(), 6.0 * (4.0 + 2 * 3.0 + 2 * 2.0 + 1.0));
  EXPECT_EQ((g - g.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

TEST(CoreStructure, ToeplitzHasNoWrapAround) {
  const Eigen::Vector2d c(2.0, -1.0);
  const Eigen::MatrixXd g = ToeplitzStructure(4, 2).matrix(c);
  Eigen::MatrixXd expected(4, 4);
  expected << 2, -1, 0, 0,  //
      -1, 2, -1, 0,         //
      0, -1, 2, -1,         //
      0, 0, -1, 2;
  EXPECT_EQ((g - expected).cwiseAbs().maxCoeff(), 0.0);
}

TEST(CoreStructure, RegressorReproducesMatrixTimesInput) {
  std::mt19937_64 rng(7);
  struct Case {
    StructureKind kind;
    int n;
    int m;
  };
  const Case cases[] = {{StructureKind::circulant, 5, 3},  {StructureKind::circulant, 6, 4},
                        {StructureKind::circulant, 45, 7}, {StructureKind::circulant, 8, 1},
                        {StructureKind::toeplitz, 7, 3},   {StructureKind::toeplitz, 6, 6},
                        {StructureKind::general, 5, 25},   {StructureKind::general, 3, 0}};
  for (const auto& cs : cases) {
    const auto s = make_structure(cs.kind, cs.n, cs.m);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd c = random_vector(s->parameter_count(), rng);
      const Eigen::VectorXd u = random_vector(cs.n, rng);
      const Eigen::VectorXd lhs = s->regressor(u) * c;
      const Eigen::VectorXd rhs = s->matrix(c) * u;
      EXPECT_LT((lhs - rhs).cwiseAbs().maxCoeff(), 1e-13)
          << to_string(cs.kind) << " n=" << cs.n << " m=" << cs.m;
    }
  }
}

TEST(CoreStructure, RejectsInvalidSizes) {
  EXPECT_THROW(CirculantStructure(5, 4), std::invalid_argument);  // m > n/2+1 = 3
  EXPECT_NO_THROW(CirculantStructure(6, 4));
  EXPECT_THROW(CirculantStructure(6, 0), std::invalid_argument);
  EXPECT_THROW(ToeplitzStructure(4, 5), std::invalid_argument);
  EXPECT_THROW(GeneralStructure(0), std::invalid_argument);
  EXPECT_THROW(make_structure(StructureKind::general, 3, 4), std::invalid_argument);
  EXPECT_THROW(CirculantStructure(5, 3).matrix(Eigen::Vector2d(1, 2)), std::invalid_argument);
}

TEST(CoreStructure, KindNamesRoundTrip) {
  for (auto k : {StructureKind::circulant, StructureKind::toeplitz, StructureKind::general}) {
    EXPECT_EQ(structure_kind_from_string(to_string(k)), k);
  }
  EXPECT_THROW(structure_kind_from_string("banded"), std::invalid_argument);
}

TEST(CoreStructure, GeneralLoadsMatrixFileAndParametersAreRowMajor) {
  const std::string path = ::testing::TempDir() + "cdlab_core_general_matrix.txt";
  {
    std::ofstream out(path);
    out << "# a 3x3 example\n1, 2, 3\n\n4 5 6   # trailing comment\n7,\t8,9\n";
  }
  const Eigen::MatrixXd g = GeneralStructure::load_matrix(path);
  ASSERT_EQ(g.rows(), 3);
  ASSERT_EQ(g.cols(), 3);
  EXPECT_DOUBLE_EQ(g(1, 2), 6.0);
  EXPECT_DOUBLE_EQ(g(2, 0), 7.0);
  const Eigen::VectorXd c = GeneralStructure::parameters_of(g);
  EXPECT_DOUBLE_EQ(c(5), 6.0);  // row 1, column 2 -> index 1*3 + 2
  EXPECT_EQ((GeneralStructure(3).matrix(c) - g).cwiseAbs().maxCoeff(), 0.0);

  {
    std::ofstream out(path);
    out << "1 2\n3 x\n";
  }
  EXPECT_THROW(GeneralStructure::load_matrix(path), std::runtime_error);
  {
    std::ofstream out(path);
    out << "1 2 3\n4 5 6\n";
  }
  EXPECT_THROW(GeneralStructure::load_matrix(path), std::runtime_error);
  {
    std::ofstream out(path);
    out << "1 2\n3\n";
  }
  EXPECT_THROW(GeneralStructure::load_matrix(path), std::runtime_error);
  std::remove(path.c_str());
  EXPECT_THROW(GeneralStructure::load_matrix(path), std::runtime_error);
}

}  // namespace

namespace {

std::string load_error(const std::string& path, std::size_t max_bytes) {
  try {
    (void)GeneralStructure::load_matrix(path, max_bytes);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " loaded";
  return {};
}

}  // namespace

// A matrix file is untrusted: only a regular file below the byte limit is read (a device would
// grow memory without end, a FIFO would block), and no error quotes what the file holds.
TEST(CoreStructure, GeneralLoadMatrixIsBoundedAndQuotesNothing) {
  const std::string dir = ::testing::TempDir() + "cdlab_core_load_" + std::to_string(::getpid());
  ASSERT_EQ(::mkdir(dir.c_str(), 0700), 0);
  const std::string path = dir + "/m.txt";
  const std::string secret = "SECRET-c0ffee";
  for (const std::string& body :
       std::vector<std::string>{secret + "\n", "1 2\n3 " + secret + "\n", "1 2\n" + secret + " 4\n",
                                "1 2\n3 -" + secret + "e5\n"}) {
    std::ofstream(path) << body;
    const std::string what = load_error(path, GeneralStructure::kMaxFileBytes);
    EXPECT_EQ(what.find("SECRET"), std::string::npos) << what;
    EXPECT_NE(what.find(path), std::string::npos) << "names the file: " << what;
  }
  // The limit counts bytes: 8 bytes pass a limit of 8 and fail one of 7.
  std::ofstream(path) << "1 2\n3 4\n";
  EXPECT_EQ(GeneralStructure::load_matrix(path, 8).rows(), 2);
  EXPECT_NE(load_error(path, 7).find("limit"), std::string::npos);
  EXPECT_NE(load_error("/dev/zero", 1 << 20).find("not a regular file"), std::string::npos);
  EXPECT_NE(load_error(dir, 1 << 20).find("not a regular file"), std::string::npos);
  const std::string fifo = dir + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(load_error(fifo, 1 << 20).find("not a regular file"), std::string::npos);
  std::remove(fifo.c_str());
  std::remove(path.c_str());
  ::rmdir(dir.c_str());
}

}  // namespace cdlab::core
