// Shared by the console's tests: starts hpt_console_test_session and hpt_console on a private
// domain and a free port, and speaks the Foxglove WebSocket protocol (foxglove.websocket.v1)
// with the npm `ws` package, independently of the project's code.
import { spawn } from "node:child_process";
import fs from "node:fs";
import net from "node:net";

export const SKIP = 77;

export async function importOrSkip(name) {
  try {
    return await import(name);
  } catch {
    console.log(`SKIP: npm package ${name} is not installed (tools/setup.sh --with-test-tools)`);
    process.exit(SKIP);
  }
}

export function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
  throw new Error(message);
}

export function check(condition, message) {
  if (!condition) fail(message);
}

export async function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on("error", reject);
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

// Polls `cond` every 20 ms until it is true; fails naming `what` after `timeoutMs` (a guard
// against a hang, not a speed bound).
export async function waitFor(cond, what, timeoutMs = 20000) {
  const end = Date.now() + timeoutMs;
  while (!cond()) {
    if (Date.now() > end) fail(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 20));
  }
}

export function startProcess(bin, args, name) {
  const p = spawn(bin, args, { env: { ...process.env, SKIP_DEFAULT_XML_FILE: "1" }, stdio: ["ignore", "pipe", "pipe"] });
  p.out = "";
  p.stdout.on("data", (d) => (p.out += d.toString()));
  p.stderr.on("data", (d) => (p.out += d.toString()));
  p.exited = new Promise((resolve) => p.on("exit", (code, signal) => resolve({ code, signal })));
  p.label = name;
  return p;
}

// A DDS domain of this test's own: leased from 10..209 on this machine as the C++ tests and
// hpt_demo lease theirs (components/framework/include/hpt/framework/domain_lease.h: an exclusive
// flock on /dev/shm/hpt_domain_<id>.lock). Node has no flock, so util-linux's flock(1) holds the
// lock in a helper that lives as long as this process (it polls our pid twice a second). Each
// call leases another id.
export async function leaseDomain() {
  const start = process.pid % 200;
  for (let i = 0; i < 200; ++i) {
    const id = 10 + ((start + i) % 200);
    const holder = spawn("flock", ["--nonblock", "--conflict-exit-code", "75", `/dev/shm/hpt_domain_${id}.lock`,
                                   "sh", "-c", 'echo held; while kill -0 "$0" 2>/dev/null; do sleep 0.5; done',
                                   String(process.pid)],
                         { stdio: ["ignore", "pipe", "ignore"] });
    const held = await new Promise((resolve) => {
      holder.stdout.once("data", () => resolve(true));
      holder.once("exit", () => resolve(false));
      holder.once("error", (e) => fail(`flock(1) for the domain lease: ${e.message}`));
    });
    if (held) {
      holder.stdout.destroy();
      holder.unref();
      return id;
    }
  }
  fail("every DDS domain id in 10..209 is leased (/dev/shm/hpt_domain_*.lock)");
}

// hpt_console on `domain`, on a free port, once it has printed its start line; `consoleProc.out`
// holds its output.
export async function startConsole(consoleBin, domain, extraConsoleArgs = []) {
  const port = await freePort();
  const consoleProc = startProcess(
    consoleBin,
    ["--domain", String(domain), "--port", String(port), "--set-timeout-s", "5", ...extraConsoleArgs],
    "console");
  await waitFor(() => consoleProc.out.includes(`http://127.0.0.1:${port}/?token=`) ||
                      consoleProc.out.includes(`https://127.0.0.1:${port}/?token=`), "hpt_console's start line");
  // The session token, as printed on the start line (the page and every WebSocket need it).
  const token = /\?token=([A-Za-z0-9._~-]+)/.exec(consoleProc.out)[1];
  return { domain, port, token, consoleProc };
}

// The session and the console; `session.out`, `consoleProc.out` hold their output.
export async function startSession(consoleBin, sessionBin, extraConsoleArgs = []) {
  const domain = await leaseDomain();
  const session = startProcess(sessionBin, ["--domain", String(domain), "--duration-s", "300"], "session");
  return { session, ...(await startConsole(consoleBin, domain, extraConsoleArgs)) };
}

export async function stopSession({ session, consoleProc }) {
  consoleProc.kill("SIGTERM");
  const c = await consoleProc.exited;
  session.kill("SIGTERM");
  await session.exited;
  return c;
}

// The end of a test of a session: stops it, keeps hpt_console's output in `logFile`; when the
// test's body passed (`ok`) hpt_console must have exited 0 and the test says PASS, else its
// output goes to stderr beside the failure.
export async function endSession(s, ok, logFile) {
  const c = await stopSession(s);
  fs.writeFileSync(logFile, s.consoleProc.out);
  if (!ok) {
    console.error(s.consoleProc.out);
    return;
  }
  check(c.code === 0, `hpt_console exited ${c.code} (${c.signal})`);
  console.log("PASS");
}

// A protocol client: collects JSON messages and binary message data per subscription.
export class Client {
  constructor(WebSocket, url, options = {}) {
    this.ws = new WebSocket(url, ["foxglove.websocket.v1"], options);
    this.ws.binaryType = "nodebuffer";
    this.json = [];
    this.channels = new Map();  // id -> channel
    this.data = new Map();  // subscription id -> [{time, payload}]
    this.serviceResponses = [];
    this.nextSub = 1;
    this.subOf = new Map();  // channel id -> subscription id
    this.ws.on("message", (m, isBinary) => {
      if (!isBinary) {
        const j = JSON.parse(m.toString());
        this.json.push(j);
        if (j.op === "advertise") for (const c of j.channels) this.channels.set(c.id, c);
        return;
      }
      const b = Buffer.from(m);
      if (b[0] === 0x01) {
        const sub = b.readUInt32LE(1);
        const time = b.readBigUInt64LE(5);
        if (!this.data.has(sub)) this.data.set(sub, []);
        const list = this.data.get(sub);
        list.push({ time, payload: b.subarray(13) });
        if (list.length > 50) list.shift();
        list.count = (list.count || 0) + 1;
      } else if (b[0] === 0x03) {
        const serviceId = b.readUInt32LE(1);
        const callId = b.readUInt32LE(5);
        const n = b.readUInt32LE(9);
        this.serviceResponses.push({ serviceId, callId, encoding: b.subarray(13, 13 + n).toString(),
                                     payload: b.subarray(13 + n).toString() });
      }
    });
    this.opened = new Promise((resolve, reject) => {
      this.ws.on("open", resolve);
      this.ws.on("error", reject);
    });
    this.closed = new Promise((resolve) => this.ws.on("close", (code, reason) => resolve({ code, reason: reason.toString() })));
  }
  send(obj) { this.ws.send(typeof obj === "string" ? obj : JSON.stringify(obj)); }
  channel(topic) { for (const c of this.channels.values()) if (c.topic === topic) return c; return undefined; }
  subscribe(channelId) {
    const id = this.nextSub++;
    this.subOf.set(channelId, id);
    this.send({ op: "subscribe", subscriptions: [{ id, channelId }] });
    return id;
  }
  count(topic) {
    const c = this.channel(topic);
    const list = c && this.data.get(this.subOf.get(c.id));
    return list ? list.count : 0;
  }
  last(topic) {
    const c = this.channel(topic);
    const list = c && this.data.get(this.subOf.get(c.id));
    return list && list.length ? list[list.length - 1] : undefined;
  }
  find(pred) { return this.json.find(pred); }
  // The latest control status (id hpt.control): level 0 controls, 1 read-only.
  control() { return this.json.filter((j) => j.op === "status" && j.id === "hpt.control").at(-1); }
  callService(serviceId, callId, request) {
    const enc = Buffer.from("json");
    const body = Buffer.from(JSON.stringify(request));
    const head = Buffer.alloc(13);
    head[0] = 0x02;
    head.writeUInt32LE(serviceId, 1);
    head.writeUInt32LE(callId, 5);
    head.writeUInt32LE(enc.length, 9);
    this.ws.send(Buffer.concat([head, enc, body]));
  }
}

// GET `path` with the session token; the JSON body (a refusal's too), with the HTTP status.
export async function httpJson(port, path, token, headers = {}) {
  const sep = path.includes("?") ? "&" : "?";
  const r = await fetch(`http://127.0.0.1:${port}${path}${token === undefined ? "" : `${sep}token=${token}`}`, { headers });
  const body = await r.json();
  Object.defineProperty(body, "httpStatus", { value: r.status });
  return body;
}
