#pragma once
/// @file
/// The Foxglove WebSocket protocol, subprotocol `foxglove.websocket.v1` (the open specification
/// of foxglove/ws-protocol, docs/spec.md): the server's JSON messages, the parsing of a client's
/// JSON operations, and the binary frames. No sockets here: server.h moves the bytes.
///
/// Every integer of a binary frame is little endian. Server frames: 0x01 message data (u32
/// subscription id, u64 receive time in ns, payload), 0x03 service call response (u32 service
/// id, u32 call id, u32 encoding length, encoding, payload). Client frame: 0x02 service call
/// request (the same layout as the response).
///
/// Errors: a client message that is not JSON, has no string `op`, an unknown `op` or a field of
/// the wrong type is kProtocolError naming the op and the field; the connection stays open and
/// the server answers with a status message (level 2).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "hpt/core/expected.h"

namespace hpt::console {

/// The WebSocket subprotocol the server selects.
inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";

/// One advertised channel.
struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;         ///< "cdr" (HumanPT topics) or "json" (derived topics)
  std::string schema_name;      ///< "hpt::msg::TobState", "foxglove.RawImage", ...
  std::string schema;           ///< OMG IDL text, or a JSON Schema
  std::string schema_encoding;  ///< "omgidl" or "jsonschema"
  /// Each connection keeps only the latest undelivered message of the channel, so a slow browser
  /// drops messages (counted) instead of queueing them: images, and the taught path's scene
  /// (each message the whole path).
  bool latest_only = false;
  /// An image channel: its replaced messages count as dropped images (ConnectionStats), those of
  /// other latest-only channels as superseded.
  bool image = false;
};

/// One advertised service (request and response are JSON objects).
struct Service {
  std::uint32_t id = 0;
  std::string name;  ///< "recording/start", ...
  std::string type;  ///< "hpt_console/Trigger", ...
  std::string request_schema;
  std::string response_schema;
};

/// A parameter value: number, boolean, string or array of numbers (float64_array).
struct Parameter {
  std::string name;
  nlohmann::json value;
};

// The server's JSON messages (text frames).
std::string ServerInfoJson(const std::string& name, const std::vector<std::string>& capabilities,
                           const std::string& session_id);
std::string AdvertiseJson(const std::vector<Channel>& channels);
std::string UnadvertiseJson(const std::vector<std::uint32_t>& channel_ids);
std::string AdvertiseServicesJson(const std::vector<Service>& services);
/// level: 0 info, 1 warning, 2 error.
std::string StatusJson(int level, const std::string& message);
/// `id` empty: no id field.
std::string ParameterValuesJson(const std::vector<Parameter>& parameters, const std::string& id);
std::string ServiceCallFailureJson(std::uint32_t service_id, std::uint32_t call_id, const std::string& message);

// Binary frames.
std::vector<std::uint8_t> MessageDataFrame(std::uint32_t subscription_id, std::uint64_t receive_time_ns,
                                           std::span<const std::uint8_t> payload);
std::vector<std::uint8_t> ServiceCallResponseFrame(std::uint32_t service_id, std::uint32_t call_id,
                                                   std::string_view encoding, std::string_view payload);

// The client's operations.
struct SubscribeOp {
  struct Item {
    std::uint32_t id = 0;
    std::uint32_t channel_id = 0;
  };
  std::vector<Item> subscriptions;
};
struct UnsubscribeOp {
  std::vector<std::uint32_t> subscription_ids;
};
struct GetParametersOp {
  std::vector<std::string> names;  ///< empty: all
  std::string id;
};
struct SetParametersOp {
  std::vector<Parameter> parameters;
  std::string id;
};
struct SubscribeParameterUpdatesOp {
  std::vector<std::string> names;  ///< empty: all
};
struct UnsubscribeParameterUpdatesOp {
  std::vector<std::string> names;  ///< empty: all
};
/// HumanPT's one extension of the protocol, `{"op": "hpt.ready", "subscriptionIds": [...]}`:
/// the client has consumed (shown) a message of each named subscription of a latest-only
/// channel and takes one more per id (an id named twice takes two). From a subscription's first
/// hpt.ready on, the server paces it (server.h "Pacing"). Clients that never send it (the
/// Foxglove app) are served as before.
struct ReadyOp {
  std::vector<std::uint32_t> subscription_ids;
};
using ClientOp = std::variant<SubscribeOp, UnsubscribeOp, GetParametersOp, SetParametersOp,
                              SubscribeParameterUpdatesOp, UnsubscribeParameterUpdatesOp, ReadyOp>;

/// Parses one text frame. Errors: kProtocolError ("not JSON at byte N", "op 'x' is not
/// supported", "subscribe: subscriptions[1].channelId: not an unsigned 32-bit integer").
Expected<ClientOp> ParseClientOp(std::string_view text);

/// A service call request (client binary opcode 0x02).
struct ServiceCallRequest {
  std::uint32_t service_id = 0;
  std::uint32_t call_id = 0;
  std::string encoding;
  std::string payload;
};
/// Parses a binary client frame. Errors: kProtocolError naming the opcode, the byte offset and
/// the length ("binary frame of 7 bytes: a service call request needs at least 13").
Expected<ServiceCallRequest> ParseClientBinary(std::span<const std::uint8_t> frame);

}  // namespace hpt::console
