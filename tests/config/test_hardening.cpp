// Scenario validation as a security boundary (docs/DESIGN.md §7 "Limits", "Names", "Matrix
// files"): every refused value names its key; integers never wrap; sizes are bounded; a
// matrix file is read only by the process that loaded the scenario from disk, only when it is
// a regular file below the limit, and no error quotes it; names are restricted to a safe set;
// the text sent to components carries the matrix inline, bit for bit.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"

using namespace cdlab::config;
namespace fs = std::filesystem;

namespace {

const std::string kSecret = "TOPSECRET-4f1c9";

std::string circulant(const std::string& plant_extra = "", const std::string& rest = "") {
  return "[scenario]\nname = \"t\"\n[plant]\nn = 5\nparameters = [1.0, 0.9, 0.7]\n" + plant_extra +
         rest + "[[arms]]\ncontroller = \"svd\"\n";
}

/// The key of the ScenarioError `text` raises (empty and a test failure when it parses).
std::string error_key(const std::string& text, std::string* what = nullptr,
                      FileAccess files = FileAccess::none, const std::string& origin = "t.toml") {
  try {
    parse_scenario(text, origin, files);
  } catch (const ScenarioError& e) {
    if (what != nullptr) *what = e.what();
    return e.key();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("cdlab-hardening-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return path / name;
  }
};

/// A general-structure scenario whose matrix is `matrix_line` (a TOML key = value line).
std::string general(int n, const std::string& matrix_line, const std::string& extra = "") {
  std::ostringstream s;
  s << "[scenario]\nname = \"g\"\n[plant]\nn = " << n << "\nstructure = \"general\"\n"
    << matrix_line << "\n[identification]\ntests = " << n << "\nactuators_per_test = [";
  for (int i = 0; i < n; ++i) s << (i ? ", " : "") << "[" << i << "]";
  s << "]\n" << extra << "[[arms]]\ncontroller = \"svd\"\n";
  return s.str();
}

/// An n x n identity matrix as a TOML array of arrays.
std::string identity(int n) {
  std::string m = "[";
  for (int i = 0; i < n; ++i) {
    m += i ? ", [" : "[";
    for (int j = 0; j < n; ++j) m += std::string(j ? ", " : "") + (i == j ? "1.0" : "0.0");
    m += "]";
  }
  return m + "]";
}

/// load_scenario on a scenario file in `dir` whose plant.matrix_file is `file`.
std::string file_error(const TempDir& dir, const std::string& file, int n = 3) {
  const fs::path scen = dir.write("s.toml", general(n, "matrix_file = \"" + file + "\""));
  try {
    (void)load_scenario(scen.string());
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "plant.matrix_file") << e.what();
    return e.what();
  }
  ADD_FAILURE() << "matrix_file " << file << " accepted";
  return {};
}

}  // namespace

TEST(ConfigHardening, IntegersOutOfRangeAreRefusedNotWrapped) {
  std::string what;
  // 2^32 + 5 would become 5 through an int.
  EXPECT_EQ(error_key(circulant("", "[identification]\ntests = 4294967301\n"), &what),
            "identification.tests");
  EXPECT_NE(what.find("4294967301"), std::string::npos) << what;
  EXPECT_EQ(error_key(circulant("", "[identification]\ntests = 1001\n")), "identification.tests");
  EXPECT_EQ(error_key(circulant("", "[identification]\nscans_per_test = 4294967297\n")),
            "identification.scans_per_test");
  EXPECT_EQ(error_key(circulant("", "[identification]\nscans_per_test = 0\n")),
            "identification.scans_per_test");
  EXPECT_EQ(error_key(circulant("", "[controllers.svd]\nstrength = 4294967306\n")),
            "controllers.svd.strength");
  EXPECT_EQ(error_key(circulant("", "[run]\nseed = -1\n")), "run.seed");
  const std::string n_big =
      "[scenario]\nname = \"t\"\n[plant]\nn = 4294967301\nparameters = [1.0]\n"
      "[[arms]]\ncontroller = \"svd\"\n";
  EXPECT_EQ(error_key(n_big, &what), "plant.n");
  EXPECT_NE(what.find("4294967301"), std::string::npos) << what;
  // The largest accepted values are accepted.
  EXPECT_NO_THROW(parse_scenario(circulant("", "[run]\nseed = 9223372036854775807\n"), "t"));
  EXPECT_EQ(
      parse_scenario(circulant("", "[identification]\ntests = 1000\n"), "t").identification.tests,
      1000);
}

TEST(ConfigHardening, SizesAndHorizonsAreBounded) {
  const auto with_n = [](long long n, const std::string& extra = "") {
    return "[scenario]\nname = \"t\"\n[plant]\nn = " + std::to_string(n) +
           "\nparameters = [1.0, 0.5]\n" + extra + "[[arms]]\ncontroller = \"svd\"\n";
  };
  EXPECT_EQ(error_key(with_n(100000)), "plant.n");
  EXPECT_EQ(error_key(with_n(limits::kMaxLanes + 1)), "plant.n");
  EXPECT_EQ(error_key(with_n(1)), "plant.n");
  // A 1000-lane plant with the default run is well inside every limit.
  EXPECT_EQ(parse_scenario(with_n(1000), "t").plant.n, 1000);
  EXPECT_EQ(parse_scenario(with_n(limits::kMaxLanes), "t").plant.n, limits::kMaxLanes);

  // theta = 1e6 is 10^7 samples of delay; n x delay is bounded too.
  EXPECT_EQ(error_key(circulant("theta = 1e6\n")), "plant.theta");
  EXPECT_EQ(error_key(with_n(2000, "theta = 2000.0\n")), "plant.theta");
  EXPECT_NO_THROW(parse_scenario(circulant("theta = 100.0\n"), "t"));
  // A huge tau makes the default bump wait theta + 8 tau huge.
  EXPECT_EQ(error_key(circulant("tau = 1e7\n")), "plant.tau");
  EXPECT_EQ(error_key(circulant("", "[identification]\nwait = 1e7\n")), "identification.wait");
  // Samples per arm: too many, none, a settle window shorter than a sample.
  EXPECT_EQ(error_key(circulant("", "[run]\nduration = 1e9\n")), "run.duration");
  EXPECT_EQ(error_key(circulant("", "[run]\nduration = 0.01\nsettle_window = 0.01\n")),
            "run.duration");
  EXPECT_EQ(error_key(circulant("", "[run]\nsettle_window = 0.01\n")), "run.settle_window");
  // Recorded values: arms x kept samples (at most kKeptSeriesSamples) x n.
  EXPECT_NO_THROW(parse_scenario(with_n(1000, "[run]\nduration = 100000.0\n"), "t"));
  const std::string two_arms = "[[arms]]\nname = \"b\"\ncontroller = \"svd\"\n";
  EXPECT_EQ(error_key(with_n(2000, "[run]\nduration = 6000.0\n") + two_arms), "arms");
  EXPECT_NO_THROW(parse_scenario(with_n(2000, "[run]\nduration = 60.0\n") + two_arms, "t"));
  // Least squares: parameters and regressor.
  EXPECT_EQ(error_key(general(50, "matrix = " + identity(50))), "plant.n");
  EXPECT_NO_THROW(parse_scenario(general(44, "matrix = " + identity(44)), "t"));
  std::string toeplitz =
      "[scenario]\nname = \"t\"\n[plant]\nn = 1000\nstructure = \"toeplitz\"\n"
      "parameters = [";
  for (int i = 0; i < 1000; ++i) toeplitz += (i ? ", " : "") + std::string("0.001");
  toeplitz += "]\n";
  EXPECT_NO_THROW(parse_scenario(toeplitz + "[[arms]]\ncontroller = \"svd\"\n", "t"));
  EXPECT_EQ(error_key(toeplitz + "[identification]\ntests = 50\n[[arms]]\ncontroller = \"svd\"\n"),
            "identification.tests");
  // Counts of tables.
  std::string arms = "[scenario]\nname = \"t\"\n[plant]\nn = 5\nparameters = [1.0]\n";
  for (std::size_t i = 0; i <= limits::kMaxArms; ++i)
    arms += "[[arms]]\nname = \"a" + std::to_string(i) + "\"\ncontroller = \"svd\"\n";
  EXPECT_EQ(error_key(arms), "arms");
  // The text itself.
  std::string what;
  EXPECT_EQ(error_key(std::string(limits::kMaxTextBytes + 1, ' '), &what), "t.toml");
  EXPECT_NE(what.find("limit"), std::string::npos) << what;
}

TEST(ConfigHardening, MeaninglessSigmaIsRefused) {
  std::string what;
  // Bump identification puts 95% intervals on the gains, which scale with the noise.
  EXPECT_EQ(error_key(circulant("noise_variance = 0.0\n"), &what), "plant.noise_variance");
  EXPECT_EQ(error_key(circulant("noise_variance = 0.0\n",
                                "[identification]\nestimate_variance = true\n")),
            "plant.noise_variance");
  // A given model needs no noise to be identified.
  const std::string given =
      "[identification]\nmode = \"given\"\nparameters = [1.0, 0.9, 0.7]\n"
      "gain_radius = [0.1, 0.1, 0.1]\n";
  EXPECT_NO_THROW(parse_scenario(circulant("noise_variance = 0.0\n", given), "t"));
  // A disturbance of zero size (sigma_initial = 0) is no disturbance: kind = "none" says so.
  EXPECT_EQ(error_key(circulant("", "[disturbance]\nrho = 0.8\nsigma = 0.0\n")),
            "disturbance.sigma");
  EXPECT_EQ(error_key(circulant("", "[disturbance]\nkind = \"flat-ar1\"\nsigma = 0.0\n")),
            "disturbance.sigma");
  EXPECT_NO_THROW(
      parse_scenario(circulant("", "[disturbance]\nkind = \"none\"\nsigma = 0.0\n"), "t"));
}

TEST(ConfigHardening, ScheduledSwapsLandInsideTheArm) {
  const auto swaps = [](const std::string& list) {
    return "[scenario]\nname = \"t\"\n[plant]\nn = 5\nparameters = [1.0]\n[run]\nduration = "
           "60.0\n[[arms]]\ncontroller = \"svd\"\nswaps = [" +
           list + "]\n";
  };
  // 59.97 / 0.1 rounds to 600: the arm's samples are 0..599.
  EXPECT_EQ(error_key(swaps("{ at = 59.97, to = \"qpf\" }")), "arms[0].swaps[0].at");
  // 0.04 / 0.1 rounds to 0, where the arm's own controller starts.
  EXPECT_EQ(error_key(swaps("{ at = 0.04, to = \"qpf\" }")), "arms[0].swaps[0].at");
  // Two swaps on one sample.
  EXPECT_EQ(error_key(swaps("{ at = 30.0, to = \"qpf\" }, { at = 30.02, to = \"svd\" }")),
            "arms[0].swaps[1].at");
  const Scenario ok = parse_scenario(swaps("{ at = 59.9, to = \"qpf\" }"), "t");
  EXPECT_EQ(swap_sample(ok, ok.run.arms[0].swaps[0]), 599);
  EXPECT_EQ(arm_samples(ok), 600);
}

TEST(ConfigHardening, NamesAreRestrictedToASafeSet) {
  const auto named = [](const std::string& scenario, const std::string& arm,
                        const std::string& cs = "CS-1") {
    return "[scenario]\nname = " + scenario +
           "\n[plant]\nn = 5\nparameters = [1.0]\n[constraint_sets." + cs +
           "]\nu_min = -1.0\nu_max = 1.0\nbend_limit = 2.0\n[identification]\nconstraint_set = " +
           (cs.front() == '"' ? cs : "\"" + cs + "\"") + "\n[[arms]]\nname = " + arm +
           "\ncontroller = \"svd\"\nconstraint_set = " +
           (cs.front() == '"' ? cs : "\"" + cs + "\"") + "\n";
  };
  EXPECT_NO_THROW(parse_scenario(named("\"paper-5x5\"", "\"qpf_cs1.v2\""), "t"));
  for (const std::string bad :
       {R"("a b")", R"("../x")", R"("x'y")", R"("x\"y")", R"("a\nb")", R"(".hidden")", R"("")",
        R"("-rf")", R"("a/b")", R"n("a$(id)")n", R"("ü")"}) {
    std::string what;
    EXPECT_EQ(error_key(named(bad, "\"ok\""), &what), "scenario.name") << bad;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
    EXPECT_EQ(error_key(named("\"ok\"", bad)), "arms[0].name") << bad;
  }
  EXPECT_EQ(error_key(named("\"ok\"", "\"" + std::string(65, 'a') + "\"")), "arms[0].name");
  EXPECT_EQ(error_key(named("\"ok\"", "\"ok\"", "\"c s\"")), "constraint_sets");
  EXPECT_EQ(error_key(named("\"ok\"", "\"ok\"", "\"c'1\"")), "constraint_sets");
  // The identification phase's name is taken.
  EXPECT_EQ(error_key(named("\"ok\"", "\"identification\"")), "arms[0].name");
}

TEST(ConfigHardening, MatrixFileOverDdsIsRefusedWithoutTouchingTheFilesystem) {
  TempDir dir;
  const fs::path secret = dir.write("secret.txt", kSecret + "\n");
  std::string with_file, without_file;
  // The same message whether the file exists or not: nothing was looked up.
  EXPECT_EQ(error_key(general(3, "matrix_file = \"" + secret.string() + "\""), &with_file),
            "plant.matrix_file");
  EXPECT_EQ(error_key(general(3, "matrix_file = \"" + (dir.path / "none").string() + "\""),
                      &without_file),
            "plant.matrix_file");
  EXPECT_EQ(with_file, without_file);
  EXPECT_NE(with_file.find("over DDS"), std::string::npos) << with_file;
  EXPECT_EQ(with_file.find(kSecret), std::string::npos);
  // A FIFO would block a reader: the parse returns at once.
  const fs::path fifo = dir.path / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(error_key(general(3, "matrix_file = \"" + fifo.string() + "\"")), "plant.matrix_file");
}

TEST(ConfigHardening, MatrixFileMustBeABoundedRegularFile) {
  TempDir dir;
  std::string what;
  what = file_error(dir, "/dev/zero");  // a device: read forever, memory growing
  EXPECT_NE(what.find("not a regular file"), std::string::npos) << what;
  const fs::path fifo = dir.path / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  what = file_error(dir, fifo.string());  // would block at open
  EXPECT_NE(what.find("not a regular file"), std::string::npos) << what;
  fs::create_directories(dir.path / "sub");
  what = file_error(dir, "sub");  // a directory, relative to the scenario
  EXPECT_NE(what.find("not a regular file"), std::string::npos) << what;
  // Sparse: the size is what counts, nothing is written.
  const fs::path big = dir.path / "big.txt";
  { std::ofstream(big) << "1 0 0\n"; }
  fs::resize_file(big, cdlab::core::GeneralStructure::kMaxFileBytes + 1);
  what = file_error(dir, big.string());
  EXPECT_NE(what.find("limit"), std::string::npos) << what;
  what = file_error(dir, "missing.txt");
  EXPECT_NE(what.find("cannot open"), std::string::npos) << what;
}

TEST(ConfigHardening, NoErrorQuotesTheMatrixFile) {
  TempDir dir;
  // A secret first line (the /etc/shadow case), a secret entry in a row, a secret row that
  // makes the matrix the wrong shape, the right shape with the wrong n.
  for (const std::string& body : std::vector<std::string>{
           kSecret + ":$6$salt$hash:19000:0:99999:7:::\n", "1 0 0\n0 1 " + kSecret + "\n0 0 1\n",
           "1 0 0\n0 1 0\n0 0 1\n" + kSecret + " 2\n",
           "1e999 0 0\n0 1 0\n0 0 1 # " + kSecret + "\n", "1 0\n0 1\n# " + kSecret + "\n"}) {
    dir.write("m.txt", body);
    const std::string what = file_error(dir, "m.txt");
    EXPECT_EQ(what.find(kSecret), std::string::npos) << what;
    EXPECT_EQ(what.find("salt"), std::string::npos) << what;
    EXPECT_EQ(what.find("1e999"), std::string::npos) << what;
  }
}

TEST(ConfigHardening, InlineMatrixRoundTripsBitForBit) {
  TempDir dir;
  // Values whose shortest decimal form is not what a 6-digit printer writes.
  const double g[3][3] = {{1.0, 0.1, 1.0 / 3.0},
                          {-2.5e-7, 0.9, std::nextafter(0.2, 1.0)},
                          {123456.789012345678, -0.0, 1e-300}};
  {
    std::ofstream out(dir.path / "g.txt");
    out << std::setprecision(17);
    for (const auto& row : g) out << row[0] << ", " << row[1] << "\t" << row[2] << "\n";
  }
  const fs::path scen = dir.write(
      "s.toml", general(3, "matrix_file = \"g.txt\"  # relative to the scenario",
                        "[disturbance]\nsigma = 0.1\n") +
                    "swaps = [{ at = 30.0, to = \"qpf\" }]\n[paper]\nmodel_gains = [0.5]\n");
  const Scenario a = load_scenario(scen.string());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_EQ(a.plant.matrix(i, j), g[i][j]) << i << "," << j;
  // What components receive: no file name, the matrix inline.
  EXPECT_EQ(a.source.find("matrix_file"), std::string::npos) << a.source;
  EXPECT_NE(a.source.find("matrix"), std::string::npos);
  const Scenario b = parse_scenario(a.source, "<control>");  // FileAccess::none
  ASSERT_EQ(b.plant.matrix.rows(), 3);
  EXPECT_EQ(std::memcmp(a.plant.matrix.data(), b.plant.matrix.data(), sizeof(double) * 9), 0);
  EXPECT_TRUE(std::signbit(b.plant.matrix(2, 1)));  // -0.0 stays negative zero
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.identification.actuators_per_test, a.identification.actuators_per_test);
  EXPECT_EQ(b.disturbance.sigma, a.disturbance.sigma);
  ASSERT_EQ(b.run.arms.size(), 1u);
  ASSERT_EQ(b.run.arms[0].swaps.size(), 1u);
  EXPECT_EQ(b.run.arms[0].swaps[0].to, "qpf");
  EXPECT_EQ(b.paper.model_gains, a.paper.model_gains);
  // A scenario without a matrix file travels as written, comments and all.
  const std::string plain = circulant("# a comment\n");
  EXPECT_EQ(parse_scenario(plain, "t").source, plain);
}

TEST(ConfigHardening, InlineMatrixIsValidated) {
  const Scenario s = parse_scenario(general(2, "matrix = [[1.0, 0.25], [0.5, 2]]"), "<control>");
  EXPECT_EQ(s.plant.matrix(0, 1), 0.25);
  EXPECT_EQ(s.plant.matrix(1, 1), 2.0);
  EXPECT_EQ(error_key(general(2, "matrix = [[1.0, 0.25]]")), "plant.matrix");
  EXPECT_EQ(error_key(general(2, "matrix = [[1.0, 0.25], [0.5]]")), "plant.matrix[1]");
  EXPECT_EQ(error_key(general(2, "matrix = [[1.0, 0.25], [0.5, \"x\"]]")), "plant.matrix[1][1]");
  EXPECT_EQ(error_key(general(2, "matrix = [[1.0, 0.25], [0.5, nan]]")), "plant.matrix[1][1]");
  EXPECT_EQ(error_key(general(2, "matrix = 3")), "plant.matrix");
  EXPECT_EQ(error_key(general(2, "matrix = [[1.0, 0.0], [0.0, 1.0]]\nmatrix_file = \"m.txt\"")),
            "plant.matrix");
  EXPECT_EQ(error_key(general(2, "")), "plant.matrix");
  EXPECT_EQ(error_key(circulant("matrix = [[1.0]]\n")), "plant.matrix");
  // A general plant needs bump tests whose inputs span R^n: each test's actuators are given.
  EXPECT_EQ(error_key(general(2, "matrix = [[1.0, 0.0], [0.0, 1.0]]", "actuators = [0]\n")),
            "identification.actuators_per_test");
  const std::string two_tests =
      "[scenario]\nname = \"g\"\n[plant]\nn = 2\nstructure = \"general\"\nmatrix = [[1.0, 0.0], "
      "[0.0, 1.0]]\n[identification]\ntests = 2\n";
  EXPECT_EQ(error_key(two_tests + "actuators_per_test = [[0]]\n[[arms]]\ncontroller = \"svd\"\n"),
            "identification.actuators_per_test");
  EXPECT_EQ(
      error_key(two_tests + "actuators_per_test = [[0], [2]]\n[[arms]]\ncontroller = \"svd\"\n"),
      "identification.actuators_per_test[1][0]");
  EXPECT_EQ(
      error_key(two_tests + "actuators_per_test = [[0], []]\n[[arms]]\ncontroller = \"svd\"\n"),
      "identification.actuators_per_test[1]");
}

// The plant's limiter refuses limits beyond +-1e100 (their bending moments overflow); the
// scenario check says so up front instead of the plant at RESET.
TEST(ConfigHardening, ConstraintLimitsAreBoundedLikeTheLimiter) {
  const auto with_cs = [](const std::string& u_max, const std::string& bend) {
    return circulant("", "[constraint_sets.CS-1]\nu_min = -1.0\nu_max = " + u_max +
                             "\nbend_limit = " + bend + "\n");
  };
  EXPECT_EQ(error_key(with_cs("1e200", "0.1")), "constraint_sets.CS-1.u_max");
  EXPECT_EQ(error_key(with_cs("1.0", "1e101")), "constraint_sets.CS-1.bend_limit");
  EXPECT_NO_THROW(parse_scenario(with_cs("1e99", "1e99"), "t"));
}
