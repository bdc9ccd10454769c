// What goes into Cyclone's XML (docs/SECURITY.md): values are validated and escaped, and the
// <Security> section names the role's files; the permissions of each role follow the topic
// table of docs/PROTOCOL.md.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

#include "cdlab/dds/participant.hpp"
#include "cdlab/security/security_init.hpp"

namespace {

namespace fs = std::filesystem;
using cdlab::dds::NetworkSettings;

TEST(NetworkSettings, RefusesMarkupInInterfaceAndPeers) {
  NetworkSettings n;
  n.interface = "lo\"/><Peers><Peer address=\"10.0.0.1";
  EXPECT_THROW(n.validate(), std::invalid_argument);
  n.interface = "eth0";
  n.peers = {"10.0.0.2\"/>"};
  try {
    n.validate();
    ADD_FAILURE() << "accepted a peer with markup";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--dds-peer"), std::string::npos) << e.what();
  }
  n.peers = {"10.0.0.2", "host-b.example:7410", "[fe80::1%eth0]"};
  EXPECT_NO_THROW(n.validate());
  EXPECT_EQ(n.cyclone_xml().find("<Security>"), std::string::npos);
}

TEST(NetworkSettings, SecurityNeedsAKnownRoleAndItsFiles) {
  const fs::path dir = fs::temp_directory_path() / ("cdlab-settings-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "plant");
  NetworkSettings n;
  n.security = dir.string();
  n.role = "admin";
  EXPECT_THROW(n.validate(), std::invalid_argument);
  n.role = "plant";
  try {
    n.validate();
    ADD_FAILURE() << "accepted a directory without files";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "identity_ca.pem").string()), std::string::npos)
        << e.what();
  }
  for (const auto& [what, path] : cdlab::dds::security_files(dir.string(), "plant").all())
    std::ofstream(path) << "x";
  fs::remove(dir / "plant" / "key.pem");
  fs::create_directory(dir / "plant" / "key.pem");  // a directory where the key should be
  EXPECT_THROW(n.validate(), std::invalid_argument);
  fs::remove(dir / "plant" / "key.pem");
  std::ofstream(dir / "plant" / "key.pem") << "x";
  EXPECT_NO_THROW(n.validate());
  const std::string xml = n.cyclone_xml();
  for (const char* part : {"<IdentityCertificate>file:", "/plant/cert.pem</IdentityCertificate>",
                           "/plant/key.pem</PrivateKey>", "/plant/permissions.p7s</Permissions>",
                           "/governance.p7s</Governance>", "initFunction=\"init_authentication\"",
                           "initFunction=\"init_access_control\"", "initFunction=\"init_crypto\""})
    EXPECT_NE(xml.find(part), std::string::npos) << part << " in " << xml;
  fs::remove_all(dir);
}

TEST(NetworkSettings, EscapesAnAmpersandInTheSecurityPath) {
  const fs::path dir =
      fs::temp_directory_path() / ("cdlab-settings-a&b-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "observer");
  for (const auto& [what, path] : cdlab::dds::security_files(dir.string(), "observer").all())
    std::ofstream(path) << "x";
  NetworkSettings n;
  n.security = dir.string();
  n.role = "observer";
  EXPECT_NO_THROW(n.validate());
  const std::string xml = n.cyclone_xml();
  EXPECT_NE(xml.find("a&amp;b"), std::string::npos);
  EXPECT_EQ(xml.find("a&b"), std::string::npos);
  fs::remove_all(dir);
}

// docs/PROTOCOL.md, topic table: who writes what.
TEST(Permissions, EachRoleWritesOnlyItsTopics) {
  using cdlab::orchestrator::publish_topics;
  auto as_set = [](const std::vector<std::string>& v) {
    return std::set<std::string>(v.begin(), v.end());
  };
  EXPECT_EQ(as_set(publish_topics("plant")),
            (std::set<std::string>{"cdlab_Profile", "cdlab_AppliedInput", "cdlab_CommandRefusal",
                                   "cdlab_Status"}));
  EXPECT_EQ(as_set(publish_topics("identifier")),
            (std::set<std::string>{"cdlab_ActuatorCommand", "cdlab_ProcessModel", "cdlab_Status"}));
  EXPECT_EQ(
      as_set(publish_topics("controller")),
      (std::set<std::string>{"cdlab_ActuatorCommand", "cdlab_ControllerDesign", "cdlab_Status"}));
  EXPECT_EQ(as_set(publish_topics("orchestrator")),
            (std::set<std::string>{"cdlab_Control", "cdlab_Status", "cdlab_DisplayProfile",
                                   "cdlab_DisplayAppliedInput", "cdlab_DisplayReset"}));
  EXPECT_TRUE(publish_topics("observer").empty());
  const std::string observer = cdlab::orchestrator::permissions_xml(
      "observer", "2020-01-01T00:00:00", "2030-01-01T00:00:00");
  EXPECT_EQ(observer.find("<publish>"), std::string::npos);
  EXPECT_NE(observer.find("<subject_name>CN=observer,O=cdlab</subject_name>"), std::string::npos);
  EXPECT_NE(observer.find("<default>DENY</default>"), std::string::npos);
  const std::string gov = cdlab::orchestrator::governance_xml();
  EXPECT_NE(gov.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(gov.find("<data_protection_kind>ENCRYPT"), std::string::npos);
}

}  // namespace
