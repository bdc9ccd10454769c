#pragma once
// Every dds_return_t of the Cyclone DDS C API goes through check(): a negative code becomes a
// DdsError naming the call and dds_strretcode, so no failure is silently dropped.

#include <dds/dds.h>

#include <stdexcept>
#include <string>

namespace cdlab::dds {

class DdsError : public std::runtime_error {
 public:
  DdsError(std::string call, dds_return_t code);
  const std::string& call() const { return call_; }
  dds_return_t code() const { return code_; }
  /// The code's name (dds_strretcode: "DDS_RETCODE_NOT_ALLOWED_BY_SECURITY", ...).
  const char* code_name() const { return dds_strretcode(code_); }

 private:
  std::string call_;
  dds_return_t code_;
};

/// Returns rc unchanged when it is >= 0 (entity handles are positive); throws otherwise.
inline dds_return_t check(dds_return_t rc, const char* call) {
  if (rc < 0) throw DdsError(call, rc);
  return rc;
}

}  // namespace cdlab::dds
