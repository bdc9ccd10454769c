#pragma once
// The DDS domain ids of bench_dds_roundtrip: 201-206 by default, or, with --domain-base B, the
// four ids B..B+3 (the plain and the secure loop share B+2, the plain and the secure `cdlab run`
// B+3: they run one after the other, each on partitions of its own), so the program can run
// beside tests and other benchmarks that own the default ids.

namespace cdlab::bench {

struct RoundtripDomains {
  int typed = 201;        ///< typed round trip (this process and its echo)
  int raw = 202;          ///< raw round trip
  int loop = 203;         ///< the closed loop of processes
  int run = 204;          ///< `cdlab run paper-5x5`
  int secure_loop = 205;  ///< the closed loop with DDS Security
  int secure_run = 206;   ///< `cdlab run` of one arm, plain and with DDS Security

  static RoundtripDomains from_base(int base) {
    return {base, base + 1, base + 2, base + 3, base + 2, base + 3};
  }
};

/// Set once by main() before any benchmark runs.
inline RoundtripDomains& roundtrip_domains() {
  static RoundtripDomains d;
  return d;
}

}  // namespace cdlab::bench
