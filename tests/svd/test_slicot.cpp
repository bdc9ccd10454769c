// Eq. 9 against an independent tool: the whole-system mu of Eq. 17 for the Table 1 model
// (5x5, Delta = diag(Delta_I full 5x5, Delta_Lambda = diag of 5 complex scalars)), computed by
// SLICOT AB13MD (Fan-Tits-Doyle upper bound), must equal max_i mu_i of the SISO problems.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <vector>

#include "cdlab/core/fopdt.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/svd/design.hpp"
#include "cdlab/svd/robustness.hpp"
#include "closed_loop.hpp"

extern "C" void ab13md_(const char* fact, const int* n, std::complex<double>* z, const int* ldz,
                        const int* m, const int* nblock, const int* itype, double* x, double* bound,
                        double* d, double* g, int* iwork, double* dwork, const int* ldwork,
                        std::complex<double>* zwork, const int* lzwork, int* info,
                        std::size_t fact_len);

namespace cdlab::svd {
namespace {

double ab13md_bound(Eigen::MatrixXcd z, const std::vector<int>& blocks) {
  const int n = static_cast<int>(z.rows());
  const int m = static_cast<int>(blocks.size());
  std::vector<int> itype(blocks.size(), 2);
  std::vector<double> x(static_cast<std::size_t>(2 * m - 1)), d(n), g(n);
  std::vector<int> iwork(static_cast<std::size_t>(std::max(4 * m - 2, n)));
  const int ldwork = 2 * n * n * m - n * n + 9 * m * m + n * m + 11 * n + 33 * m - 11;
  const int lzwork = 6 * n * n * m + 12 * n * n + 6 * m + 6 * n - 3;
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<std::complex<double>> zwork(static_cast<std::size_t>(lzwork));
  double bound = 0.0;
  int info = 0;
  ab13md_("N", &n, z.data(), &n, &m, blocks.data(), itype.data(), x.data(), &bound, d.data(),
          g.data(), iwork.data(), dwork.data(), &ldwork, zwork.data(), &lzwork, &info, 1);
  EXPECT_EQ(info, 0);
  return bound;
}

TEST(SvdSlicot, FullSystemMuEqualsMaxOfSisoMu) {
  const core::ProcessModel model = test::table1_model();
  const SvdSettings s;
  const SvdDesign design = design_svd(model, s);
  const int n = 5;
  const Eigen::MatrixXd r = core::real_fourier_matrix(n);
  const Eigen::VectorXd gains = model.direction_gains();
  const Eigen::VectorXd radius = model.direction_radius();
  double worst_gap = 0.0, full_peak = 0.0;
  for (double w : {0.01, 0.1, design.directions[1].omega_peak, 0.3, 1.0, 3.0, 10.0}) {
    const std::complex<double> g = core::fopdt_response(w, 1.0, 1.0);
    const std::complex<double> wi = input_weight_response(s.input_weight, w);
    Eigen::VectorXcd lk = Eigen::VectorXcd::Zero(n);
    double siso_max = 0.0;
    for (int i = 0; i < n; ++i) {
      const DirectionDesign& dir = design.directions[static_cast<std::size_t>(i)];
      if (dir.status != DirectionStatus::controlled) continue;
      lk(i) = imc_pid_response(dir.tuning, w);
      siso_max = std::max(siso_max, mu_at({dir.gain, dir.radius, 1.0, 1.0}, dir.tuning, s, w));
    }
    // Eq. 17 with the gain path through g (docs/DESIGN.md §5): inputs [w_I, w_Lambda, u], outputs
    // [z_I, z_Lambda, v]; K = R Lambda_K R^T; M = N11 + N12 K (I - N22 K)^-1 N21.
    const Eigen::MatrixXcd rc = r.cast<std::complex<double>>();
    const Eigen::MatrixXcd pm =
        g * rc * gains.cast<std::complex<double>>().asDiagonal() * rc.transpose();
    const Eigen::MatrixXcd wl = radius.cast<std::complex<double>>().asDiagonal();
    const Eigen::MatrixXcd k = rc * lk.asDiagonal() * rc.transpose();
    const Eigen::MatrixXcd eye = Eigen::MatrixXcd::Identity(n, n);
    Eigen::MatrixXcd n11 = Eigen::MatrixXcd::Zero(2 * n, 2 * n);
    n11.block(n, 0, n, n) = wl * rc.transpose();
    Eigen::MatrixXcd n12(2 * n, n);
    n12.topRows(n) = -wi * eye;
    n12.bottomRows(n) = -wl * rc.transpose();
    Eigen::MatrixXcd n21(n, 2 * n);
    n21.leftCols(n) = pm;
    n21.rightCols(n) = g * rc;
    const Eigen::MatrixXcd n22 = -pm;
    const Eigen::MatrixXcd mfull = n11 + n12 * k * (eye - n22 * k).inverse() * n21;
    const double full = ab13md_bound(mfull, {5, 1, 1, 1, 1, 1});
    std::printf("omega %.4f: AB13MD %.5f, max_i mu_i %.5f\n", w, full, siso_max);
    worst_gap = std::max(worst_gap, std::abs(full - siso_max));
    full_peak = std::max(full_peak, full);
  }
  // For this structure the D-G bound of AB13MD is tight; its optimisation stops near 1e-5.
  EXPECT_LT(worst_gap, 1e-4);
  EXPECT_NEAR(full_peak, design.info.system_mu, 1e-4);
}

}  // namespace
}  // namespace cdlab::svd
