// hpt_console over the Foxglove WebSocket protocol, spoken by an independent client (npm `ws`)
// against a live session over Fast DDS shared memory (hpt_console_test_session: the real
// grabber twin, blob extractor, tracker, PBVS and path store). Checks: serverInfo; every HumanPT
// topic advertised as cdr/omgidl with an IDL schema the upstream parser reads; every subscribed
// CDR message decodes from that schema; the derived Foxglove channels; parameters set through the
// protocol reach the components and come back as what they report (the threshold's effect on
// the blob count included); the blobs named A, B, C, left and right, D drawn; bad input refused with a status, nothing applied; the services; a
// slow client drops images while another keeps receiving; a client killed mid-frame; a paced
// client (hpt.ready) is sent images only against its credits. Access: a
// foreign Origin is refused with 403 before the upgrade, a missing or wrong session token is told
// and closed (1008) before any advertisement, /api/stats needs the token; one connection controls,
// a second is read-only (its setParameters and service calls refused) until it takes control, and
// control returns when it goes.
// Usage: node protocol_test.mjs <hpt_console> <hpt_console_test_session> <artifacts dir>
// Exit 0 pass, 1 fail, 77 skip (npm packages not installed).
import fs from "node:fs";
import path from "node:path";
import { importOrSkip, check, waitFor, startSession, stopSession, Client, httpJson } from "./harness.mjs";

const { WebSocket } = await importOrSkip("ws");
const omgidlParser = (await importOrSkip("@foxglove/omgidl-parser")).default ?? (await import("@foxglove/omgidl-parser"));
const omgidlSer = (await importOrSkip("@foxglove/omgidl-serialization")).default ?? (await import("@foxglove/omgidl-serialization"));

const [consoleBin, sessionBin, artifacts] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
const s = await startSession(consoleBin, sessionBin, ["--save-dir", path.join(artifacts, "saved")]);
const url = `ws://127.0.0.1:${s.port}/?token=${s.token}`;
let ok = false;
try {
  // A foreign Origin (a web page elsewhere): refused before the upgrade, with the reason.
  const evil = new WebSocket(url, ["foxglove.websocket.v1"], { origin: "http://evil.example" });
  const evilResult = await new Promise((resolve) => {
    evil.on("open", () => resolve({ status: "open" }));
    evil.on("error", () => {});
    evil.on("unexpected-response", (req, res) => {
      let body = "";
      res.on("data", (d) => (body += d));
      res.on("end", () => resolve({ status: res.statusCode, body }));
    });
  });
  check(evilResult.status === 403 && /Origin 'http:\/\/evil\.example' is not allowed/.test(evilResult.body),
        `a foreign Origin: ${JSON.stringify(evilResult)}`);
  // The console's own page's Origin is admitted.
  const own = new Client(WebSocket, url, { origin: `http://127.0.0.1:${s.port}` });
  await own.opened;
  await waitFor(() => own.find((j) => j.op === "serverInfo"), "serverInfo for the console's own Origin");
  own.ws.close();
  await own.closed;
  // A missing and a wrong token: one error status, then closed with 1008; nothing advertised.
  for (const [u, why] of [[`ws://127.0.0.1:${s.port}/`, /session token missing/],
                          [`ws://127.0.0.1:${s.port}/?token=${s.token}x`, /session token wrong/]]) {
    const t = new Client(WebSocket, u);
    await t.opened;
    const closed = await t.closed;
    check(closed.code === 1008 && why.test(closed.reason), `closed ${closed.code} '${closed.reason}' for ${u}`);
    check(t.json.length === 1 && t.json[0].op === "status" && t.json[0].level === 2 && why.test(t.json[0].message),
          `a refused connection got ${JSON.stringify(t.json)}`);
  }
  const statsNoToken = await httpJson(s.port, "/api/stats");
  check(statsNoToken.httpStatus === 403 && /session token missing/.test(statsNoToken.error),
        `/api/stats without the token: ${statsNoToken.httpStatus} ${JSON.stringify(statsNoToken)}`);
  const statsEvil = await httpJson(s.port, "/api/stats", s.token, { Origin: "http://evil.example" });
  check(statsEvil.httpStatus === 403 && /is not allowed/.test(statsEvil.error), `/api/stats from a foreign Origin: ${statsEvil.httpStatus}`);
  console.log("access: foreign Origin 403, missing and wrong token closed 1008, /api/stats 403 without the token");

  // A client that offers no foxglove subprotocol is refused.
  const bare = new WebSocket(url);
  bare.on("error", () => {});
  const bareResult = await new Promise((resolve) => {
    bare.on("open", () => resolve("open"));
    bare.on("error", () => resolve("refused"));
    bare.on("unexpected-response", () => resolve("refused"));
  });
  check(bareResult === "refused", `a client without the foxglove subprotocol was accepted (${bareResult})`);

  const a = new Client(WebSocket, url);
  await a.opened;
  check(a.ws.protocol === "foxglove.websocket.v1", `subprotocol selected: '${a.ws.protocol}'`);
  await waitFor(() => a.find((j) => j.op === "serverInfo"), "serverInfo");
  await waitFor(() => a.control()?.level === 0, "A's control status (the first connection controls)");
  check(a.control().level === 0 && /controls the console/.test(a.control().message), `A: ${a.control().message}`);
  const info = a.json[0];
  check(info.op === "serverInfo", `the first message is ${info.op}, not serverInfo`);
  for (const cap of ["parameters", "parametersSubscribe", "services"]) {
    check(info.capabilities.includes(cap), `serverInfo lacks capability ${cap}: ${JSON.stringify(info.capabilities)}`);
  }
  const services = await (async () => {
    await waitFor(() => a.find((j) => j.op === "advertiseServices"), "advertiseServices");
    return a.find((j) => j.op === "advertiseServices").services;
  })();
  const serviceId = (name) => services.find((x) => x.name === name)?.id;
  for (const n of ["recording/start", "recording/stop", "path/save", "mcap/start", "mcap/stop", "session/play_back",
                   "console/take_control"]) {
    check(serviceId(n) !== undefined, `service ${n} not advertised`);
  }

  // Every topic of the live session, as cdr with its IDL.
  const cdrTopics = ["hpt/vision/complex_image_vga", "hpt/vision/blobs", "hpt/vision/tob_state", "hpt/robot/state",
                     "hpt/vision/extractor_settings_applied", "hpt/teach/controller_settings_applied",
                     "hpt/teach/controller_status", "hpt/robot/screw", "hpt/teach/path_point"];
  await waitFor(() => cdrTopics.every((t) => a.channel(t)), `advertisements of ${cdrTopics.join(", ")}`);
  const readers = new Map();
  for (const c of a.channels.values()) {
    if (c.encoding === "json") continue;
    check(c.encoding === "cdr" && c.schemaEncoding === "omgidl", `${c.topic}: ${c.encoding}/${c.schemaEncoding}`);
    check(c.topic.startsWith("hpt/"), `a cdr channel outside hpt/: ${c.topic}`);
    const short = c.schemaName.split("::").pop();
    check(c.schema.includes(`struct ${short}`), `${c.topic}: the schema does not define ${short}`);
    readers.set(c.id, new omgidlSer.MessageReader(c.schemaName, omgidlParser.parseIDL(c.schema)));
  }
  for (const t of ["hpt_console/image", "hpt_console/blobs", "hpt_console/frames", "hpt_console/taught_path",
                   "hpt_console/state"]) {
    const c = a.channel(t);
    check(c && c.encoding === "json" && c.schemaEncoding === "jsonschema", `derived channel ${t}: ${JSON.stringify(c)}`);
    JSON.parse(c.schema);
  }
  check(a.channel("hpt_console/image").schemaName === "foxglove.RawImage", "image schema name");
  check(a.channel("hpt_console/blobs").schemaName === "foxglove.ImageAnnotations", "blobs schema name");
  check(a.channel("hpt_console/frames").schemaName === "foxglove.FrameTransforms", "frames schema name");
  check(a.channel("hpt_console/taught_path").schemaName === "foxglove.SceneUpdate", "path schema name");

  // Bad input, each answered by an error status; nothing breaks.
  const statusCount = () => a.json.filter((j) => j.op === "status" && j.level === 2).length;
  const expectStatus = async (send, pattern, what) => {
    const before = statusCount();
    send();
    await waitFor(() => statusCount() > before, `an error status for ${what}`);
    const st = a.json.filter((j) => j.op === "status" && j.level === 2).at(-1);
    check(pattern.test(st.message), `${what}: status '${st.message}' does not match ${pattern}`);
  };
  await expectStatus(() => a.send("{not json"), /not JSON at byte/, "malformed JSON");
  await expectStatus(() => a.send({ op: "frobnicate" }), /op 'frobnicate' is not supported/, "an unknown op");
  await expectStatus(() => a.send({ op: "subscribe", subscriptions: [{ id: 900, channelId: 99999 }] }),
                     /channel 99999 is not advertised/, "an unknown channel");
  await expectStatus(() => a.send({ op: "subscribe", subscriptions: [{ id: -1, channelId: 1 }] }),
                     /subscriptions\[0\]\.id: -1 is not an unsigned 32-bit integer/, "a negative id");
  await expectStatus(() => a.send(JSON.stringify({ op: "getParameters", pad: "x".repeat(2 << 20) })),
                     /more than 1048576 bytes/, "an oversized message");
  await expectStatus(() => a.ws.send(Buffer.from([0x02, 1, 0, 0])), /needs at least 13/, "a short binary frame");

  // Subscribe to every channel; every CDR message decodes from its schema.
  for (const c of a.channels.values()) a.subscribe(c.id);
  await waitFor(() => ["hpt/vision/complex_image_vga", "hpt/vision/blobs", "hpt/vision/tob_state", "hpt/robot/state",
                       "hpt_console/image", "hpt_console/blobs", "hpt_console/frames", "hpt_console/state"]
                        .every((t) => a.count(t) >= 3), "messages on the live channels");
  let decoded = 0;
  for (const c of a.channels.values()) {
    if (c.encoding !== "cdr") continue;
    for (const m of a.data.get(a.subOf.get(c.id)) ?? []) {
      readers.get(c.id).readMessage(m.payload);
      ++decoded;
    }
  }
  const img = readers.get(a.channel("hpt/vision/complex_image_vga").id).readMessage(a.last("hpt/vision/complex_image_vga").payload);
  check(img.width === 640 && img.height === 480 && img.data.length === 307200, `image ${img.width}x${img.height}`);
  const blobs = readers.get(a.channel("hpt/vision/blobs").id).readMessage(a.last("hpt/vision/blobs").payload);
  check(blobs.blobs.length === 6, `${blobs.blobs.length} blobs, not 6`);
  const tob = readers.get(a.channel("hpt/vision/tob_state").id).readMessage(a.last("hpt/vision/tob_state").payload);
  check(tob.sources_seen === 3 && tob.status === 1, `TOB status ${tob.status}, ${tob.sources_seen} sources`);
  check(Math.abs(tob.c_g.z_mm - 620) < 2, `TOB z in C ${tob.c_g.z_mm} mm, not 620`);
  const raw = JSON.parse(a.last("hpt_console/image").payload.toString());
  check(raw.encoding === "mono8" && raw.width === 640 && Buffer.from(raw.data, "base64").length === 307200,
        "foxglove.RawImage: mono8 640x480 with 307200 bytes");
  // The annotations name the blobs A, B, C and left/right from the tracker's pose, and draw D.
  const annList = a.data.get(a.subOf.get(a.channel("hpt_console/blobs").id)).map((m) => JSON.parse(m.payload.toString()));
  const blobLabels = (x) => x.texts.map((t) => t.text).filter((t) => !t.startsWith("D-")).sort().join();
  const ann = annList.filter((x) => blobLabels(x) === "A-L,A-R,B-L,B-R,C-L,C-R").at(-1);
  check(ann && ann.circles.length === 6, `annotations: ${annList.map(blobLabels).join(" | ")}`);
  const at = Object.fromEntries(ann.texts.map((t, i) => [t.text, i < ann.circles.length ? ann.circles[i].position : t.position]));
  const dist = (p, q) => Math.hypot(p.x - q.x, p.y - q.y);
  for (const src of ["A", "B", "C"]) {
    // The two views of one source lie on one scan line, the left view at larger u.
    check(Math.abs(at[`${src}-L`].y - at[`${src}-R`].y) < 3 && at[`${src}-L`].x > at[`${src}-R`].x,
          `${src}: left ${JSON.stringify(at[`${src}-L`])}, right ${JSON.stringify(at[`${src}-R`])}`);
  }
  // A is the apex opposite the TOB's short side BC (the default model: |AB| = |AC| = 47 mm, |BC| = 30 mm).
  check(dist(at["A-R"], at["B-R"]) > dist(at["B-R"], at["C-R"]) && dist(at["A-R"], at["C-R"]) > dist(at["B-R"], at["C-R"]),
        "A is not the apex of the imaged triangle");
  const crosses = ann.points.filter((p) => p.type === 4 && p.points.length === 4);
  check(crosses.length === 2 && ann.texts.some((t) => t.text === "D-L") && ann.texts.some((t) => t.text === "D-R"),
        `D: ${JSON.stringify(ann.points)}`);
  const frames = JSON.parse(a.last("hpt_console/frames").payload.toString());
  check(frames.transforms.some((x) => x.parent_frame_id === "W" && x.child_frame_id === "G"), "no W->G transform");
  // The tree W -> F -> C -> G_in_C lands on W -> G: the composed transform equals the direct one.
  const tf = (p, c) => frames.transforms.find((x) => x.parent_frame_id === p && x.child_frame_id === c);
  const qmul = (a, b) => ({ w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                            y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w });
  const rotate = (q, v) => { const r = qmul(qmul(q, { w: 0, ...v }), { w: q.w, x: -q.x, y: -q.y, z: -q.z }); return { x: r.x, y: r.y, z: r.z }; };
  const compose = (a, b) => { const t = rotate(a.rotation, b.translation);
    return { translation: { x: a.translation.x + t.x, y: a.translation.y + t.y, z: a.translation.z + t.z },
             rotation: qmul(a.rotation, b.rotation) }; };
  check(tf("W", "F") && tf("F", "C") && tf("C", "G_in_C"), `the frames: ${frames.transforms.map((x) => `${x.parent_frame_id}->${x.child_frame_id}`)}`);
  const wg = compose(compose(tf("W", "F"), tf("F", "C")), tf("C", "G_in_C")), direct = tf("W", "G");
  const dq = Math.abs(wg.rotation.w * direct.rotation.w + wg.rotation.x * direct.rotation.x + wg.rotation.y * direct.rotation.y +
                      wg.rotation.z * direct.rotation.z);
  check(Math.hypot(wg.translation.x - direct.translation.x, wg.translation.y - direct.translation.y,
                   wg.translation.z - direct.translation.z) < 1e-6 && dq > 1 - 1e-9,
        `W->F->C->G_in_C ${JSON.stringify(wg)} is not W->G ${JSON.stringify(direct)}`);
  const st = JSON.parse(a.last("hpt_console/state").payload.toString());
  check(st.image_seq_gaps === 0 && st.image_fps > 0, `state: fps ${st.image_fps}, ${st.image_seq_gaps} frames lost upstream`);
  console.log(`decoded ${decoded} CDR messages on ${readers.size} channels; image 640x480, 6 blobs labelled A-L..C-R, ` +
              `D drawn, TOB z ${tob.c_g.z_mm.toFixed(2)} mm; ${st.image_fps.toFixed(1)} fps, ${st.image_seq_gaps} frames lost`);

  // Parameters: read back from the components.
  const paramReply = async (msg) => {
    a.send(msg);
    await waitFor(() => a.find((j) => j.op === "parameterValues" && j.id === msg.id), `parameterValues ${msg.id}`);
    return Object.fromEntries(a.find((j) => j.op === "parameterValues" && j.id === msg.id).parameters.map((p) => [p.name, p.value]));
  };
  await waitFor(() => true, "");
  let p = await paramReply({ op: "getParameters", parameterNames: [], id: "g1" });
  check(p["extractor.threshold_dn"] === 128 && p["pbvs.zcamera_offset_mm"] === 600 && p["path.record"] === false,
        `initial parameters ${JSON.stringify(p)}`);
  // Out of range: refused, nothing applied (the in-range value of the same request included).
  await expectStatus(() => a.send({ op: "setParameters", id: "bad", parameters: [
    { name: "pbvs.zcamera_offset_mm", value: 500 }, { name: "extractor.threshold_dn", value: 300 }] }),
                     /extractor\.threshold_dn: 300 is outside \[0, 255\]/, "a threshold out of range");
  await expectStatus(() => a.send({ op: "setParameters", parameters: [{ name: "nope", value: 1 }] }),
                     /no parameter 'nope'/, "an unknown parameter");
  p = await paramReply({ op: "getParameters", parameterNames: ["extractor.threshold_dn", "pbvs.zcamera_offset_mm"], id: "g2" });
  check(p["extractor.threshold_dn"] === 128 && p["pbvs.zcamera_offset_mm"] === 600, `after refusals ${JSON.stringify(p)}`);

  // A threshold above every disc's peak: the extractor reports it and finds no blob.
  p = await paramReply({ op: "setParameters", id: "s1", parameters: [{ name: "extractor.threshold_dn", value: 255 }] });
  check(p["extractor.threshold_dn"] === 255, `threshold read back ${p["extractor.threshold_dn"]}`);
  const appliedId = a.channel("hpt/vision/extractor_settings_applied").id;
  const lastApplied = () => readers.get(appliedId).readMessage(a.last("hpt/vision/extractor_settings_applied").payload);
  await waitFor(() => a.last("hpt/vision/extractor_settings_applied") && lastApplied().threshold_dn === 255,
                "the extractor's report of threshold 255 on its channel");
  const applied = lastApplied();
  check(applied.threshold_dn === 255 && applied.refused === "",
        `the component's report: threshold ${applied.threshold_dn}, refused '${applied.refused}'`);
  const emptyAfter = a.count("hpt/vision/blobs");
  await waitFor(() => a.count("hpt/vision/blobs") > emptyAfter + 3, "blob sets after the change");
  const none = readers.get(a.channel("hpt/vision/blobs").id).readMessage(a.last("hpt/vision/blobs").payload);
  check(none.blobs.length === 0, `${none.blobs.length} blobs at threshold 255`);
  p = await paramReply({ op: "setParameters", id: "s2", parameters: [{ name: "extractor.threshold_dn", value: 128 },
                                                                     { name: "pbvs.zcamera_offset_mm", value: 550 }] });
  check(p["extractor.threshold_dn"] === 128 && p["pbvs.zcamera_offset_mm"] === 550, `read back ${JSON.stringify(p)}`);
  const back = a.count("hpt/vision/blobs");
  await waitFor(() => a.count("hpt/vision/blobs") > back + 3, "blob sets after restoring");
  const six = readers.get(a.channel("hpt/vision/blobs").id).readMessage(a.last("hpt/vision/blobs").payload);
  check(six.blobs.length === 6, `${six.blobs.length} blobs at threshold 128`);
  console.log("threshold 255 -> 0 blobs, 128 -> 6 blobs; zcamera offset 600 -> 550 mm, each read back from the components");

  // Services: start recording, path points arrive, save them.
  a.callService(serviceId("recording/start"), 1, {});
  await waitFor(() => a.serviceResponses.some((r) => r.callId === 1) ||
                      a.find((j) => j.op === "serviceCallFailure" && j.callId === 1), "recording/start's answer");
  check(a.serviceResponses.some((r) => r.callId === 1 && JSON.parse(r.payload).ok), "recording/start failed");
  await waitFor(() => a.count("hpt/teach/path_point") >= 5, "path points while recording");
  const pp = readers.get(a.channel("hpt/teach/path_point").id).readMessage(a.last("hpt/teach/path_point").payload);
  // A window of 3 cycles; a busy machine may cost it a frame, never add one.
  check(pp.frames_used >= 2 && pp.frames_used <= 3, `a path point of ${pp.frames_used} frames (delay 3)`);
  await waitFor(() => JSON.parse(a.last("hpt_console/taught_path").payload.toString()).entities[0].lines[0].points.length >= 5,
                "the taught path's line");
  a.callService(serviceId("recording/stop"), 2, {});
  await waitFor(() => a.serviceResponses.some((r) => r.callId === 2), "recording/stop's answer");
  p = await paramReply({ op: "getParameters", parameterNames: ["path.record"], id: "g3" });
  check(p["path.record"] === false, "recording still on after recording/stop");
  // The stop's break reaches the scene (from the path store's hpt/teach/path_break) before the save.
  const lastScene = () => JSON.parse(a.last("hpt_console/taught_path").payload.toString()).entities[0];
  await waitFor(() => lastScene().texts.some((x) => /^break 1: operator_stop/.test(x.text)), "the stop's break in the scene");
  a.callService(serviceId("path/save"), 3, {});
  await waitFor(() => a.serviceResponses.some((r) => r.callId === 3) ||
                      a.find((j) => j.op === "serviceCallFailure" && j.callId === 3), "path/save's answer");
  const saved = a.serviceResponses.find((r) => r.callId === 3);
  check(saved && JSON.parse(saved.payload).ok, `path/save: ${JSON.stringify(a.find((j) => j.op === "serviceCallFailure"))}`);
  const csv = fs.readFileSync(path.join(artifacts, "saved", "taught_path.csv"), "utf8").trim().split("\n");
  check(csv.filter((l) => /^[0-9]/.test(l)).length >= 5, `saved CSV has ${csv.length} lines`);
  // The stop is the path store's break (its reason, not a guess), after the last vector, and the
  // vectors keep their covariance (sd_x_mm, the 12th column, above zero).
  check(/^#break,operator_stop,/.test(csv.at(-1)), `the saved CSV ends with '${csv.at(-1)}', not the stop's break`);
  check(csv.filter((l) => /^[0-9]/.test(l)).every((l) => Number(l.split(",")[11]) > 0), "a saved vector without its sigma");
  const scene = lastScene();
  const vectors = scene.lines.reduce((n, l) => n + l.points.length, 0);
  check(scene.spheres.length === vectors && scene.spheres.every((x) => x.size.x > 0),
        `${scene.spheres.length} ellipsoids for ${vectors} vectors`);
  a.callService(serviceId("mcap/start"), 4, { path: "/tmp/x.mcap" });
  await waitFor(() => a.find((j) => j.op === "serviceCallFailure" && j.callId === 4), "mcap/start's refusal");
  check(/no recorder listens/.test(a.find((j) => j.op === "serviceCallFailure" && j.callId === 4).message),
        "mcap/start without a recorder");
  console.log(`recording: ${a.count("hpt/teach/path_point")} path points; saved ${csv.length - 1} CSV lines`);
  // Play back: the console sends the session command, and the session (as hpt_client) gets it.
  a.callService(serviceId("session/play_back"), 5, {});
  await waitFor(() => a.serviceResponses.some((r) => r.callId === 5) ||
                      a.find((j) => j.op === "serviceCallFailure" && j.callId === 5), "session/play_back's answer");
  const played = a.serviceResponses.find((r) => r.callId === 5);
  check(played && JSON.parse(played.payload).ok,
        `session/play_back: ${JSON.stringify(a.find((j) => j.op === "serviceCallFailure" && j.callId === 5))}`);
  await waitFor(() => /session command 1 \(seq [0-9]+\): play back/.test(s.session.out), "the session's play-back command");
  console.log("play back: the session got the console's command");

  // A slow client: B subscribes to the images and stops reading; A keeps receiving.
  const b = new Client(WebSocket, url);
  await b.opened;
  await waitFor(() => b.channel("hpt/vision/complex_image_vga") && b.channel("hpt_console/image"), "B's advertisements");
  // B is read-only while A controls: its setParameters and service calls are refused.
  await waitFor(() => b.control(), "B's control status");
  check(b.control().level === 1 && /read-only/.test(b.control().message), `B: ${b.control().message}`);
  b.send({ op: "setParameters", id: "ro", parameters: [{ name: "extractor.threshold_dn", value: 200 }] });
  await waitFor(() => b.find((j) => j.op === "status" && j.level === 2), "B's refusal of setParameters");
  check(/setParameters: this connection is read-only/.test(b.find((j) => j.op === "status" && j.level === 2).message),
        `B's refusal: ${b.find((j) => j.op === "status" && j.level === 2).message}`);
  p = await paramReply({ op: "getParameters", parameterNames: ["extractor.threshold_dn"], id: "g4" });
  check(p["extractor.threshold_dn"] === 128, `B's refused request changed the threshold to ${p["extractor.threshold_dn"]}`);
  b.callService(serviceId("recording/start"), 50, {});
  await waitFor(() => b.find((j) => j.op === "serviceCallFailure" && j.callId === 50), "B's refused service call");
  check(/read-only/.test(b.find((j) => j.op === "serviceCallFailure" && j.callId === 50).message), "B's service refusal");
  // B takes control; A is told it is read-only now.
  b.callService(serviceId("console/take_control"), 51, {});
  await waitFor(() => b.serviceResponses.some((r) => r.callId === 51), "take_control's answer");
  await waitFor(() => b.control().level === 0 && a.control().level === 1, "control passing from A to B");
  const aRefusals = a.json.filter((j) => j.op === "status" && j.level === 2).length;
  a.send({ op: "setParameters", id: "ro2", parameters: [{ name: "extractor.threshold_dn", value: 200 }] });
  await waitFor(() => a.json.filter((j) => j.op === "status" && j.level === 2).length > aRefusals, "A's refusal once read-only");
  const roStats = await httpJson(s.port, "/api/stats", s.token);
  check(roStats.connections.filter((c) => c.controls).length === 1, `controlling connections: ${JSON.stringify(roStats.connections)}`);
  console.log("control: A controls, B read-only (setParameters and recording/start refused), B takes control, A read-only");
  b.subscribe(b.channel("hpt/vision/complex_image_vga").id);
  b.subscribe(b.channel("hpt_console/image").id);
  await waitFor(() => b.count("hpt/vision/complex_image_vga") >= 2, "B's first images");
  b.ws._socket.pause();
  const statsBefore = await httpJson(s.port, "/api/stats", s.token);
  const aBefore = a.count("hpt/vision/complex_image_vga");
  const sentBefore = statsBefore.bridge.images;
  await waitFor(() => a.count("hpt/vision/complex_image_vga") >= aBefore + 60, "A's images while B is stalled", 30000);
  const statsDuring = await httpJson(s.port, "/api/stats", s.token);
  const bStats = statsDuring.connections.find((c) => c.subscriptions === 2);
  check(bStats && bStats.dropped_images > 0, `the stalled client dropped no image: ${JSON.stringify(statsDuring.connections)}`);
  const aGot = a.count("hpt/vision/complex_image_vga") - aBefore;
  const published = statsDuring.bridge.images - sentBefore;
  // A's 60 images arrived while B read nothing: B's stalled socket held nobody up (counts, not
  // a speed bound; the ratio is printed for the log).
  check(aGot >= 60, `A got ${aGot} of ${published} images while B stalled`);
  console.log(`stalled client: ${bStats.dropped_images} images dropped for it; the other got ${aGot} of ${published}`);
  b.ws._socket.resume();
  const bAt = b.count("hpt/vision/complex_image_vga");
  await waitFor(() => b.count("hpt/vision/complex_image_vga") > bAt + 5, "B's images after it reads again", 30000);
  // Killed mid-frame: the console carries on.
  b.ws._socket.destroy();
  await waitFor(() => true, "");
  const aAfterKill = a.count("hpt/vision/complex_image_vga");
  await waitFor(() => a.count("hpt/vision/complex_image_vga") > aAfterKill + 10, "A's images after B was killed");
  const statsAfter = await httpJson(s.port, "/api/stats", s.token);
  check(statsAfter.connections.length >= 1, "A's connection is gone");
  // B went away: control returns to A.
  await waitFor(() => a.control().level === 0, "control back to A after B was killed");

  // A paced client (hpt.ready, server.h "Pacing"): C is sent an image only against a credit,
  // however many the camera publishes meanwhile; A, unpaced, keeps getting every one.
  const pc = new Client(WebSocket, url);
  await pc.opened;
  await waitFor(() => pc.channel("hpt/vision/complex_image_vga") && pc.channel("hpt/vision/blobs"), "C's advertisements");
  const cImages = pc.subscribe(pc.channel("hpt/vision/complex_image_vga").id);
  const cBlobs = pc.subscribe(pc.channel("hpt/vision/blobs").id);
  pc.send({ op: "hpt.ready", subscriptionIds: [cImages] });
  await waitFor(() => pc.count("hpt/vision/complex_image_vga") >= 1, "C's first image");
  const imagesPublished = async () => (await httpJson(s.port, "/api/stats", s.token)).bridge.images;
  const publishedAtC = await imagesPublished();
  const aAtC = a.count("hpt/vision/complex_image_vga");
  await waitFor(() => a.count("hpt/vision/complex_image_vga") >= aAtC + 20, "A's images while C holds its credits", 30000);
  const cHeld = pc.count("hpt/vision/complex_image_vga");
  const publishedHeld = (await imagesPublished()) - publishedAtC;
  // Before its hpt.ready arrived C was unpaced: at most the one or two images sent meanwhile.
  check(cHeld <= 3, `C, with one credit, got ${cHeld} images while ${publishedHeld} were published`);
  check(pc.count("hpt/vision/blobs") >= 10, `C's unpaced blobs: ${pc.count("hpt/vision/blobs")}`);
  pc.send({ op: "hpt.ready", subscriptionIds: [cImages, cImages, cImages] });
  await waitFor(() => pc.count("hpt/vision/complex_image_vga") >= cHeld + 3, "C's three images for three credits");
  const aAtThree = a.count("hpt/vision/complex_image_vga");
  await waitFor(() => a.count("hpt/vision/complex_image_vga") >= aAtThree + 20, "A's images after C's three", 30000);
  check(pc.count("hpt/vision/complex_image_vga") === cHeld + 3,
        `C got ${pc.count("hpt/vision/complex_image_vga") - cHeld} images for three credits`);
  // An hpt.ready that names no subscription of C's, or one of a channel that is not latest-only.
  pc.send({ op: "hpt.ready", subscriptionIds: [99] });
  await waitFor(() => pc.find((j) => j.op === "status" && /hpt.ready: no subscription 99/.test(j.message)),
                "the refusal of an hpt.ready for subscription 99");
  pc.send({ op: "hpt.ready", subscriptionIds: [cBlobs] });
  await waitFor(() => pc.find((j) => j.op === "status" && j.level === 2 &&
                                    j.message === `hpt.ready: subscription ${cBlobs} is not of a latest-only channel`),
                "the refusal of an hpt.ready for the blobs' subscription");
  // The path's scene (each the whole path) is latest-only too: while recording grows the path,
  // C, paced, gets the one scene of its credit and the newer ones replace each other unsent.
  const cPath = pc.subscribe(pc.channel("hpt_console/taught_path").id);
  pc.send({ op: "hpt.ready", subscriptionIds: [cPath] });
  a.callService(serviceId("recording/start"), 60, {});
  await waitFor(() => a.serviceResponses.some((r) => r.callId === 60), "recording/start's answer, with C paced");
  const aScenes = a.count("hpt_console/taught_path");
  await waitFor(() => a.count("hpt_console/taught_path") >= aScenes + 10, "A's scenes while C holds its credit", 30000);
  const cScenes = pc.count("hpt_console/taught_path");
  const cStats = (await httpJson(s.port, "/api/stats", s.token)).connections.find((x) => x.subscriptions === 3);
  a.callService(serviceId("recording/stop"), 61, {});
  await waitFor(() => a.serviceResponses.some((r) => r.callId === 61), "recording/stop's answer, with C paced");
  check(cScenes <= 2, `C, with one credit, got ${cScenes} path scenes while A got ${a.count("hpt_console/taught_path") - aScenes}`);
  check(cStats && cStats.superseded > 0 && cStats.dropped_images > 0,
        `C's superseded scenes and dropped images: ${JSON.stringify(cStats)}`);
  console.log(`paced client: ${cHeld} images on one credit while ${publishedHeld} were published, 3 more for 3 credits; ` +
              `${cScenes} path scene(s) on one credit, ${cStats.superseded} superseded`);
  pc.ws.close();
  a.ws.close();
  ok = true;
} finally {
  const c = await stopSession(s);
  fs.writeFileSync(path.join(artifacts, "protocol_console.log"), s.consoleProc.out);
  fs.writeFileSync(path.join(artifacts, "protocol_session.log"), s.session.out);
  if (ok) {
    check(c.code === 0, `hpt_console exited ${c.code} (${c.signal}): ${s.consoleProc.out}`);
    console.log(s.consoleProc.out.trim().split("\n").at(-1));
    console.log("PASS");
  } else {
    console.error(s.consoleProc.out);
  }
}
