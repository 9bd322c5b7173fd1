// The HumanPT operator's console: a Foxglove WebSocket client (foxglove.websocket.v1) of
// hpt_console, in plain JavaScript and canvas. It shows the derived channels (hpt_console/*),
// sets the components' parameters and shows the values they report back, and calls the services.
"use strict";

const state = {
  ws: null,
  channels: new Map(),      // id -> channel
  subs: new Map(),          // subscription id -> topic
  services: new Map(),      // name -> id
  image: null, blobs: null, callId: 1, reqId: 1,
  // The paced subscriptions (server.h "Pacing"): images and the path's scenes, each one in
  // flight and the next asked for once it is drawn; by topic: { sub, undrawn }.
  paced: new Map(),
  // The taught path (hpt_console/taught_path): its segments (lists of [x, y, z], mm, in W) and,
  // per vector in path order, the 2-sigma ellipsoid of its position ({ R: axes as columns,
  // a: semi-axes, mm }; a zero where unknown).
  path: { segments: [], ellipsoids: [] },
  frames: {},               // "F", "G": { p: [mm], R: 3x3 } from hpt_console/state
  reported: {},
  shown: [],                // times the page drew an image (the last 2 s)
  // Per drawn image in the last minute: [performance.now(), capture -> drawn ms, capture ->
  // received ms (its message event)]. The capture
  // stamp is the console host's CLOCK_MONOTONIC, put on the wall clock with the console's
  // clock_offset_ns (hpt_console/state): exact on the console's host, off by the two wall
  // clocks' difference on another.
  ages: [], clockOffsetMs: null,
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
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${scheme}://${location.host}/?token=${encodeURIComponent(token)}`, ["foxglove.websocket.v1"]);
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
// Asks for `n` more messages of a paced topic (hpt.ready); nothing while the link is down (the
// next connection starts its own count).
function take(topic, n) {
  const p = state.paced.get(topic);
  if (p && n > 0 && state.ws.readyState === WebSocket.OPEN) send({ op: "hpt.ready", subscriptionIds: new Array(n).fill(p.sub) });
}
// A paced topic's message has arrived; `draw` runs in the next animation frame (once for all
// that arrived before it), and then as many more are asked for, even if it threw (a message the
// page cannot show must not stop the stream).
function drawPaced(topic, draw) {
  const p = state.paced.get(topic);
  if (++p.undrawn > 1) return;
  requestAnimationFrame(() => {
    try {
      draw();
    } finally {
      take(topic, p.undrawn);
      p.undrawn = 0;
    }
  });
}

// The image comes as the grabber's own CDR bytes (no JSON, no base64): ComplexImageVga is plain,
// so its pixels sit at a fixed place (4-byte encapsulation, Header 24 bytes, width, height,
// encoding, exposure_us: 16 bytes, then width * height bytes), little endian.
const imageTopic = "hpt/vision/complex_image_vga", pathTopic = "hpt_console/taught_path";
const wanted = [imageTopic, "hpt_console/blobs", "hpt_console/state", pathTopic];

function onJson(m) {
  switch (m.op) {
    case "serverInfo":
      state.subs.clear();
      state.paced.clear();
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
          if (c.topic === imageTopic || c.topic === pathTopic) {
            state.paced.set(c.topic, { sub: id, undrawn: 0 });
            take(c.topic, 1);
          }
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
  if (topic === imageTopic) {
    if (v.getUint8(13 + 1) !== 1) { log("a complex image not in little-endian CDR", true); take(imageTopic, 1); return; }
    const width = v.getUint32(13 + 28, true), height = v.getUint32(13 + 32, true);
    const stampMs = Number(v.getBigInt64(13 + 4, true)) / 1e6;  // Header.stamp_ns, after the encapsulation
    state.image = { width, height, stampMs, receivedMs: performance.now(), pixels: new Uint8Array(buf, 13 + 44, width * height) };
    drawPaced(imageTopic, () => {
      drawImage();
      const now = performance.now();
      state.shown.push(now);
      if (state.clockOffsetMs !== null) {
        const captured = state.image.stampMs + state.clockOffsetMs - performance.timeOrigin;
        state.ages.push([now, now - captured, state.image.receivedMs - captured]);
      }
    });
    return;
  }
  const json = () => JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 13)));
  if (topic === "hpt_console/blobs") state.blobs = json();
  else if (topic === "hpt_console/state") showState(json());
  else if (topic === pathTopic) {
    // The whole path comes each time: the page parses and draws only the newest, once a frame.
    state.pathMessage = buf;
    drawPaced(pathTopic, () => showPath(state.pathMessage));
  }
}

function showPath(buf) {
  const e = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 13))).entities[0];
  const mm = (v) => [v.x * 1000, v.y * 1000, v.z * 1000];
  state.path.segments = e.lines.map((l) => l.points.map(mm));
  state.path.ellipsoids = (e.spheres || []).map((s) => ({
    R: quaternionMatrix(s.pose.orientation), a: mm(s.size).map((d) => d / 2),
  }));
  drawPath();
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
    // One 32-bit store a pixel: opaque grey, R = G = B = y (ImageData is RGBA in memory, and
    // every platform a browser runs on is little endian).
    const src = im.pixels, px = new Uint32Array(imageData.data.buffer);
    for (let i = 0; i < src.length; ++i) px[i] = 0xff000000 | (src[i] * 0x010101);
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
  if (s.clock_offset_ns !== undefined) state.clockOffsetMs = s.clock_offset_ns / 1e6;
  state.ages = state.ages.filter((a) => now - a[0] < 60000);
  if (state.ages.length > 0) {
    const sorted = state.ages.map((a) => a[1]).sort((x, y) => x - y);
    const q = (p) => sorted[Math.min(sorted.length - 1, Math.floor(p * (sorted.length - 1)))];
    $("age50").textContent = fmt(q(0.5)); $("age99").textContent = fmt(q(0.99));
  }
  if (s.tob) {
    showVector("v-w_g", s.tob.w_g); showVector("v-w_p", s.tob.w_p); showVector("v-c_g", s.tob.c_g);
    $("sources").textContent = s.tob.sources_seen;
  }
  if (s.robot) { showVector("v-w_f", s.robot.w_f); $("flags").textContent = s.robot.flags; }
  if (s.robot) state.frames.F = frameOf(s.robot.w_f);
  if (s.tob && s.tob.status === 1) state.frames.G = frameOf(s.tob.w_g);  // kTobFull: G has its orientation
  $("segments").textContent = s.segments ?? 0;
  $("breaks").textContent = (s.breaks || []).length === 0 ? "none" :
    s.breaks.map((b) => `${b.number + 1}: ${b.reason}${b.open ? " (open)" : ""} before vector ${b.before_index}`)
      .join("; ");
  requestView();
  if (s.controller) {
    const e = s.controller.error_f;
    $("err").textContent = fmt(Math.hypot(e[0], e[1], e[2]));
    $("sat").textContent = s.controller.saturated ? "yes" : "no";
  }
}

// Rotations: the state vector's R = Rz(yaw) Ry(pitch) Rx(roll) (deg), a quaternion's matrix.
function ypr(yawDeg, pitchDeg, rollDeg) {
  const [y, p, r] = [yawDeg, pitchDeg, rollDeg].map((d) => d * Math.PI / 180);
  const cy = Math.cos(y), sy = Math.sin(y), cp = Math.cos(p), sp = Math.sin(p), cr = Math.cos(r), sr = Math.sin(r);
  return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
          [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
          [-sp, cp * sr, cp * cr]];
}
function quaternionMatrix(q) {
  const { x, y, z, w } = q;
  return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]];
}
function frameOf(v) { return { p: [v[0], v[1], v[2]], R: ypr(v[3], v[4], v[5]) }; }
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
// The ellipsoid's matrix R diag(a^2) R^T: its variances along `u` and `v`, and their covariance.
function spread(e, u, v) {
  const ru = [0, 1, 2].map((k) => dot([e.R[0][k], e.R[1][k], e.R[2][k]], u) * e.a[k]);
  const rv = [0, 1, 2].map((k) => dot([e.R[0][k], e.R[1][k], e.R[2][k]], v) * e.a[k]);
  return [dot(ru, ru), dot(ru, rv), dot(rv, rv)];
}
const axisColours = ["#f44", "#4d4", "#48f"];

// The path's 2D projections (the paper's Figures 7-9): each segment a line, a break's gap dashed.
function plot(id, segments, ia, ib) {
  const c = $(id), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  g.fillStyle = "#888"; g.font = "11px sans-serif";
  g.fillText(`${"xyz"[ib]} vs ${"xyz"[ia]} (mm)`, 4, 12);
  const pts = segments.flat();
  if (pts.length < 1) return;
  let a0 = Infinity, a1 = -Infinity, b0 = Infinity, b1 = -Infinity;
  for (const p of pts) { a0 = Math.min(a0, p[ia]); a1 = Math.max(a1, p[ia]); b0 = Math.min(b0, p[ib]); b1 = Math.max(b1, p[ib]); }
  const span = Math.max(a1 - a0, b1 - b0, 1), m = 20;
  const s = Math.min((c.width - 2 * m) / span, (c.height - 2 * m) / span);
  const at = (p) => [m + (p[ia] - a0) * s, c.height - m - (p[ib] - b0) * s];
  g.lineWidth = 1.5;
  segments.forEach((seg, k) => {
    if (k > 0 && segments[k - 1].length > 0 && seg.length > 0) {
      g.strokeStyle = "#777"; g.setLineDash([4, 4]); g.beginPath();
      g.moveTo(...at(segments[k - 1].at(-1))); g.lineTo(...at(seg[0])); g.stroke(); g.setLineDash([]);
    }
    g.strokeStyle = "#f90"; g.beginPath();
    seg.forEach((p, i) => (i === 0 ? g.moveTo(...at(p)) : g.lineTo(...at(p))));
    g.stroke();
  });
  g.fillStyle = "#888";
  g.fillText(`${fmt(a0, 1)} .. ${fmt(a1, 1)}`, 4, c.height - 4);
}

// The 3D view: an orthographic camera turning about the scene's centre (azimuth about W's z,
// elevation above its xy plane). The path, the 2-sigma ellipses (each ellipsoid's outline as
// seen, enlarged by a stated factor: a few micrometres on a path of centimetres), the flange F
// and the TOB G as axes (x red, y green, z blue), and W's axes in the corner.
const view = { az: -2.2, el: 0.45, zoom: 1, drag: null, pending: false };
function requestView() {
  if (view.pending) return;
  view.pending = true;
  requestAnimationFrame(() => { view.pending = false; drawView(); });
}
function drawView() {
  const c = $("view3d"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const ca = Math.cos(view.az), sa = Math.sin(view.az), ce = Math.cos(view.el), se = Math.sin(view.el);
  const right = [-sa, ca, 0], up = [-se * ca, -se * sa, ce];
  const pts = state.path.segments.flat();
  const frames = Object.entries(state.frames);
  // The view fits the path and G (the flange is some 600 mm away: fitting it too makes the path
  // a dot), or everything when asked.
  const fitted = frames.filter(([name]) => name !== "F" || $("fit-flange").checked);
  const all = pts.concat(fitted.map(([, f]) => f.p));
  g.font = "11px sans-serif";
  if (all.length === 0) { g.fillStyle = "#888"; g.fillText("no path, no frames yet", 8, 16); return; }
  const lo = [0, 1, 2].map((k) => Math.min(...all.map((p) => p[k])));
  const hi = [0, 1, 2].map((k) => Math.max(...all.map((p) => p[k])));
  const centre = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
  const span = Math.max(Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]), 20);
  const s = view.zoom * 0.85 * Math.min(c.width, c.height) / span;
  const at = (p) => {
    const d = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
    return [c.width / 2 + dot(d, right) * s, c.height / 2 - dot(d, up) * s];
  };
  // The path: a line per segment.
  g.lineWidth = 1.5; g.strokeStyle = "#f90";
  for (const seg of state.path.segments) {
    g.beginPath();
    seg.forEach((p, i) => (i === 0 ? g.moveTo(...at(p)) : g.lineTo(...at(p))));
    g.stroke();
  }
  // The ellipses, enlarged k times (1, 2, 5, 10, ...: the typical one about 4 px across its long axis).
  const shown = [];
  let i = 0;
  for (const p of pts) {
    const e = state.path.ellipsoids[i++];
    if (!e || Math.max(...e.a) <= 0) continue;
    const [uu, uv, vv] = spread(e, right, up);
    const mean = (uu + vv) / 2, dev = Math.hypot((uu - vv) / 2, uv);
    shown.push({ p, r1: Math.sqrt(mean + dev), r2: Math.sqrt(Math.max(mean - dev, 0)),
                 angle: 0.5 * Math.atan2(2 * uv, uu - vv) });
  }
  const ladder = (step) => [1, 2, 5][step % 3] * 10 ** Math.floor(step / 3);
  let step = 0;
  if (shown.length > 0) {
    const typical = shown.map((x) => x.r1).sort((a, b) => a - b)[Math.floor(shown.length / 2)] * s;
    while (typical * ladder(step) < 4 && step < 30) ++step;
  }
  const k = ladder(step);
  g.strokeStyle = "rgba(255, 200, 120, 0.8)"; g.lineWidth = 1;
  for (const x of shown) {
    const [u, v] = at(x.p);
    g.beginPath();
    g.ellipse(u, v, Math.max(x.r1 * s * k, 0.5), Math.max(x.r2 * s * k, 0.5), -x.angle, 0, 2 * Math.PI);
    g.stroke();
  }
  // The frames.
  const axisLength = span * 0.12;
  g.lineWidth = 2;
  for (const [name, f] of frames) {
    const o = at(f.p);
    for (let a = 0; a < 3; ++a) {
      g.strokeStyle = axisColours[a]; g.beginPath(); g.moveTo(...o);
      g.lineTo(...at([0, 1, 2].map((r) => f.p[r] + f.R[r][a] * axisLength))); g.stroke();
    }
    g.fillStyle = "#eee"; g.fillText(name, o[0] + 4, o[1] - 4);
  }
  // W's axes, in the corner.
  const w0 = [34, c.height - 30];
  for (let a = 0; a < 3; ++a) {
    const e = [0, 0, 0]; e[a] = 1;
    g.strokeStyle = axisColours[a]; g.beginPath(); g.moveTo(...w0);
    g.lineTo(w0[0] + dot(e, right) * 22, w0[1] - dot(e, up) * 22); g.stroke();
  }
  g.fillStyle = "#aaa";
  g.fillText("W", w0[0] - 26, w0[1] + 4);
  g.fillText(shown.length > 0 ? `2σ ellipses × ${k}` : "no covariances", c.width - 120, 14);
  c.dataset.ellipses = String(shown.length);
  c.dataset.exaggeration = String(k);
  c.dataset.frames = frames.map(([n]) => n).join(" ");
}
{
  const c = $("view3d");
  c.addEventListener("pointerdown", (ev) => {
    view.drag = [ev.clientX, ev.clientY];
    c.setPointerCapture(ev.pointerId);
  });
  c.addEventListener("pointermove", (ev) => {
    if (!view.drag) return;
    view.az -= (ev.clientX - view.drag[0]) * 0.01;
    view.el = Math.max(-1.5, Math.min(1.5, view.el + (ev.clientY - view.drag[1]) * 0.01));
    view.drag = [ev.clientX, ev.clientY];
    c.dataset.azimuth = view.az.toFixed(3);
    requestView();
  });
  c.addEventListener("pointerup", () => { view.drag = null; });
  c.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    view.zoom *= ev.deltaY < 0 ? 1.2 : 1 / 1.2;
    requestView();
  });
  c.addEventListener("dblclick", () => { Object.assign(view, { az: -2.2, el: 0.45, zoom: 1 }); requestView(); });
  $("fit-flange").addEventListener("change", requestView);
}

// The uncertainty by index: 2 sigma of each vector's position along W's x, y, z (um), one line
// each; a break dashed.
function drawSigma() {
  const c = $("plot-sigma"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const n = state.path.ellipsoids.length;
  // The ellipsoid's semi-axes are 2 sigma: its spread along a unit axis is (2 sigma)^2, mm^2.
  const unit = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const sigmas = state.path.ellipsoids.map((e) => unit.map((u) => 1000 * Math.sqrt(spread(e, u, u)[0])));
  const top = Math.max(1e-3, ...sigmas.flat()) * 1.1;
  g.font = "11px sans-serif"; g.fillStyle = "#888";
  g.fillText(`${fmt(top, 1)} µm`, 4, 12);
  g.fillText("0", 4, c.height - 6);
  if (n === 0) return;
  const m = 24;
  const x = (i) => m + (n < 2 ? 0 : (i * (c.width - 2 * m)) / (n - 1));
  const y = (u) => c.height - 6 - (u / top) * (c.height - 22);
  for (let a = 0; a < 3; ++a) {
    g.lineWidth = 3.5 - a;  // x widest: equal sigmas stay visible as nested lines
    g.strokeStyle = axisColours[a];
    g.beginPath();
    sigmas.forEach((sg, i) => (i === 0 ? g.moveTo(x(i), y(sg[a])) : g.lineTo(x(i), y(sg[a]))));
    if (n === 1) g.lineTo(x(0) + 4, y(sigmas[0][a]));
    g.stroke();
  }
  g.strokeStyle = "#999"; g.lineWidth = 1; g.setLineDash([3, 3]);
  let first = 0;
  for (const seg of state.path.segments.slice(0, -1)) {
    first += seg.length;
    g.beginPath(); g.moveTo(x(first - 0.5), 14); g.lineTo(x(first - 0.5), c.height - 4); g.stroke();
  }
  g.setLineDash([]);
  $("sigma").textContent = [0, 1, 2].map((a) => fmt(Math.max(...sigmas.map((sg) => sg[a])), 1)).join(" / ");
  ["x", "y", "z"].forEach((name, a) => { g.fillStyle = axisColours[a]; g.fillText(name, c.width - 40 + 12 * a, 12); });
}

function drawPath() {
  plot("plot-xy", state.path.segments, 0, 1);
  plot("plot-yz", state.path.segments, 1, 2);
  drawSigma();
  requestView();
}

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
