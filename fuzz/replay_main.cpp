// Replays a fuzz target over its corpus without libFuzzer (docs/FUZZING.md): every regular
// file of each directory (or each file) named on the command line goes once through
// LLVMFuzzerTestOneInput. A target signals a bug by aborting, so a clean exit is a pass. This is
// how the normal (gcc) build turns the corpora into regression tests.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

// Corpus files are small (libFuzzer's -max_len); a larger file is a mistake in the corpus.
constexpr std::uintmax_t kMaxInput = 1 << 20;

bool replay(const std::filesystem::path& file) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(file, ec);
  if (ec || bytes > kMaxInput) {
    std::fprintf(stderr, "replay: %s: unreadable or larger than %ju bytes\n", file.c_str(),
                 static_cast<std::uintmax_t>(kMaxInput));
    return false;
  }
  std::ifstream in(file, std::ios::binary);
  std::vector<std::uint8_t> data((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    std::fprintf(stderr, "replay: %s: read error\n", file.c_str());
    return false;
  }
  // A null pointer for the empty input, like libFuzzer.
  LLVMFuzzerTestOneInput(data.empty() ? nullptr : data.data(), data.size());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR_OR_FILE...\n", argv[0]);
    return 2;
  }
  std::size_t count = 0;
  for (int a = 1; a < argc; ++a) {
    const std::filesystem::path arg(argv[a]);
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    if (std::filesystem::is_directory(arg, ec)) {
      for (const auto& e : std::filesystem::directory_iterator(arg, ec))
        if (e.is_regular_file()) files.push_back(e.path());
      if (ec) {
        std::fprintf(stderr, "replay: %s: %s\n", arg.c_str(), ec.message().c_str());
        return 2;
      }
    } else if (std::filesystem::is_regular_file(arg, ec)) {
      files.push_back(arg);
    } else {
      std::fprintf(stderr, "replay: %s: no such file or directory\n", arg.c_str());
      return 2;
    }
    // Sorted, so a failure names the same file on every machine.
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::fprintf(stderr, "replay: %s\n", f.c_str());
      if (!replay(f)) return 2;
      ++count;
    }
  }
  if (count == 0) {
    std::fprintf(stderr, "replay: no input files\n");
    return 2;
  }
  std::fprintf(stderr, "replay: %zu inputs, no failure\n", count);
  return 0;
}
