// hpt_console through Foxglove's own client library (npm @foxglove/ws-protocol, FoxgloveClient,
// on the npm `ws` WebSocket) against a live session over Fast DDS shared memory
// (hpt_console_test_session). The upstream client parses every server message itself, so a
// deviation from the protocol's spec fails here even where the project's own reading of it
// agrees. It subscribes to every advertised channel; every message decodes from its channel's
// schema (CDR with @foxglove/omgidl-serialization from the advertised OMG IDL, JSON against the
// advertised JSON Schema's required shape); it sets the threshold through setParameters and the
// parameter comes back as the blob extractor reports it, which the extractor's own applied-settings
// topic, read on its forwarded channel, confirms; then it sets it back.
// Usage: node foxglove_client_test.mjs <hpt_console> <hpt_console_test_session> <artifacts dir>
// Exit 0 pass, 1 fail, 77 skip (npm packages not installed).
import fs from "node:fs";
import path from "node:path";
import { importOrSkip, check, waitFor, startSession, endSession } from "./harness.mjs";

const { WebSocket } = await importOrSkip("ws");
const wsProtocol = await importOrSkip("@foxglove/ws-protocol");
// The CommonJS build, as Node imports it: the named exports sit on `default`.
const { FoxgloveClient } = wsProtocol.FoxgloveClient ? wsProtocol : wsProtocol.default;
const omgidlParser = (await importOrSkip("@foxglove/omgidl-parser")).default ?? (await import("@foxglove/omgidl-parser"));
const omgidlSer = (await importOrSkip("@foxglove/omgidl-serialization")).default ?? (await import("@foxglove/omgidl-serialization"));

const [consoleBin, sessionBin, artifacts] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
const s = await startSession(consoleBin, sessionBin);
let ok = false;
let client;
try {
  const ws = new WebSocket(`ws://127.0.0.1:${s.port}/?token=${s.token}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  client = new FoxgloveClient({ ws });
  const channels = new Map();  // id -> channel
  const decoders = new Map();  // channel id -> (Uint8Array) => object
  const bySub = new Map();     // subscription id -> channel id
  const counts = new Map();    // topic -> decoded messages
  const last = new Map();      // topic -> last decoded message
  const errors = [];
  let serverInfo;
  const parameters = new Map();
  client.on("error", (e) => errors.push(`client error: ${e}`));
  client.on("serverInfo", (info) => (serverInfo = info));
  client.on("status", (st) => { if (st.level >= 2) errors.push(`status: ${st.message}`); });
  client.on("parameterValues", ({ parameters: ps }) => { for (const p of ps) parameters.set(p.name, p.value); });
  client.on("advertise", (list) => {
    for (const c of list) {
      channels.set(c.id, c);
      if (c.encoding === "cdr") {
        check(c.schemaEncoding === "omgidl", `${c.topic}: schema encoding ${c.schemaEncoding}`);
        const reader = new omgidlSer.MessageReader(c.schemaName, omgidlParser.parseIDL(c.schema));
        decoders.set(c.id, (data) => reader.readMessage(data));
      } else {
        check(c.encoding === "json" && c.schemaEncoding === "jsonschema", `${c.topic}: ${c.encoding}/${c.schemaEncoding}`);
        const schema = JSON.parse(c.schema);
        decoders.set(c.id, (data) => {
          const m = JSON.parse(new TextDecoder().decode(data));
          for (const key of Object.keys(schema.properties ?? {})) {
            if (!(key in m) && (schema.required ?? []).includes(key)) throw new Error(`${c.topic}: no '${key}'`);
          }
          return m;
        });
      }
      bySub.set(client.subscribe(c.id), c.id);
    }
  });
  client.on("message", ({ subscriptionId, data }) => {
    const c = channels.get(bySub.get(subscriptionId));
    if (!c) { errors.push(`a message on subscription ${subscriptionId}, which was never made`); return; }
    try {
      const m = decoders.get(c.id)(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
      counts.set(c.topic, (counts.get(c.topic) ?? 0) + 1);
      last.set(c.topic, m);
    } catch (e) {
      errors.push(`${c.topic}: ${e.message}`);
    }
  });
  await waitFor(() => serverInfo, "serverInfo");
  check(serverInfo.capabilities.includes("parameters") && serverInfo.supportedEncodings?.length !== 0,
        `serverInfo: ${JSON.stringify(serverInfo)}`);
  const live = ["hpt/vision/complex_image_vga", "hpt/vision/blobs", "hpt/vision/tob_state", "hpt/robot/state",
                "hpt_console/image", "hpt_console/blobs", "hpt_console/frames", "hpt_console/state"];
  await waitFor(() => live.every((t) => (counts.get(t) ?? 0) >= 3), "three decoded messages on each live channel");
  const image = last.get("hpt/vision/complex_image_vga");
  check(image.width === 640 && image.height === 480 && image.data.length === 307200, `image ${image.width}x${image.height}`);
  check(last.get("hpt/vision/blobs").blobs.length === 6, "the live blob set has not six blobs");

  // The threshold through setParameters: the value the extractor reports, on the parameter and
  // on the extractor's applied-settings topic.
  const applied = "hpt/vision/extractor_settings_applied";
  await waitFor(() => [...channels.values()].some((c) => c.topic === applied), `the channel of ${applied}`);
  client.subscribeParameterUpdates(["extractor.threshold_dn"]);
  client.setParameters([{ name: "extractor.threshold_dn", value: 200 }], "set-200");
  await waitFor(() => parameters.get("extractor.threshold_dn") === 200, "the threshold parameter at 200");
  await waitFor(() => last.get(applied)?.threshold_dn === 200, `${applied} reporting 200`);
  client.setParameters([{ name: "extractor.threshold_dn", value: 128 }], "set-128");
  await waitFor(() => parameters.get("extractor.threshold_dn") === 128 && last.get(applied)?.threshold_dn === 128,
                "the threshold back at 128");
  check(errors.length === 0, `errors: ${errors.join("; ")}`);
  const silent = [...channels.values()].filter((c) => !counts.has(c.topic)).map((c) => c.topic);
  const total = [...counts.values()].reduce((a, b) => a + b, 0);
  console.log(`FoxgloveClient: ${channels.size} channels subscribed, ${total} messages decoded on ${counts.size} ` +
              `(silent: ${silent.join(", ") || "none"}); threshold 200 and back to 128, as the extractor reported`);
  ok = true;
} finally {
  if (client) client.close();
  await endSession(s, ok, path.join(artifacts, "foxglove_client_console.log"));
}
