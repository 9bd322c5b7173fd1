// The HumanPT operator's console: a Foxglove WebSocket client (foxglove.websocket.v1) of
// hpt_console, in plain JavaScript and canvas. It shows the derived channels (hpt_console/*),
// sets the components' parameters and shows the values they report back, and calls the services.
"use strict";

const state = {
  ws: null,
  channels: new Map(),      // id -> channel
  subs: new Map(),          // subscription id -> topic
  services: new Map(),      // name -> id
  image: null, blobs: null, path: [], callId: 1, reqId: 1,
  reported: {},
  shown: [],                // times the page drew an image (the last 2 s)
  controls: false,          // this page may set parameters and call services
  refused: "",              // why the console refused this page ("" admitted)
};
// The session token hpt_console printed at start (its address carries it as ?token=...).
const token = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);

function log(text, error) {
  const li = document.createElement("li");
  li.textContent = `${new Date().toLocaleTimeString()} ${text}`;
  if (error) li.className = "error";
  $("log").prepend(li);
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/?token=${encodeURIComponent(token)}`, ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  state.ws = ws;
  ws.onopen = () => { $("link").textContent = "connected"; };
  ws.onclose = (ev) => {
    showControl(false, "");
    if (ev.code === 1008) {  // refused (the session token): retrying would not help
      state.refused = ev.reason || "refused by the console";
      $("link").textContent = `refused: ${state.refused}`;
      $("link").className = "refused";
      return;
    }
    $("link").textContent = "disconnected, retrying";
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => (typeof ev.data === "string" ? onJson(JSON.parse(ev.data)) : onBinary(ev.data));
}

function send(obj) { state.ws.send(JSON.stringify(obj)); }

// The image comes as the grabber's own CDR bytes (no JSON, no base64): ComplexImageVga is plain,
// so its pixels sit at a fixed place (4-byte encapsulation, Header 24 bytes, width, height,
// encoding, exposure_us: 16 bytes, then width * height bytes), little endian.
const wanted = ["hpt/vision/complex_image_vga", "hpt_console/blobs", "hpt_console/state", "hpt_console/taught_path"];

function onJson(m) {
  switch (m.op) {
    case "serverInfo":
      state.subs.clear();
      send({ op: "subscribeParameterUpdates", parameterNames: [] });
      send({ op: "getParameters", parameterNames: [], id: "initial" });
      break;
    case "advertise":
      for (const c of m.channels) {
        state.channels.set(c.id, c);
        if (wanted.includes(c.topic)) {
          const id = state.subs.size + 1;
          state.subs.set(id, c.topic);
          send({ op: "subscribe", subscriptions: [{ id, channelId: c.id }] });
        }
      }
      break;
    case "advertiseServices":
      for (const s of m.services) state.services.set(s.name, s.id);
      break;
    case "parameterValues":
      for (const p of m.parameters) showReported(p.name, p.value);
      break;
    case "status":
      if (m.id === "hpt.control") showControl(m.level === 0, m.message);
      log(m.message, m.level >= 2);
      break;
    case "serviceCallFailure":
      log(`service call failed: ${m.message}`, true);
      break;
  }
}

function onBinary(buf) {
  const v = new DataView(buf);
  const op = v.getUint8(0);
  if (op === 0x03) {
    const n = v.getUint32(9, true);
    const r = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 13 + n)));
    log(r.message || JSON.stringify(r), !r.ok);
    return;
  }
  if (op !== 0x01) return;
  const topic = state.subs.get(v.getUint32(1, true));
  if (topic === "hpt/vision/complex_image_vga") {
    if (v.getUint8(13 + 1) !== 1) { log("a complex image not in little-endian CDR", true); return; }
    const width = v.getUint32(13 + 28, true), height = v.getUint32(13 + 32, true);
    state.image = { width, height, pixels: new Uint8Array(buf, 13 + 44, width * height) };
    if (!state.drawPending) {
      state.drawPending = true;
      requestAnimationFrame(() => { state.drawPending = false; drawImage(); state.shown.push(performance.now()); });
    }
    return;
  }
  const msg = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 13)));
  if (topic === "hpt_console/image") return;
  else if (topic === "hpt_console/blobs") { state.blobs = msg; }
  else if (topic === "hpt_console/state") showState(msg);
  else if (topic === "hpt_console/taught_path") {
    state.path = msg.entities[0].lines[0].points.map((p) => [p.x * 1000, p.y * 1000, p.z * 1000]);
    drawPath();
  }
}

// The complex image (mono8) with the blobs circled and labelled.
let imageData = null;
function drawImage() {
  const c = $("image"), g = c.getContext("2d");
  const im = state.image;
  if (im) {
    if (!imageData || imageData.width !== im.width) {
      c.width = im.width; c.height = im.height;
      imageData = g.createImageData(im.width, im.height);
    }
    const src = im.pixels, px = imageData.data;
    for (let i = 0, j = 0; i < src.length; ++i, j += 4) {
      const y = src[i];
      px[j] = px[j + 1] = px[j + 2] = y; px[j + 3] = 255;
    }
    g.putImageData(imageData, 0, 0);
  }
  const b = state.blobs;
  if (!b) return;
  const css = (c) => `rgba(${Math.round(c.r * 255)},${Math.round(c.g * 255)},${Math.round(c.b * 255)},${c.a})`;
  g.lineWidth = 2; g.font = "14px sans-serif";
  for (const circle of b.circles) {
    g.strokeStyle = css(circle.outline_color);
    g.beginPath();
    g.arc(circle.position.x, circle.position.y, circle.diameter / 2, 0, 2 * Math.PI);
    g.stroke();
  }
  for (const p of b.points || []) {  // LINE_LIST (type 4): the desired point D's crosses
    g.strokeStyle = css(p.outline_color);
    g.beginPath();
    for (let i = 0; i + 1 < p.points.length; i += 2) {
      g.moveTo(p.points[i].x, p.points[i].y); g.lineTo(p.points[i + 1].x, p.points[i + 1].y);
    }
    g.stroke();
  }
  for (const t of b.texts) {
    g.fillStyle = "rgba(0,0,0,0.6)";
    g.fillRect(t.position.x, t.position.y - 12, 8 * t.text.length + 4, 15);
    g.fillStyle = css(t.text_color);
    g.fillText(t.text, t.position.x + 2, t.position.y);
  }
  $("blob-count").textContent = b.circles.length;
  $("blob-labels").textContent = b.texts.map((t) => t.text).filter((x) => !x.startsWith("D-")).sort().join(" ");
  $("desired").textContent = b.texts.some((t) => t.text.startsWith("D-")) ? "drawn" : "-";
}

// Control: one page at a time sets and calls services; the others watch (read-only).
function showControl(controls, message) {
  state.controls = controls;
  const el = $("control");
  el.textContent = controls ? "in control" : (message ? "read-only" : "");
  el.title = message;
  el.className = controls ? "control" : "read-only";
  for (const x of document.querySelectorAll("[data-param], #start, #stop, #save, #play")) x.disabled = !controls;
  $("take").hidden = controls || !message;
}

function fmt(x, d = 2) { return typeof x === "number" ? x.toFixed(d) : String(x); }

function showVector(id, v) {
  const row = $(id);
  while (row.cells.length > 1) row.deleteCell(1);
  for (const x of v || []) row.insertCell().textContent = fmt(x);
}

function showState(s) {
  const mode = $("mode");
  mode.textContent = s.mode_name;
  mode.className = `mode mode-${s.controller ? s.mode : "none"}`;
  $("fps").textContent = fmt(s.image_fps, 1);
  const now = performance.now();
  state.shown = state.shown.filter((t) => now - t < 2000);
  $("shown-fps").textContent = state.shown.length < 2 ? "0.0" :
    fmt((state.shown.length - 1) / ((state.shown.at(-1) - state.shown[0]) / 1000), 1);
  $("dropped").textContent = s.dropped_images;
  $("gaps").textContent = s.image_seq_gaps;
  $("points").textContent = s.path_points;
  if (s.loop_latency_ms) { $("lat50").textContent = fmt(s.loop_latency_ms.p50); $("lat99").textContent = fmt(s.loop_latency_ms.p99); }
  if (s.tob) {
    showVector("v-w_g", s.tob.w_g); showVector("v-w_p", s.tob.w_p); showVector("v-c_g", s.tob.c_g);
    $("sources").textContent = s.tob.sources_seen;
  }
  if (s.robot) { showVector("v-w_f", s.robot.w_f); $("flags").textContent = s.robot.flags; }
  if (s.controller) {
    const e = s.controller.error_f;
    $("err").textContent = fmt(Math.hypot(e[0], e[1], e[2]));
    $("sat").textContent = s.controller.saturated ? "yes" : "no";
  }
}

// The path's 2D projections (the paper's Figures 7-9).
function plot(id, pts, ia, ib) {
  const c = $(id), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  g.fillStyle = "#888"; g.font = "11px sans-serif";
  g.fillText(`${"xyz"[ib]} vs ${"xyz"[ia]} (mm)`, 4, 12);
  if (pts.length < 1) return;
  let a0 = Infinity, a1 = -Infinity, b0 = Infinity, b1 = -Infinity;
  for (const p of pts) { a0 = Math.min(a0, p[ia]); a1 = Math.max(a1, p[ia]); b0 = Math.min(b0, p[ib]); b1 = Math.max(b1, p[ib]); }
  const span = Math.max(a1 - a0, b1 - b0, 1), m = 20;
  const sx = (c.width - 2 * m) / span, sy = (c.height - 2 * m) / span;
  const s = Math.min(sx, sy);
  g.strokeStyle = "#f90"; g.lineWidth = 1.5; g.beginPath();
  pts.forEach((p, i) => {
    const x = m + (p[ia] - a0) * s, y = c.height - m - (p[ib] - b0) * s;
    if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
  });
  g.stroke();
  g.fillText(`${fmt(a0, 1)} .. ${fmt(a1, 1)}`, 4, c.height - 4);
}
function drawPath() { plot("plot-xy", state.path, 0, 1); plot("plot-yz", state.path, 1, 2); }

function showReported(name, value) {
  state.reported[name] = value;
  for (const el of document.querySelectorAll(`[data-rep="${name}"]`)) {
    el.textContent = typeof value === "number" ? (Number.isInteger(value) ? String(value) : fmt(value)) : String(value);
  }
  for (const el of document.querySelectorAll(`[data-param="${name}"]`)) {
    if (document.activeElement === el) continue;
    if (el.type === "checkbox") el.checked = Boolean(value); else el.value = value;
  }
}

function valueOf(el) {
  switch (el.dataset.kind) {
    case "bool": return el.checked;
    case "int": return parseInt(el.value, 10);
    case "num": return parseFloat(el.value);
    default: return el.value;
  }
}

for (const el of document.querySelectorAll("[data-param]")) {
  el.addEventListener("change", () => {
    const id = `set-${state.reqId++}`;
    send({ op: "setParameters", id, parameters: [{ name: el.dataset.param, value: valueOf(el) }] });
  });
}

function callService(name, request = {}) {
  const id = state.services.get(name);
  if (id === undefined) { log(`service ${name} is not offered`, true); return; }
  const enc = new TextEncoder(), e = enc.encode("json"), body = enc.encode(JSON.stringify(request));
  const buf = new Uint8Array(13 + e.length + body.length), v = new DataView(buf.buffer);
  v.setUint8(0, 0x02); v.setUint32(1, id, true); v.setUint32(5, state.callId++, true); v.setUint32(9, e.length, true);
  buf.set(e, 13); buf.set(body, 13 + e.length);
  state.ws.send(buf);
}
$("start").onclick = () => callService("recording/start");
$("stop").onclick = () => callService("recording/stop");
$("save").onclick = () => callService("path/save");
$("play").onclick = () => callService("session/play_back");
$("take").onclick = () => callService("console/take_control");

drawPath();
connect();
