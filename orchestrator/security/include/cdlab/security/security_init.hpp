#pragma once
// `cdlab security init DIR`: the files DDS Security needs (docs/SECURITY.md), made with the
// openssl command-line tool (run as a child process, argv only).
//
//   DIR/ca/identity_ca.key, DIR/ca/permissions_ca.key   the CAs' private keys: they stay here
//   DIR/identity_ca.pem, DIR/permissions_ca.pem         the CA certificates (every host)
//   DIR/governance.xml, DIR/governance.p7s              the domain rules, signed (every host)
//   DIR/ROLE/cert.pem, DIR/ROLE/key.pem                 the role's identity (its hosts only)
//   DIR/ROLE/permissions.xml, DIR/ROLE/permissions.p7s  what the role may write, signed
// for each ROLE of dds::kSecurityRoles.

#include <string>
#include <string_view>
#include <vector>

namespace cdlab::orchestrator {

struct SecurityInitOptions {
  std::string dir;     ///< where the files go
  bool force = false;  ///< a non-empty `dir` is refused unless set (its files are replaced)
  int days = 3650;     ///< validity of the certificates and permissions, 1..36500
  std::string openssl = "openssl";  ///< the openssl executable (a path, or a name on PATH)

  /// Throws std::invalid_argument naming the option and the value.
  void validate() const;
};

/// The topics `role` may publish (its permissions' publish rule; empty: none). Every role may
/// subscribe to every cdlab topic.
std::vector<std::string> publish_topics(std::string_view role);

/// The governance document: domains 0..230, no unauthenticated participant, join access
/// control, discovery, liveliness, RTPS messages and every topic's data encrypted and
/// read/write access controlled.
std::string governance_xml();

/// The permissions document of `role` valid from `not_before` to `not_after` (UTC,
/// "YYYY-MM-DDTHH:MM:SS"). Its subject is the certificate's subject (/O=cdlab/CN=ROLE) as an
/// RFC 2253 string, "CN=ROLE,O=cdlab" (last RDN first): Cyclone compares the names in any
/// order, Fast DDS only in this one (tests/interop).
std::string permissions_xml(std::string_view role, const std::string& not_before,
                            const std::string& not_after);

/// Makes every file of the layout above; throws std::runtime_error naming the step (and the
/// openssl log file, DIR/ca/openssl.log) when one fails.
void security_init(const SecurityInitOptions& options);

}  // namespace cdlab::orchestrator
