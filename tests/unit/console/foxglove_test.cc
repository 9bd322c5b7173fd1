// The Foxglove WebSocket protocol pieces of hpt_console (apps/console/include/hpt/console/foxglove.h)
// against the specification's layouts: little-endian binary frames, the JSON fields, and a clear
// refusal for every malformed client message.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "hpt/console/foxglove.h"
#include "hpt/console/server.h"

namespace hpt::console {
namespace {

using nlohmann::json;

TEST(FoxgloveProtocolTest, MessageDataFrameIsOpcodeSubscriptionTimeAndPayloadLittleEndian) {
  const std::vector<std::uint8_t> payload = {0x00, 0x01, 0x00, 0x00, 0xaa};
  const auto f = MessageDataFrame(0x01020304u, 0x1122334455667788ull, payload);
  ASSERT_EQ(f.size(), 13u + payload.size());
  EXPECT_EQ(f[0], 0x01);
  EXPECT_EQ(f[1], 0x04);
  EXPECT_EQ(f[4], 0x01);
  EXPECT_EQ(f[5], 0x88);
  EXPECT_EQ(f[12], 0x11);
  EXPECT_EQ(f[13 + 4], 0xaa);
}

TEST(FoxgloveProtocolTest, ServiceCallRequestAndResponseShareTheirLayout) {
  const auto response = ServiceCallResponseFrame(7, 9, "json", R"({"ok":true})");
  EXPECT_EQ(response[0], 0x03);
  std::vector<std::uint8_t> request = response;
  request[0] = 0x02;
  auto call = ParseClientBinary(request);
  ASSERT_TRUE(call) << call.error().message;
  EXPECT_EQ(call->service_id, 7u);
  EXPECT_EQ(call->call_id, 9u);
  EXPECT_EQ(call->encoding, "json");
  EXPECT_EQ(call->payload, R"({"ok":true})");
}

TEST(FoxgloveProtocolTest, MalformedBinaryFramesAreRefusedNamingTheProblem) {
  EXPECT_NE(ParseClientBinary(std::vector<std::uint8_t>{0x02, 1, 0}).error().message.find("needs at least 13"),
            std::string::npos);
  EXPECT_NE(ParseClientBinary(std::vector<std::uint8_t>{0x05}).error().message.find("binary opcode 5"),
            std::string::npos);
  std::vector<std::uint8_t> long_encoding(13, 0);
  long_encoding[0] = 0x02;
  long_encoding[9] = 200;  // an encoding of 200 bytes in a 13-byte frame
  const auto e = ParseClientBinary(long_encoding);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("encoding length 200 at byte 9"), std::string::npos) << e.error().message;
}

TEST(FoxgloveProtocolTest, ServerMessagesCarryTheSpecificationsFields) {
  const json info = json::parse(ServerInfoJson("hpt_console", {"parameters", "services"}, "s1"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["capabilities"], json::array({"parameters", "services"}));
  EXPECT_EQ(info["sessionId"], "s1");
  Channel c;
  c.id = 3;
  c.topic = "hpt/vision/blobs";
  c.encoding = "cdr";
  c.schema_name = "hpt::msg::BlobSet";
  c.schema = "struct BlobSet {};";
  c.schema_encoding = "omgidl";
  const json adv = json::parse(AdvertiseJson({c}));
  EXPECT_EQ(adv["channels"][0]["id"], 3);
  EXPECT_EQ(adv["channels"][0]["schemaEncoding"], "omgidl");
  EXPECT_EQ(adv["channels"][0]["schemaName"], "hpt::msg::BlobSet");
  const json values = json::parse(ParameterValuesJson({{"a", 1}, {"b", json::array({1.0, 2.0})}}, "r1"));
  EXPECT_EQ(values["id"], "r1");
  EXPECT_EQ(values["parameters"][1]["type"], "float64_array");
  EXPECT_FALSE(json::parse(ParameterValuesJson({}, "")).contains("id"));
}

TEST(FoxgloveProtocolTest, ClientOperationsParse) {
  auto sub = ParseClientOp(R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]})");
  ASSERT_TRUE(sub) << sub.error().message;
  const auto& s = std::get<SubscribeOp>(*sub);
  ASSERT_EQ(s.subscriptions.size(), 2u);
  EXPECT_EQ(s.subscriptions[1].channel_id, 5u);
  auto set = ParseClientOp(R"({"op":"setParameters","parameters":[{"name":"x","value":3}],"id":"q"})");
  ASSERT_TRUE(set) << set.error().message;
  EXPECT_EQ(std::get<SetParametersOp>(*set).id, "q");
  EXPECT_EQ(std::get<SetParametersOp>(*set).parameters[0].value, 3);
  auto get = ParseClientOp(R"({"op":"getParameters","parameterNames":[]})");
  ASSERT_TRUE(get);
  EXPECT_TRUE(std::get<GetParametersOp>(*get).names.empty());
  // HumanPT's pacing extension: an id named twice takes two messages.
  auto ready = ParseClientOp(R"({"op":"hpt.ready","subscriptionIds":[4,4,7]})");
  ASSERT_TRUE(ready) << ready.error().message;
  EXPECT_EQ(std::get<ReadyOp>(*ready).subscription_ids, (std::vector<std::uint32_t>{4, 4, 7}));
}

TEST(FoxgloveProtocolTest, MalformedClientMessagesAreRefusedNamingTheField) {
  const std::pair<const char*, const char*> cases[] = {
      {"{nope", "not JSON at byte"},
      {"[1,2]", "not a JSON object"},
      {R"({"op":7})", "no string field 'op'"},
      {R"({"op":"advertise","channels":[]})", "op 'advertise' is not supported"},
      {R"({"op":"subscribe"})", "subscribe: missing field 'subscriptions'"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":4294967296}]})",
       "subscriptions[0].channelId: 4294967296 is not an unsigned 32-bit integer"},
      {R"({"op":"subscribe","subscriptions":[{"id":"a","channelId":1}]})", "subscriptions[0].id: \"a\""},
      {R"({"op":"unsubscribe","subscriptionIds":[1,-2]})", "subscriptionIds[1]: -2"},
      {R"({"op":"hpt.ready"})", "hpt.ready: missing field 'subscriptionIds'"},
      {R"({"op":"hpt.ready","subscriptionIds":3})", "hpt.ready: subscriptionIds: not an array"},
      {R"({"op":"hpt.ready","subscriptionIds":[1.5]})", "hpt.ready: subscriptionIds[0]: 1.5 is not an unsigned"},
      {R"({"op":"setParameters","parameters":[{"name":"x"}]})", "parameters[0]: no value"},
      {R"({"op":"getParameters","parameterNames":[1]})", "parameterNames[0]: 1 is not a string"},
      {R"({"op":"getParameters","id":5})", "id: 5 is not a string"},
  };
  for (const auto& [text, expected] : cases) {
    const auto op = ParseClientOp(text);
    ASSERT_FALSE(op) << text;
    EXPECT_EQ(op.error().code, ErrorCode::kProtocolError);
    EXPECT_NE(op.error().message.find(expected), std::string::npos) << text << " -> " << op.error().message;
  }
}

// The session token and the allowed origins are checked before the server listens.
TEST(ConsoleServerOptionsTest, TokenAndOriginsAreValidatedNamingTheValue) {
  ServerOptions o;
  o.token = "0123456789abcdef";
  EXPECT_TRUE(o.Validate());
  o.token = "short";
  auto st = o.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("token"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("'short'"), std::string::npos) << st.error().message;
  o.token = "has space in it";
  EXPECT_FALSE(o.Validate());
  o.token = "0123456789abcdef";
  o.allowed_origins = {"https://app.foxglove.dev", "app.foxglove.dev/path"};
  st = o.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("allowed_origins[1]"), std::string::npos) << st.error().message;
  EXPECT_EQ(st.error().message.find("allowed_origins[0]"), std::string::npos) << st.error().message;
}

TEST(ConsoleServerOptionsTest, RandomTokensAreValidAndDiffer) {
  auto a = RandomToken();
  auto b = RandomToken();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->size(), 32u);
  EXPECT_NE(*a, *b);
  ServerOptions o;
  o.token = *a;
  EXPECT_TRUE(o.Validate());
}

}  // namespace
}  // namespace hpt::console
