// core::ModalBasis: m = V^T u, e_m = U^T e, u = V m against the dense matrices, the round trip
// V (V^T u) = u on both circulant paths (dense R and FFTW) and for a general model, no
// allocation in the transforms, and the shared length checks of start() and step().
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "alloc_counter.hpp"
#include "cdlab/core/modal_basis.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::core {
namespace {

ProcessModel circulant(int n) {
  ProcessModel m;
  m.structure = StructureKind::circulant;
  m.n = n;
  m.parameters = Eigen::Vector3d(1.0, 0.5, 0.2);
  m.gains = circulant_gain_map(n, 3) * m.parameters;
  m.gain_radius = Eigen::VectorXd::Zero(m.gains.size());
  m.confident.assign(static_cast<std::size_t>(m.gains.size()), true);
  return m;
}

/// A general 6x6 model from the SVD of a seeded random nonsymmetric G: U != V.
ProcessModel general6() {
  std::mt19937_64 gen(2024);
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::MatrixXd g(6, 6);
  for (Eigen::Index i = 0; i < g.size(); ++i) g(i) = nd(gen);
  const PseudoSvd ps = pseudo_svd(g);
  ProcessModel m;
  m.structure = StructureKind::general;
  m.n = 6;
  m.parameters = Eigen::Map<const Eigen::VectorXd>(g.data(), g.size());
  m.gains = ps.gains;
  m.gain_radius = Eigen::VectorXd::Zero(6);
  m.confident.assign(6, true);
  m.u = ps.u;
  m.v = ps.v;
  return m;
}

Eigen::VectorXd random_vector(int n, unsigned seed) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> ud(-1.0, 1.0);
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = ud(gen);
  return x;
}

/// Checks the three transforms against dense U and V, and V (V^T u) = u.
void expect_matches(ModalBasis& b, const Eigen::MatrixXd& u_dense, const Eigen::MatrixXd& v_dense,
                    const std::string& label) {
  const int n = b.size();
  const Eigen::VectorXd x = random_vector(n, 11);
  Eigen::VectorXd m(n), e_m(n), back(n);
  b.to_modal_input(x, m);
  b.to_modal_output(x, e_m);
  b.from_modal_input(m, back);
  EXPECT_LT((m - v_dense.transpose() * x).cwiseAbs().maxCoeff(), 1e-12) << label;
  EXPECT_LT((e_m - u_dense.transpose() * x).cwiseAbs().maxCoeff(), 1e-12) << label;
  EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-12) << label << ": V (V^T u) != u";
  const Eigen::VectorXd modal = random_vector(n, 12);
  b.from_modal_input(modal, back);
  EXPECT_LT((back - v_dense * modal).cwiseAbs().maxCoeff(), 1e-12) << label;
}

TEST(ModalBasis, CirculantRoundTripOnBothPaths) {
  for (const int n : {5, 45, 128}) {
    const Eigen::MatrixXd r = real_fourier_matrix(n);
    ModalBasis by_default(circulant(n));  // FFTW from n = 64 on
    EXPECT_EQ(by_default.size(), n);
    EXPECT_EQ(by_default.structure(), StructureKind::circulant);
    EXPECT_EQ(by_default.uses_fourier_transform(), n >= ModalBasis::default_fourier_min_n) << n;
    expect_matches(by_default, r, r, "default, n = " + std::to_string(n));
    ModalBasis fourier(circulant(n), 1);
    EXPECT_TRUE(fourier.uses_fourier_transform());
    expect_matches(fourier, r, r, "FFTW, n = " + std::to_string(n));
    ModalBasis dense(circulant(n), n + 1);
    EXPECT_FALSE(dense.uses_fourier_transform());
    expect_matches(dense, r, r, "dense R, n = " + std::to_string(n));
  }
}

TEST(ModalBasis, GeneralModelUsesItsOwnDirections) {
  const ProcessModel model = general6();
  ASSERT_GT((model.u - model.v).cwiseAbs().maxCoeff(), 0.1);  // input and output differ
  ModalBasis b(model, 1);  // fourier_min_n does not apply to a general model
  EXPECT_FALSE(b.uses_fourier_transform());
  EXPECT_EQ(b.structure(), StructureKind::general);
  expect_matches(b, model.u, model.v, "general 6x6");
}

TEST(ModalBasis, MovedBasisKeepsWorking) {
  ModalBasis a(circulant(128));
  ModalBasis b = std::move(a);
  const Eigen::MatrixXd r = real_fourier_matrix(128);
  expect_matches(b, r, r, "moved");
  ModalBasis c;
  EXPECT_EQ(c.size(), 0);
  c = std::move(b);
  expect_matches(c, r, r, "move-assigned");
}

TEST(ModalBasis, TransformsDoNotAllocate) {
  if (!cdlab::test::allocation_counting_available()) GTEST_SKIP() << "off under AddressSanitizer";
  {  // the counter sees an Eigen allocation (so the checks below can fail)
    const long before = cdlab::test::allocation_count();
    Eigen::VectorXd probe = Eigen::VectorXd::Random(1000);
    EXPECT_GT(cdlab::test::allocation_count() - before, 0);
    EXPECT_GT(probe.size(), 0);
  }
  struct Case {
    ProcessModel model;
    int fourier_min_n;
  };
  const Case cases[] = {{circulant(5), 64},
                        {circulant(45), 64},
                        {circulant(45), 1},
                        {circulant(128), 64},
                        {general6(), 64}};
  for (const Case& c : cases) {
    ModalBasis b(c.model, c.fourier_min_n);
    const int n = b.size();
    const Eigen::VectorXd x = random_vector(n, 5);
    Eigen::VectorXd m(n), e_m(n), back(n);
    const long before = cdlab::test::allocation_count();
    for (int k = 0; k < 100; ++k) {
      b.to_modal_input(x, m);
      b.to_modal_output(x, e_m);
      b.from_modal_input(m, back);
    }
    EXPECT_EQ(cdlab::test::allocation_count() - before, 0)
        << "n = " << n << ", FFTW " << b.uses_fourier_transform();
    // Blocks of a larger vector (what Eigen::Ref lets a caller pass) do not copy either.
    Eigen::VectorXd big(3 * n);
    big.segment(0, n) = x;
    const long before_blocks = cdlab::test::allocation_count();
    b.to_modal_input(big.segment(0, n), big.segment(n, n));
    b.from_modal_input(big.segment(n, n), big.segment(2 * n, n));
    EXPECT_EQ(cdlab::test::allocation_count() - before_blocks, 0) << "blocks, n = " << n;
    EXPECT_LT((big.segment(2 * n, n) - x).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(ModalBasis, RefusesWhatItCannotUse) {
  ProcessModel bad_u = general6();
  bad_u.u.conservativeResize(6, 5);
  EXPECT_THROW(ModalBasis{bad_u}, std::invalid_argument);
  ProcessModel no_v = general6();
  no_v.v.resize(0, 0);
  EXPECT_THROW(ModalBasis{no_v}, std::invalid_argument);
  ProcessModel none = circulant(5);
  none.n = 0;
  EXPECT_THROW(ModalBasis{none}, std::invalid_argument);
  EXPECT_THROW(ModalBasis(circulant(5), 0), std::invalid_argument);

  ModalBasis b(circulant(5));
  Eigen::VectorXd five(5), four(4);
  five.setOnes();
  four.setOnes();
  EXPECT_THROW(b.to_modal_input(four, five), std::invalid_argument);
  EXPECT_THROW(b.to_modal_output(five, four), std::invalid_argument);
  EXPECT_THROW(b.from_modal_input(four, four), std::invalid_argument);
  ModalBasis empty;
  EXPECT_THROW(empty.to_modal_input(five, five), std::invalid_argument);
}

TEST(ModalBasis, ControllerLengthChecks) {
  try {
    require_length("MyController", "y", 4, 5);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "MyController: y has length 4, expected n = 5");
  }
  EXPECT_NO_THROW(require_length("MyController", "y", 5, 5));

  const Eigen::VectorXd ok = Eigen::VectorXd::Zero(5), short_ = Eigen::VectorXd::Zero(4);
  Eigen::VectorXd out(5), out_short(4);
  const Eigen::VectorX<bool> lim = Eigen::VectorX<bool>::Constant(5, false);
  const Eigen::VectorX<bool> lim_short = Eigen::VectorX<bool>::Constant(4, false);
  EXPECT_NO_THROW(require_step_lengths("C", 5, ok, ok, lim, out));
  auto step_error = [&](const Eigen::VectorXd& y, const Eigen::VectorXd& ua,
                        const Eigen::VectorX<bool>& l, Eigen::VectorXd& u) -> std::string {
    try {
      require_step_lengths("C", 5, y, ua, l, u);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(step_error(short_, ok, lim, out), "C: y has length 4, expected n = 5");
  EXPECT_EQ(step_error(ok, short_, lim, out), "C: u_applied has length 4, expected n = 5");
  EXPECT_EQ(step_error(ok, ok, lim_short, out), "C: limited has length 4, expected n = 5");
  EXPECT_EQ(step_error(ok, ok, lim, out_short), "C: u_next has length 4, expected n = 5");

  EXPECT_NO_THROW(require_start_input("C", 5, ok));
  EXPECT_THROW(require_start_input("C", 5, short_), std::invalid_argument);
  Eigen::VectorXd nan = ok;
  nan(2) = std::numeric_limits<double>::quiet_NaN();
  try {
    require_start_input("C", 5, nan);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "C::start: u_applied has non-finite entries");
  }
}

}  // namespace
}  // namespace cdlab::core
