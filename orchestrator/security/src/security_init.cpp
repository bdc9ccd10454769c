#include "cdlab/security/security_init.hpp"

#include <sys/stat.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "cdlab/dds/participant.hpp"
#include "cdlab/dds/topics.hpp"
#include "cdlab/process/child_process.hpp"

namespace cdlab::orchestrator {

namespace fs = std::filesystem;

namespace {

using dds::TopicTraits;

// DDS Security applies to every domain cdlab can use (dds::Participant's range).
constexpr int kMinDomain = 0;
constexpr int kMaxDomain = 230;
// openssl gets this long per step (key generation and signing take milliseconds).
constexpr std::chrono::seconds kStepTimeout{60};

std::vector<std::string> all_topics() {
  return {TopicTraits<cdlab_msg_Profile>::name,
          TopicTraits<cdlab_msg_ActuatorCommand>::name,
          TopicTraits<cdlab_msg_AppliedInput>::name,
          TopicTraits<cdlab_msg_ProcessModel>::name,
          TopicTraits<cdlab_msg_Control>::name,
          TopicTraits<cdlab_msg_Status>::name,
          TopicTraits<cdlab_msg_ControllerDesign>::name,
          TopicTraits<cdlab_msg_CommandRefusal>::name,
          dds::kDisplayProfileTopic,
          dds::kDisplayAppliedTopic,
          dds::kDisplayResetTopic};
}

std::string utc(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  ::gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string domains_xml() {
  return "<domains><id_range><min>" + std::to_string(kMinDomain) + "</min><max>" +
         std::to_string(kMaxDomain) + "</max></id_range></domains>";
}

std::string topics_xml(const std::vector<std::string>& topics) {
  std::string s = "<topics>";
  for (const auto& t : topics) s += "<topic>" + t + "</topic>";
  return s + "</topics>";
}

void write_file(const fs::path& p, const std::string& text, fs::perms mode) {
  {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) throw std::runtime_error("cdlab security init: cannot write " + p.string());
  }
  fs::permissions(p, mode);
}

// Our own openssl configuration, so the extensions do not depend on the host's openssl.cnf.
const char* const kOpensslConfig = R"([req]
distinguished_name = dn
prompt = no
[dn]
CN = unused
[ca_ext]
basicConstraints = critical,CA:TRUE
keyUsage = critical,keyCertSign,cRLSign,digitalSignature
subjectKeyIdentifier = hash
[identity_ext]
basicConstraints = critical,CA:FALSE
keyUsage = critical,digitalSignature,keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
)";

class Openssl {
 public:
  Openssl(std::string exe, fs::path log) : exe_(std::move(exe)), log_(std::move(log)) {}
  void operator()(const std::string& step, std::vector<std::string> args) const {
    args.insert(args.begin(), exe_);
    ChildProcess p("openssl", args, log_.string());
    const auto rc = p.wait(kStepTimeout);
    if (!rc) {
      p.stop();
      throw std::runtime_error("cdlab security init: openssl did not finish " + step +
                               " within 60 s");
    }
    if (*rc != 0)
      throw std::runtime_error("cdlab security init: openssl failed " + step + " (exit code " +
                               std::to_string(*rc) + "; its output is in " + log_.string() + ")");
  }

 private:
  std::string exe_;
  fs::path log_;
};

}  // namespace

void SecurityInitOptions::validate() const {
  if (dir.empty()) throw std::invalid_argument("DIR: empty");
  if (days < 1 || days > 36500)
    throw std::invalid_argument("--days: " + std::to_string(days) + " is outside 1..36500");
  if (openssl.empty()) throw std::invalid_argument("--openssl: empty");
}

std::vector<std::string> publish_topics(std::string_view role) {
  const std::string status = TopicTraits<cdlab_msg_Status>::name;
  const std::string commands = TopicTraits<cdlab_msg_ActuatorCommand>::name;
  if (role == "plant")
    return {TopicTraits<cdlab_msg_Profile>::name, TopicTraits<cdlab_msg_AppliedInput>::name,
            TopicTraits<cdlab_msg_CommandRefusal>::name, status};
  if (role == "identifier") return {commands, TopicTraits<cdlab_msg_ProcessModel>::name, status};
  if (role == "controller")
    return {commands, TopicTraits<cdlab_msg_ControllerDesign>::name, status};
  if (role == "orchestrator")
    return {TopicTraits<cdlab_msg_Control>::name, status, dds::kDisplayProfileTopic,
            dds::kDisplayAppliedTopic, dds::kDisplayResetTopic};
  if (role == "observer") return {};
  throw std::invalid_argument("role \"" + std::string(role) + "\" is not a cdlab security role");
}

std::string governance_xml() {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      )" +
         domains_xml() +
         R"(
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string permissions_xml(std::string_view role, const std::string& not_before,
                            const std::string& not_after) {
  const std::string r(role);
  const std::vector<std::string> publish = publish_topics(role);
  const std::string partitions = "<partitions><partition>*</partition></partitions>";
  std::string rules;
  if (!publish.empty())
    rules += "        <publish>" + topics_xml(publish) + partitions + "</publish>\n";
  rules += "        <subscribe>" + topics_xml(all_topics()) + partitions + "</subscribe>\n";
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="cdlab_)" +
         r + R"(">
      <subject_name>CN=)" +
         r + R"(,O=cdlab</subject_name>
      <validity><not_before>)" +
         not_before + "</not_before><not_after>" + not_after + R"(</not_after></validity>
      <allow_rule>
        )" +
         domains_xml() + "\n" + rules + R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

void security_init(const SecurityInitOptions& o) {
  o.validate();
  const fs::path dir = fs::absolute(o.dir);
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw std::invalid_argument("DIR: " + dir.string() + " exists and is not a directory");
    if (!fs::is_empty(dir, ec) && !o.force)
      throw std::invalid_argument("DIR: " + dir.string() +
                                  " is not empty (--force replaces the files in it)");
  }
  const fs::path ca = dir / "ca";
  fs::create_directories(ca);
  // The CAs' private keys never leave this folder (docs/SECURITY.md).
  fs::permissions(ca, fs::perms::owner_all);
  const fs::path log = ca / "openssl.log";
  fs::remove(log, ec);
  const fs::path cnf = ca / "openssl.cnf";
  write_file(cnf, kOpensslConfig, fs::perms::owner_read | fs::perms::owner_write);
  const Openssl openssl(o.openssl, log);
  const std::string days = std::to_string(o.days);
  const auto key_mode = fs::perms::owner_read | fs::perms::owner_write;
  const auto public_mode = key_mode | fs::perms::group_read | fs::perms::others_read;

  auto make_ca = [&](const std::string& name, const std::string& cn) {
    const fs::path key = ca / (name + ".key");
    const fs::path cert = dir / (name + ".pem");
    openssl("making the " + name + " certificate", {"req",         "-config",
                                                    cnf.string(),  "-x509",
                                                    "-newkey",     "ec",
                                                    "-pkeyopt",    "ec_paramgen_curve:prime256v1",
                                                    "-nodes",      "-sha256",
                                                    "-days",       days,
                                                    "-subj",       "/O=cdlab/CN=" + cn,
                                                    "-extensions", "ca_ext",
                                                    "-keyout",     key.string(),
                                                    "-out",        cert.string()});
    fs::permissions(key, key_mode);
    fs::permissions(cert, public_mode);
  };
  make_ca("identity_ca", "cdlab identity CA");
  make_ca("permissions_ca", "cdlab permissions CA");

  auto sign = [&](const std::string& what, const fs::path& xml, const fs::path& p7s) {
    openssl("signing " + what, {"smime", "-sign", "-text", "-in", xml.string(), "-out",
                                p7s.string(), "-signer", (dir / "permissions_ca.pem").string(),
                                "-inkey", (ca / "permissions_ca.key").string()});
    fs::permissions(p7s, public_mode);
  };
  write_file(dir / "governance.xml", governance_xml(), public_mode);
  sign("the governance", dir / "governance.xml", dir / "governance.p7s");

  const auto now = std::chrono::system_clock::now();
  // A day of slack before now, for hosts whose clocks lag a little.
  const std::string not_before = utc(now - std::chrono::hours(24));
  const std::string not_after = utc(now + std::chrono::hours(24) * o.days);
  int serial = 1;
  for (const auto role_view : dds::kSecurityRoles) {
    const std::string role(role_view);
    const fs::path rdir = dir / role;
    fs::create_directories(rdir);
    const fs::path key = rdir / "key.pem";
    const fs::path csr = ca / (role + ".csr");
    openssl("making the key of role " + role,
            {"req", "-config", cnf.string(), "-new", "-newkey", "ec", "-pkeyopt",
             "ec_paramgen_curve:prime256v1", "-nodes", "-sha256", "-subj", "/O=cdlab/CN=" + role,
             "-keyout", key.string(), "-out", csr.string()});
    fs::permissions(key, key_mode);
    openssl("signing the certificate of role " + role,
            {"x509", "-req", "-in", csr.string(), "-CA", (dir / "identity_ca.pem").string(),
             "-CAkey", (ca / "identity_ca.key").string(), "-set_serial", std::to_string(++serial),
             "-days", days, "-sha256", "-extfile", cnf.string(), "-extensions", "identity_ext",
             "-out", (rdir / "cert.pem").string()});
    fs::permissions(rdir / "cert.pem", public_mode);
    fs::remove(csr, ec);
    write_file(rdir / "permissions.xml", permissions_xml(role, not_before, not_after), public_mode);
    sign("the permissions of role " + role, rdir / "permissions.xml", rdir / "permissions.p7s");
  }
}

}  // namespace cdlab::orchestrator
