// DDS Security end to end: keystores made by tools/hpt_keys at test time (in this test's
// folder under the build tree, removed afterwards), secured participants on the `loopback`
// profile (UDP on 127.0.0.1) and on `shm`, and SecurityConfig::Validate's errors.
//
// Waits: matching and data wait up to kMatchTimeoutNs (10 s) on a condition; every check that
// something does NOT happen waits a bounded kAbsenceWaitNs (2 s) after a positive control in
// the same test has shown that the same thing does happen between allowed participants.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hpt/framework/raw.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/vision.h"
#include "hpt/testing/dds.h"
#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

namespace fs = std::filesystem;
using framework::ParticipantConfig;
using framework::TransportProfile;
namespace topics = framework::topics;

constexpr TimeNs kAbsenceWaitNs = 2 * kNsPerSecond;

// Captures the UDP payloads that cross the loopback interface (an AF_PACKET socket: needs
// CAP_NET_RAW, i.e. root). Open() gives nullptr, with the reason, when that is not possible.
class LoopbackSniffer {
 public:
  static std::unique_ptr<LoopbackSniffer> Open(std::string* why) {
    const int fd = socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_IP));
    if (fd < 0) {
      *why = std::string("AF_PACKET socket: ") + std::strerror(errno);
      return nullptr;
    }
    sockaddr_ll addr{};
    addr.sll_family = AF_PACKET;
    addr.sll_protocol = htons(ETH_P_IP);
    addr.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    timeval timeout{0, 100000};
    const int buffer = 8 << 20;
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof(buffer));
    if (addr.sll_ifindex == 0 || bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      *why = std::string("bind to lo: ") + std::strerror(errno);
      close(fd);
      return nullptr;
    }
    return std::unique_ptr<LoopbackSniffer>(new LoopbackSniffer(fd));
  }
  ~LoopbackSniffer() {
    stop_ = true;
    thread_.join();
    close(fd_);
  }
  /// The UDP payloads captured so far.
  std::vector<std::string> Payloads() {
    std::lock_guard<std::mutex> lock(mutex_);
    return payloads_;
  }

 private:
  explicit LoopbackSniffer(int fd) : fd_(fd), thread_([this] { Run(); }) {}
  void Run() {
    std::vector<unsigned char> packet(70000);
    while (!stop_) {
      const ssize_t n = recv(fd_, packet.data(), packet.size(), 0);
      if (n < static_cast<ssize_t>(sizeof(iphdr))) continue;
      const auto* ip = reinterpret_cast<const iphdr*>(packet.data());
      const std::size_t header = static_cast<std::size_t>(ip->ihl) * 4;
      if (ip->protocol != IPPROTO_UDP || static_cast<std::size_t>(n) < header + 8) continue;
      const char* payload = reinterpret_cast<const char*>(packet.data()) + header + 8;
      std::lock_guard<std::mutex> lock(mutex_);
      payloads_.emplace_back(payload, static_cast<std::size_t>(n) - header - 8);
    }
  }
  int fd_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::string> payloads_;
  std::thread thread_;
};

// A screw whose six doubles form a byte pattern that nothing else on the wire contains.
msg::FlangeScrew PatternScrew(double base) {
  msg::FlangeScrew s;
  s.header().seq() = 7;
  s.v_mm_s() = {base + 0.0625, base - 1234.125, base + 4321.25};
  s.w_deg_s() = {-base - 0.5, base * 3.0 + 0.75, base + 17.375};
  return s;
}

std::string PatternBytes(const msg::FlangeScrew& s) {
  std::string bytes(sizeof(double) * 6, '\0');
  std::memcpy(bytes.data(), s.v_mm_s().data(), sizeof(double) * 3);
  std::memcpy(bytes.data() + sizeof(double) * 3, s.w_deg_s().data(), sizeof(double) * 3);
  return bytes;
}

int CountContaining(const std::vector<std::string>& payloads, const std::string& needle) {
  int n = 0;
  for (const auto& p : payloads) n += p.find(needle) != std::string::npos ? 1 : 0;
  return n;
}

// RTPS messages whose first submessage is SRTPS_PREFIX (0x33, DDS-Security 1.1 sec. 7.3.6.3):
// the whole message is protected (rtps_protection_kind ENCRYPT).
int CountSecuredRtps(const std::vector<std::string>& payloads) {
  int n = 0;
  for (const auto& p : payloads) n += p.size() > 20 && p.compare(0, 4, "RTPS") == 0 && p[20] == 0x33 ? 1 : 0;
  return n;
}

// Writers (or readers) that `p` has discovered on `topic`. Fast DDS reports a participant's own
// endpoints too, so count only the kind the participant itself does not have.
int EndpointsOn(const framework::Participant& p, const std::string& topic, bool writers) {
  int n = 0;
  for (const auto& e : p.DiscoveredEndpoints()) n += e.topic_name == topic && e.is_writer == writers ? 1 : 0;
  return n;
}

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir();
    keystore_ = (dir_ / "keystore").string();
    ASSERT_TRUE(Keys({"create-keystore", keystore_}));
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs tools/hpt_keys with `args`; fails (with its output) unless it exits 0.
  ::testing::AssertionResult Keys(const std::vector<std::string>& args, std::string* output = nullptr,
                                  int* exit_code = nullptr) {
    std::vector<std::string> argv{(testing::SourceDir() / "tools" / "hpt_keys").string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto r = testing::RunProcess(argv, std::chrono::seconds(60));
    if (output != nullptr) *output = r.output;
    if (exit_code != nullptr) {
      *exit_code = r.exit_code;
      return ::testing::AssertionSuccess();
    }
    if (r.exit_code != 0) return ::testing::AssertionFailure() << "hpt_keys exit " << r.exit_code << ":\n" << r.output;
    return ::testing::AssertionSuccess();
  }

  static ParticipantConfig Plain(const std::string& name, TransportProfile transport = TransportProfile::kLoopback) {
    ParticipantConfig c;
    c.domain_id = testing::UniqueDomainId();
    c.name = name;
    c.transport = transport;
    c.intraprocess = false;
    return c;
  }

  ParticipantConfig Secured(const std::string& enclave, const std::string& keystore = "",
                            TransportProfile transport = TransportProfile::kLoopback) {
    ParticipantConfig c = Plain(enclave, transport);
    c.security = framework::SecurityConfig::FromKeystore(keystore.empty() ? keystore_ : keystore, enclave);
    return c;
  }

  static std::shared_ptr<framework::Participant> Make(const ParticipantConfig& c) {
    auto p = framework::Participant::Create(c);
    if (!p) {
      ADD_FAILURE() << c.name << ": " << p.error().ToString();
      return nullptr;
    }
    return *p;
  }

  std::string Enclave(const std::string& name, const std::string& file) const {
    return (fs::path(keystore_) / "enclaves" / name / file).string();
  }

  // The Validate() message of `c`, empty if valid.
  static std::string Problems(const ParticipantConfig& c) {
    const Status s = c.Validate();
    return s ? std::string() : s.error().message;
  }

  // A secured client writes a pattern screw to a secured server; true when it arrives intact.
  void ExpectScrewExchange(TransportProfile transport) {
    auto client = Make(Secured("hpt_client", "", transport));
    auto server = Make(Secured("hpt_server", "", transport));
    ASSERT_TRUE(client && server);
    testing::Collector<msg::FlangeScrew> got;
    auto sub = server->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, got.Handler());
    auto pub = client->CreatePublisher<msg::FlangeScrew>(topics::kFlangeScrew);
    ASSERT_TRUE(sub) << sub.error().ToString();
    ASSERT_TRUE(pub) << pub.error().ToString();
    ASSERT_TRUE((*pub)->WaitForMatch(1, testing::kMatchTimeoutNs)) << "secured writer and reader did not match";
    ASSERT_TRUE((*sub)->WaitForMatch(1, testing::kMatchTimeoutNs));
    const msg::FlangeScrew sent = PatternScrew(1000.0);
    ASSERT_TRUE((*pub)->Publish(sent));
    ASSERT_TRUE(got.WaitFor(1)) << "no sample through the secured pair";
    EXPECT_EQ(got.samples()[0].v_mm_s(), sent.v_mm_s());
    EXPECT_EQ(got.samples()[0].w_deg_s(), sent.w_deg_s());
  }

  fs::path dir_;
  std::string keystore_;
};

// Every topic of the system is written by one of the roles: a topic that neither the client's
// nor the server's permissions grant would make its writer fail in a secured session.
TEST_F(SecurityTest, EveryTopicIsWrittenByTheClientOrTheServer) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  // The <publish> block of a permissions document (the first block of its one allow rule).
  const auto published = [&](const std::string& enclave) {
    std::ifstream in(Enclave(enclave, "permissions.xml"));
    std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto begin = xml.find("<publish>");
    const auto end = xml.find("</publish>");
    return begin == std::string::npos || end == std::string::npos ? std::string() : xml.substr(begin, end - begin);
  };
  const std::string client = published("hpt_client");
  const std::string server = published("hpt_server");
  ASSERT_FALSE(client.empty());
  ASSERT_FALSE(server.empty());
  for (const framework::TopicInfo& t : framework::AllTopics()) {
    const std::string tag = "<topic>" + std::string(t.topic.name) + "</topic>";
    EXPECT_TRUE(client.find(tag) != std::string::npos || server.find(tag) != std::string::npos)
        << t.topic.name << " is written by no role of tools/hpt_keys";
  }
}

TEST_F(SecurityTest, ClientAndServerExchangeOverLoopback) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  ExpectScrewExchange(TransportProfile::kLoopback);
}

TEST_F(SecurityTest, ClientAndServerExchangeOverSharedMemory) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  ExpectScrewExchange(TransportProfile::kShm);
}

// Images on `shm` take data sharing by default (zero copy), which would bypass the encryption:
// Fast DDS turns it off for protected topics and the image goes through the secured transport.
TEST_F(SecurityTest, ImageOverSecuredSharedMemory) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "viewer", "viewer"}));
  auto client = Make(Secured("hpt_client", "", TransportProfile::kShm));
  auto viewer = Make(Secured("viewer", "", TransportProfile::kShm));
  ASSERT_TRUE(client && viewer);
  std::mutex mutex;
  std::vector<std::uint8_t> first_row;
  std::condition_variable cv;
  auto sub = viewer->CreateSubscriber<msg::ComplexImageVga>(
      topics::kComplexImageVga, [&](const msg::ComplexImageVga& image, const framework::SampleMeta&) {
        std::lock_guard<std::mutex> lock(mutex);
        first_row.assign(image.data().begin(), image.data().begin() + 640);
        cv.notify_all();
      });
  auto pub = client->CreatePublisher<msg::ComplexImageVga>(topics::kComplexImageVga);
  ASSERT_TRUE(sub) << sub.error().ToString();
  ASSERT_TRUE(pub) << pub.error().ToString();
  ASSERT_TRUE((*pub)->WaitForMatch(1, testing::kMatchTimeoutNs));
  auto image = std::make_unique<msg::ComplexImageVga>();
  image->width() = 640;
  image->height() = 480;
  for (std::size_t i = 0; i < 640; ++i) image->data()[i] = static_cast<std::uint8_t>(i * 7);
  // Images are best effort, and a writer may match before the reader's crypto tokens have
  // arrived (a sample sent then is dropped): send again every 100 ms until one arrives.
  std::unique_lock<std::mutex> lock(mutex);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (first_row.empty() && std::chrono::steady_clock::now() < deadline) {
    lock.unlock();
    ASSERT_TRUE((*pub)->Publish(*image));
    lock.lock();
    cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return !first_row.empty(); });
  }
  ASSERT_FALSE(first_row.empty()) << "no image in 10 s";
  for (std::size_t i = 0; i < 640; ++i) ASSERT_EQ(first_row[i], static_cast<std::uint8_t>(i * 7)) << "pixel " << i;
}

// The same pattern screw crosses lo in clear between unsecured participants (the control: the
// capture works and would see it) and never in clear between secured ones, whose RTPS messages
// are all SRTPS-protected.
TEST_F(SecurityTest, PayloadIsNotInClearOnTheWire) {
  std::string why;
  auto sniffer = LoopbackSniffer::Open(&why);
  if (!sniffer) GTEST_SKIP() << "cannot capture on lo (" << why << "); needs root";
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));

  const msg::FlangeScrew plain_screw = PatternScrew(5000.0);
  {
    auto a = Make(Plain("plain_a"));
    auto b = Make(Plain("plain_b"));
    ASSERT_TRUE(a && b);
    testing::Collector<msg::FlangeScrew> got;
    auto sub = b->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, got.Handler());
    auto pub = a->CreatePublisher<msg::FlangeScrew>(topics::kFlangeScrew);
    ASSERT_TRUE(sub && pub);
    ASSERT_TRUE((*pub)->WaitForMatch(1, testing::kMatchTimeoutNs));
    ASSERT_TRUE((*pub)->Publish(plain_screw));
    ASSERT_TRUE(got.WaitFor(1));
  }
  // Fast DDS has handed the sample to the socket before the reader got it: it is captured.
  ASSERT_GT(CountContaining(sniffer->Payloads(), PatternBytes(plain_screw)), 0)
      << "the unsecured sample was not seen on lo: the capture would not see a leak either";

  const msg::FlangeScrew secret = PatternScrew(9000.0);
  const std::size_t before = sniffer->Payloads().size();
  {
    auto client = Make(Secured("hpt_client"));
    auto server = Make(Secured("hpt_server"));
    ASSERT_TRUE(client && server);
    testing::Collector<msg::FlangeScrew> got;
    auto sub = server->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, got.Handler());
    auto pub = client->CreatePublisher<msg::FlangeScrew>(topics::kFlangeScrew);
    ASSERT_TRUE(sub && pub);
    ASSERT_TRUE((*pub)->WaitForMatch(1, testing::kMatchTimeoutNs));
    // Commands keep the last sample only: of five in a row, at least the last arrives.
    for (int i = 0; i < 5; ++i) ASSERT_TRUE((*pub)->Publish(secret));
    ASSERT_TRUE(got.WaitFor(1));
    EXPECT_EQ(got.samples()[0].v_mm_s(), secret.v_mm_s());
  }
  const auto all = sniffer->Payloads();
  const std::vector<std::string> secured(all.begin() + static_cast<std::ptrdiff_t>(before), all.end());
  EXPECT_GT(CountSecuredRtps(secured), 0) << "no SRTPS-protected RTPS message seen from the secured pair";
  EXPECT_EQ(CountContaining(secured, PatternBytes(secret)), 0) << "the secured sample crossed lo in clear";
  // Topic names cross in clear only inside the permissions documents that the authentication
  // handshake carries as the spec says (DDS-Security 1.1 sec. 9.3.2.5, c.perm), never in a
  // discovery announcement (SEDP is encrypted).
  for (const auto& p : secured) {
    if (p.find("hpt/robot/screw") == std::string::npos) continue;
    EXPECT_NE(p.find("<subject_name>"), std::string::npos) << "the topic name crossed lo in clear outside a permissions document";
  }
}

TEST_F(SecurityTest, UnsecuredParticipantGetsNothing) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  auto client = Make(Secured("hpt_client"));
  auto server = Make(Secured("hpt_server"));
  auto plain = Make(Plain("plain"));
  ASSERT_TRUE(client && server && plain);
  testing::Collector<msg::FlangeScrew> server_got;
  testing::Collector<msg::FlangeScrew> plain_got;
  auto server_sub = server->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, server_got.Handler());
  auto plain_sub = plain->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, plain_got.Handler());
  auto pub = client->CreatePublisher<msg::FlangeScrew>(topics::kFlangeScrew);
  ASSERT_TRUE(server_sub && plain_sub && pub);
  // Control: the secured reader matches and receives.
  ASSERT_TRUE((*server_sub)->WaitForMatch(1, testing::kMatchTimeoutNs));
  ASSERT_TRUE((*pub)->WaitForMatch(1, testing::kMatchTimeoutNs));
  ASSERT_TRUE((*pub)->Publish(PatternScrew(1.0)));
  ASSERT_TRUE(server_got.WaitFor(1));
  // The unsecured reader: no match and no sample within 2 s. Each side may see the other's
  // participant announcement (SPDP is in clear so that authentication can start), but not its
  // endpoints: the secured discovery is encrypted, and the secured side drops unprotected messages.
  EXPECT_FALSE((*plain_sub)->WaitForMatch(1, kAbsenceWaitNs)) << "an unsecured reader matched a secured writer";
  EXPECT_FALSE(plain_got.WaitFor(1, std::chrono::milliseconds(0)));
  EXPECT_EQ((*pub)->matched(), 1) << "the secured writer matched more than the secured reader";
  EXPECT_EQ(EndpointsOn(*plain, topics::kFlangeScrew.name, true), 0) << "the unsecured participant saw the secured writer";
  EXPECT_EQ(EndpointsOn(*client, topics::kFlangeScrew.name, false), 1) << "the secured client saw the unsecured reader";
}

TEST_F(SecurityTest, ParticipantOfAnotherCaIsRefused) {
  const std::string other = (dir_ / "other_keystore").string();
  ASSERT_TRUE(Keys({"create-keystore", other}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  ASSERT_TRUE(Keys({"create-enclave", other, "hpt_server", "server"}));
  auto client = Make(Secured("hpt_client"));
  auto server = Make(Secured("hpt_server"));
  auto intruder = Make(Secured("hpt_server", other));  // valid in its own keystore
  ASSERT_TRUE(client && server && intruder);
  testing::Collector<msg::FlangeScrew> server_got;
  testing::Collector<msg::FlangeScrew> intruder_got;
  auto server_sub = server->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, server_got.Handler());
  auto intruder_sub = intruder->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, intruder_got.Handler());
  auto pub = client->CreatePublisher<msg::FlangeScrew>(topics::kFlangeScrew);
  ASSERT_TRUE(server_sub && intruder_sub && pub);
  ASSERT_TRUE((*server_sub)->WaitForMatch(1, testing::kMatchTimeoutNs));  // control
  ASSERT_TRUE((*pub)->WaitForMatch(1, testing::kMatchTimeoutNs));
  ASSERT_TRUE((*pub)->Publish(PatternScrew(2.0)));
  ASSERT_TRUE(server_got.WaitFor(1));
  // Within 2 s: no match and no endpoint seen either way (authentication fails, so no keys and
  // no discovery data are exchanged).
  EXPECT_FALSE((*intruder_sub)->WaitForMatch(1, kAbsenceWaitNs)) << "a reader of another CA matched";
  EXPECT_EQ(EndpointsOn(*intruder, topics::kFlangeScrew.name, true), 0) << "a participant of another CA saw the writer";
  EXPECT_EQ(EndpointsOn(*client, topics::kFlangeScrew.name, false), 1) << "the client saw the reader of another CA";
  EXPECT_EQ(intruder_got.size(), 0u);
  EXPECT_EQ((*pub)->matched(), 1);
}

TEST_F(SecurityTest, ViewerCannotWriteScrews) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "viewer", "viewer"}));
  auto viewer = Make(Secured("viewer"));
  ASSERT_TRUE(viewer);
  testing::Collector<msg::FlangeScrew> got;
  auto sub = viewer->CreateSubscriber<msg::FlangeScrew>(topics::kFlangeScrew, got.Handler());
  EXPECT_TRUE(sub) << "a viewer may read screws: " << sub.error().ToString();
  auto pub = viewer->CreatePublisher<msg::FlangeScrew>(topics::kFlangeScrew);
  EXPECT_FALSE(pub) << "a viewer created a writer on " << topics::kFlangeScrew.name;
}

TEST_F(SecurityTest, ClientCannotWriteRobotState) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  auto client = Make(Secured("hpt_client"));
  auto server = Make(Secured("hpt_server"));
  ASSERT_TRUE(client && server);
  auto allowed = server->CreatePublisher<msg::RobotState>(topics::kRobotState);
  EXPECT_TRUE(allowed) << "the server may write robot state: " << allowed.error().ToString();
  auto refused = client->CreatePublisher<msg::RobotState>(topics::kRobotState);
  EXPECT_FALSE(refused) << "a client created a writer on " << topics::kRobotState.name;
  auto reader = client->CreateSubscriber<msg::RobotState>(topics::kRobotState, [](const msg::RobotState&, const framework::SampleMeta&) {});
  EXPECT_TRUE(reader) << "a client may read robot state";
}

TEST_F(SecurityTest, OffByDefault) {
  const ParticipantConfig c;
  EXPECT_FALSE(c.security.enabled);
  EXPECT_TRUE(c.Validate());
}

TEST_F(SecurityTest, ValidateAcceptsTheToolsFiles) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  EXPECT_EQ(Problems(Secured("hpt_client")), "");
}

TEST_F(SecurityTest, ValidateNamesAMissingFile) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  fs::remove(Enclave("hpt_client", "permissions.p7s"));
  const std::string problems = Problems(Secured("hpt_client"));
  EXPECT_NE(problems.find("security.permissions: file '" + Enclave("hpt_client", "permissions.p7s") + "' does not exist"),
            std::string::npos)
      << problems;
  auto refused = framework::Participant::Create(Secured("hpt_client"));
  EXPECT_FALSE(refused);
}

TEST_F(SecurityTest, ValidateNamesAnExpiredCertificate) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "old", "client", "--start-date", "20200101000000Z", "--end-date",
                    "20210101000000Z"}));
  const std::string problems = Problems(Secured("old"));
  EXPECT_NE(problems.find("security.certificate: certificate '" + Enclave("old", "cert.pem") + "' has expired"),
            std::string::npos)
      << problems;
  // The tool dates the grant with the certificate: it has expired too.
  EXPECT_NE(problems.find("security.permissions: file '" + Enclave("old", "permissions.p7s") +
                          "': the grant of 'CN=old,O=HumanPT' has expired"),
            std::string::npos)
      << problems;
}

TEST_F(SecurityTest, ValidateNamesACertificateNotYetValid) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "early", "client", "--start-date", "20900101000000Z", "--end-date",
                    "20910101000000Z"}));
  const std::string problems = Problems(Secured("early"));
  EXPECT_NE(problems.find("security.certificate: certificate '" + Enclave("early", "cert.pem") + "' is not yet valid"),
            std::string::npos)
      << problems;
  EXPECT_NE(problems.find("security.permissions: file '" + Enclave("early", "permissions.p7s") +
                          "': the grant of 'CN=early,O=HumanPT' is not yet valid"),
            std::string::npos)
      << problems;
}

TEST_F(SecurityTest, ValidateNamesACertificateOfAnotherCa) {
  const std::string other = (dir_ / "other_keystore").string();
  ASSERT_TRUE(Keys({"create-keystore", other}));
  ASSERT_TRUE(Keys({"create-enclave", other, "hpt_client", "client"}));
  ParticipantConfig c = Secured("hpt_client");
  const std::string foreign_cert = (fs::path(other) / "enclaves" / "hpt_client" / "cert.pem").string();
  const std::string foreign_permissions = (fs::path(other) / "enclaves" / "hpt_client" / "permissions.p7s").string();
  c.security.certificate = foreign_cert;
  c.security.private_key = (fs::path(other) / "enclaves" / "hpt_client" / "key.pem").string();
  c.security.permissions = foreign_permissions;
  const std::string problems = Problems(c);
  EXPECT_NE(problems.find("security.certificate: certificate '" + foreign_cert + "'"), std::string::npos) << problems;
  EXPECT_NE(problems.find("is not signed by the identity CA '" + keystore_ + "/ca.cert.pem'"), std::string::npos) << problems;
  EXPECT_NE(problems.find("security.permissions: file '" + foreign_permissions + "' does not verify"), std::string::npos)
      << problems;
}

TEST_F(SecurityTest, ValidateNamesASubjectMismatch) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  ParticipantConfig c = Secured("hpt_client");
  c.security.permissions = Enclave("hpt_server", "permissions.p7s");  // signed, but for another subject
  const std::string problems = Problems(c);
  EXPECT_NE(problems.find("security.permissions: file '" + c.security.permissions +
                          "' grants subject_name 'CN=hpt_server,O=HumanPT', not the subject 'CN=hpt_client,O=HumanPT' "
                          "of certificate '" + Enclave("hpt_client", "cert.pem") + "'"),
            std::string::npos)
      << problems;
}

TEST_F(SecurityTest, ValidateNamesAKeyOfAnotherCertificate) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  ParticipantConfig c = Secured("hpt_client");
  c.security.private_key = Enclave("hpt_server", "key.pem");
  const std::string problems = Problems(c);
  EXPECT_NE(problems.find("security.private_key: key '" + c.security.private_key + "' is not the key of certificate"),
            std::string::npos)
      << problems;
}

TEST_F(SecurityTest, SecuritySectionLoadsFromYaml) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  const fs::path yaml = dir_ / "participant.yaml";
  std::ofstream(yaml) << "transport: loopback\nsecurity:\n  enabled: true\n  keystore: " << keystore_
                      << "\n  enclave: hpt_client\n";
  auto loaded = framework::LoadParticipantConfig(yaml.string());
  ASSERT_TRUE(loaded) << loaded.error().ToString();
  EXPECT_TRUE(loaded->security.enabled);
  EXPECT_EQ(loaded->security.enclave, "hpt_client");
  auto files = loaded->security.ResolveFiles();
  ASSERT_TRUE(files);
  const auto properties = framework::SecurityProperties(*files);
  bool saw_certificate = false;
  for (const auto& [name, value] : properties) {
    if (name == "dds.sec.auth.builtin.PKI-DH.identity_certificate") {
      saw_certificate = true;
      EXPECT_EQ(value, "file://" + Enclave("hpt_client", "cert.pem"));
    }
  }
  EXPECT_TRUE(saw_certificate);
}

TEST_F(SecurityTest, KeysCheckNamesTheWrongFile) {
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_client", "client"}));
  ASSERT_TRUE(Keys({"create-enclave", keystore_, "hpt_server", "server"}));
  std::string out;
  int code = -1;
  ASSERT_TRUE(Keys({"check", keystore_, "hpt_client"}, &out, &code));
  EXPECT_EQ(code, 0) << out;
  fs::copy_file(Enclave("hpt_server", "permissions.p7s"), Enclave("hpt_client", "permissions.p7s"),
                fs::copy_options::overwrite_existing);
  ASSERT_TRUE(Keys({"check", keystore_, "hpt_client"}, &out, &code));
  EXPECT_NE(code, 0) << out;
  EXPECT_NE(out.find("FAIL: " + Enclave("hpt_client", "permissions.p7s") + " grants subject_name 'CN=hpt_server,O=HumanPT'"),
            std::string::npos)
      << out;
}

}  // namespace
}  // namespace hpt
