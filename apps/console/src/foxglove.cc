#include "hpt/console/foxglove.h"

#include <limits>

namespace hpt::console {

using nlohmann::json;

namespace {

void PutU32(std::vector<std::uint8_t>* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void PutU64(std::vector<std::uint8_t>* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint32_t GetU32(std::span<const std::uint8_t> b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(b[at + static_cast<std::size_t>(i)]) << (8 * i);
  return v;
}

Error Bad(const std::string& what) { return Error{ErrorCode::kProtocolError, what}; }

Expected<std::uint32_t> U32(const json& j, const std::string& where) {
  if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<std::int64_t>() >= 0)) {
    return Unexpected(Bad(where + ": " + j.dump() + " is not an unsigned 32-bit integer"));
  }
  const auto v = j.get<std::uint64_t>();
  if (v > std::numeric_limits<std::uint32_t>::max()) {
    return Unexpected(Bad(where + ": " + j.dump() + " is not an unsigned 32-bit integer"));
  }
  return static_cast<std::uint32_t>(v);
}

Expected<const json*> Field(const json& o, const char* key, const std::string& op) {
  auto it = o.find(key);
  if (it == o.end()) return Unexpected(Bad(op + ": missing field '" + key + "'"));
  return &*it;
}

// The array `subscriptionIds` of op `op` (unsubscribe, hpt.ready).
Expected<std::vector<std::uint32_t>> SubscriptionIds(const json& o, const std::string& op) {
  HPT_ASSIGN_OR_RETURN(const json* ids, Field(o, "subscriptionIds", op));
  if (!ids->is_array()) return Unexpected(Bad(op + ": subscriptionIds: not an array"));
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < ids->size(); ++i) {
    HPT_ASSIGN_OR_RETURN(auto v, U32((*ids)[i], op + ": subscriptionIds[" + std::to_string(i) + "]"));
    out.push_back(v);
  }
  return out;
}

Expected<std::vector<std::string>> Names(const json& o, const std::string& op) {
  std::vector<std::string> names;
  auto it = o.find("parameterNames");
  if (it == o.end()) return names;
  if (!it->is_array()) return Unexpected(Bad(op + ": parameterNames: not an array"));
  for (std::size_t i = 0; i < it->size(); ++i) {
    if (!(*it)[i].is_string()) {
      return Unexpected(Bad(op + ": parameterNames[" + std::to_string(i) + "]: " + (*it)[i].dump() + " is not a string"));
    }
    names.push_back((*it)[i].get<std::string>());
  }
  return names;
}

Expected<std::string> OptionalId(const json& o, const std::string& op) {
  auto it = o.find("id");
  if (it == o.end()) return std::string();
  if (!it->is_string()) return Unexpected(Bad(op + ": id: " + it->dump() + " is not a string"));
  return it->get<std::string>();
}

}  // namespace

std::string ServerInfoJson(const std::string& name, const std::vector<std::string>& capabilities,
                           const std::string& session_id) {
  json j = {{"op", "serverInfo"}, {"name", name}, {"capabilities", capabilities},
            {"supportedEncodings", json::array({"json"})}, {"metadata", json::object()}, {"sessionId", session_id}};
  return j.dump();
}

std::string AdvertiseJson(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const Channel& c : channels) {
    list.push_back({{"id", c.id}, {"topic", c.topic}, {"encoding", c.encoding}, {"schemaName", c.schema_name},
                    {"schema", c.schema}, {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string UnadvertiseJson(const std::vector<std::uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string AdvertiseServicesJson(const std::vector<Service>& services) {
  json list = json::array();
  for (const Service& s : services) {
    list.push_back({{"id", s.id}, {"name", s.name}, {"type", s.type}, {"requestSchema", s.request_schema},
                    {"responseSchema", s.response_schema}});
  }
  return json{{"op", "advertiseServices"}, {"services", list}}.dump();
}

std::string StatusJson(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

std::string ParameterValuesJson(const std::vector<Parameter>& parameters, const std::string& id) {
  json list = json::array();
  for (const Parameter& p : parameters) {
    json e = {{"name", p.name}, {"value", p.value}};
    if (p.value.is_array()) e["type"] = "float64_array";
    list.push_back(std::move(e));
  }
  json j = {{"op", "parameterValues"}, {"parameters", list}};
  if (!id.empty()) j["id"] = id;
  return j.dump();
}

std::string ServiceCallFailureJson(std::uint32_t service_id, std::uint32_t call_id, const std::string& message) {
  return json{{"op", "serviceCallFailure"}, {"serviceId", service_id}, {"callId", call_id}, {"message", message}}
      .dump();
}

std::vector<std::uint8_t> MessageDataFrame(std::uint32_t subscription_id, std::uint64_t receive_time_ns,
                                           std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> out;
  out.reserve(13 + payload.size());
  out.push_back(0x01);
  PutU32(&out, subscription_id);
  PutU64(&out, receive_time_ns);
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

std::vector<std::uint8_t> ServiceCallResponseFrame(std::uint32_t service_id, std::uint32_t call_id,
                                                   std::string_view encoding, std::string_view payload) {
  std::vector<std::uint8_t> out;
  out.reserve(13 + encoding.size() + payload.size());
  out.push_back(0x03);
  PutU32(&out, service_id);
  PutU32(&out, call_id);
  PutU32(&out, static_cast<std::uint32_t>(encoding.size()));
  out.insert(out.end(), encoding.begin(), encoding.end());
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

Expected<ClientOp> ParseClientOp(std::string_view text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    return Unexpected(Bad("a text frame of " + std::to_string(text.size()) + " bytes is not JSON at byte " +
                          std::to_string(e.byte)));
  }
  if (!j.is_object()) return Unexpected(Bad("a text frame is not a JSON object"));
  auto op_it = j.find("op");
  if (op_it == j.end() || !op_it->is_string()) return Unexpected(Bad("a JSON message has no string field 'op'"));
  const std::string op = op_it->get<std::string>();
  if (op == "subscribe") {
    HPT_ASSIGN_OR_RETURN(const json* subs, Field(j, "subscriptions", op));
    if (!subs->is_array()) return Unexpected(Bad("subscribe: subscriptions: not an array"));
    SubscribeOp s;
    for (std::size_t i = 0; i < subs->size(); ++i) {
      const std::string where = "subscribe: subscriptions[" + std::to_string(i) + "]";
      const json& e = (*subs)[i];
      if (!e.is_object()) return Unexpected(Bad(where + ": not an object"));
      HPT_ASSIGN_OR_RETURN(const json* id, Field(e, "id", where));
      HPT_ASSIGN_OR_RETURN(const json* ch, Field(e, "channelId", where));
      HPT_ASSIGN_OR_RETURN(auto idv, U32(*id, where + ".id"));
      HPT_ASSIGN_OR_RETURN(auto chv, U32(*ch, where + ".channelId"));
      s.subscriptions.push_back({idv, chv});
    }
    return ClientOp{s};
  }
  if (op == "unsubscribe") {
    UnsubscribeOp u;
    HPT_ASSIGN_OR_RETURN(u.subscription_ids, SubscriptionIds(j, op));
    return ClientOp{u};
  }
  if (op == "hpt.ready") {
    ReadyOp r;
    HPT_ASSIGN_OR_RETURN(r.subscription_ids, SubscriptionIds(j, op));
    return ClientOp{r};
  }
  if (op == "getParameters") {
    GetParametersOp g;
    HPT_ASSIGN_OR_RETURN(g.names, Names(j, op));
    HPT_ASSIGN_OR_RETURN(g.id, OptionalId(j, op));
    return ClientOp{g};
  }
  if (op == "setParameters") {
    HPT_ASSIGN_OR_RETURN(const json* ps, Field(j, "parameters", op));
    if (!ps->is_array()) return Unexpected(Bad("setParameters: parameters: not an array"));
    SetParametersOp s;
    for (std::size_t i = 0; i < ps->size(); ++i) {
      const std::string where = "setParameters: parameters[" + std::to_string(i) + "]";
      const json& e = (*ps)[i];
      if (!e.is_object()) return Unexpected(Bad(where + ": not an object"));
      HPT_ASSIGN_OR_RETURN(const json* name, Field(e, "name", where));
      if (!name->is_string()) return Unexpected(Bad(where + ".name: " + name->dump() + " is not a string"));
      auto v = e.find("value");
      if (v == e.end()) return Unexpected(Bad(where + ": no value (unsetting a parameter is not supported)"));
      s.parameters.push_back({name->get<std::string>(), *v});
    }
    HPT_ASSIGN_OR_RETURN(s.id, OptionalId(j, op));
    return ClientOp{s};
  }
  if (op == "subscribeParameterUpdates") {
    SubscribeParameterUpdatesOp s;
    HPT_ASSIGN_OR_RETURN(s.names, Names(j, op));
    return ClientOp{s};
  }
  if (op == "unsubscribeParameterUpdates") {
    UnsubscribeParameterUpdatesOp u;
    HPT_ASSIGN_OR_RETURN(u.names, Names(j, op));
    return ClientOp{u};
  }
  return Unexpected(Bad("op '" + op + "' is not supported by this server"));
}

Expected<ServiceCallRequest> ParseClientBinary(std::span<const std::uint8_t> frame) {
  if (frame.empty()) return Unexpected(Bad("an empty binary frame"));
  if (frame[0] != 0x02) {
    return Unexpected(Bad("binary opcode " + std::to_string(frame[0]) + " is not supported (only 2, service call request)"));
  }
  if (frame.size() < 13) {
    return Unexpected(Bad("binary frame of " + std::to_string(frame.size()) +
                          " bytes: a service call request needs at least 13"));
  }
  ServiceCallRequest r;
  r.service_id = GetU32(frame, 1);
  r.call_id = GetU32(frame, 5);
  const std::uint32_t n = GetU32(frame, 9);
  if (n > frame.size() - 13) {
    return Unexpected(Bad("service call request: encoding length " + std::to_string(n) + " at byte 9 runs past the " +
                          std::to_string(frame.size()) + "-byte frame"));
  }
  r.encoding.assign(reinterpret_cast<const char*>(frame.data()) + 13, n);
  r.payload.assign(reinterpret_cast<const char*>(frame.data()) + 13 + n, frame.size() - 13 - n);
  return r;
}

}  // namespace hpt::console
