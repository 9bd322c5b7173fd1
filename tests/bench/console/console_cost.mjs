// The console's cost to the chain, in one live demo run: hpt_demo (robot emulator on a pty, ALTER
// adapter, world, client over DDS shared memory) teaching, hpt_console on its domain, and four
// phases of equal length: no client, one WebSocket client taking the images (no browser), then
// 1 and 3 browser pages (Debian's chromium through playwright-core) showing the console beside
// it. The client-only phase tells the console's own image delivery from the browsers' share of
// the two CPUs. Per phase: capture -> CORRECTION p50/p99 (the adapter's CorrectionReport,
// header stamp minus command_stamp_ns, read by a probe client subscribed to that topic only), the
// console's CPU (utime + stime of its process, % of one core), and with pages open the image
// stream at 640x480 as a WebSocket client receives it (a second probe subscribed to the raw
// images: frames per second and capture -> arrival latency, both stamps on this host's
// CLOCK_MONOTONIC, which Node's hrtime reads) and the rate the pages draw.
// Usage: node console_cost.mjs <hpt_demo> <hpt_console> <out dir> [phase seconds, default 9]
// Writes <out>/console_cost.txt (the table) and <out>/metrics.txt (key value lines).
// Exit 0 done, 1 failed, 77 the npm test tools or chromium missing.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { spawn } from "node:child_process";
import { importOrSkip, freePort, waitFor, Client, SKIP } from "../../system/console/harness.mjs";

const { WebSocket } = await importOrSkip("ws");
const { chromium } = await importOrSkip("playwright-core");
const omgidlParser = (await importOrSkip("@foxglove/omgidl-parser")).default ?? (await import("@foxglove/omgidl-parser"));
const omgidlSer = (await importOrSkip("@foxglove/omgidl-serialization")).default ?? (await import("@foxglove/omgidl-serialization"));
if (!fs.existsSync("/usr/bin/chromium")) {
  console.log("SKIP: /usr/bin/chromium is not installed");
  process.exit(SKIP);
}
const [demoBin, consoleBin, out, phaseArg] = process.argv.slice(2);
const phaseS = Number(phaseArg || 9);
// The four phases and the pages' start must fit the client's longest teaching phase
// (teach_timeout_s, 240 s in the demo's session file), which ends the session.
if (!(phaseS > 0 && 4 * phaseS + 40 <= 230)) {
  console.error(`console_cost.mjs: phase ${phaseArg} s: expected (0, 47.5] (the demo's teaching ends after 240 s)`);
  process.exit(2);
}
fs.mkdirSync(out, { recursive: true });
const domain = 100 + (process.pid % 50);
const port = await freePort();
const env = { ...process.env, SKIP_DEFAULT_XML_FILE: "1" };
const start = (bin, args) => {
  const p = spawn(bin, args, { env, stdio: ["ignore", "pipe", "pipe"] });
  p.out = "";
  p.stdout.on("data", (d) => (p.out += d));
  p.stderr.on("data", (d) => (p.out += d));
  p.exited = new Promise((r) => p.on("exit", (code) => r(code)));
  return p;
};
const consoleProc = start(consoleBin, ["--domain", String(domain), "--port", String(port)]);
await waitFor(() => /\?token=/.test(consoleProc.out), "hpt_console's start line");
const token = /\?token=([A-Za-z0-9._~-]+)/.exec(consoleProc.out)[1];
// A slow operator over 900 mm (10 mm/s, slower for long phases): the teaching outlasts the start
// of the pages and the four phases, with 40 s to spare.
const speed = Math.min(10, 900 / (4 * phaseS + 40));
const demo = start(demoBin, ["--domain", String(domain), "--out", path.join(out, "demo"), "--length-mm", "900",
                             "--speed-mm-s", speed.toFixed(2), "--no-playback",
                             "--timeout-s", String(Math.ceil(900 / speed + 200))]);
const url = `ws://127.0.0.1:${port}/?token=${token}`;
const now = () => process.hrtime.bigint();  // CLOCK_MONOTONIC ns

const reports = new Client(WebSocket, url);
await reports.opened;
await waitFor(() => reports.channel("hpt/robot/correction"), "the correction reports' channel", 120000);
const corr = reports.channel("hpt/robot/correction");
const corrReader = new omgidlSer.MessageReader(corr.schemaName, omgidlParser.parseIDL(corr.schema));
let phase = null;
const samples = { corr: [], img: [], imgCount: 0 };
reports.ws.on("message", (m, isBinary) => {
  if (!isBinary || m[0] !== 0x01 || phase === null) return;
  const r = corrReader.readMessage(m.subarray(13));
  const stamp = Number(r.header.stamp_ns), cmd = Number(r.command_stamp_ns);
  if (cmd > 0 && stamp >= cmd) samples.corr.push((stamp - cmd) / 1e6);
});
reports.subscribe(corr.id);
await waitFor(() => (reports.count("hpt/robot/correction") > 20), "the loop's first corrections", 120000);

const cpuTicks = () => {
  const f = fs.readFileSync(`/proc/${consoleProc.pid}/stat`, "utf8").split(") ")[1].split(" ");
  return Number(f[11]) + Number(f[12]);  // utime, stime (fields 14, 15)
};
const ticksPerS = 100;  // USER_HZ on Linux
const pct = (xs, q) => {
  if (xs.length === 0) return NaN;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(q * (s.length - 1)))];
};

const profile = fs.mkdtempSync(path.join(os.tmpdir(), "hpt_console_bench_"));
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking"] });
const pages = [];
let imageProbe = null;
const rows = [];
try {
  // "client": no page, the image probe alone.
  for (const label of ["0", "client", "1", "3"]) {
    const n = label === "client" ? 0 : Number(label);
    while (pages.length < n) {
      const page = await browser.newPage({ viewport: { width: 1280, height: 860 } });
      await page.goto(`http://127.0.0.1:${port}/?token=${token}`);
      await page.waitForFunction(() => Number(document.getElementById("blob-count").textContent) > 0, null, { timeout: 30000 });
      pages.push(page);
    }
    if (label !== "0" && !imageProbe) {
      imageProbe = new Client(WebSocket, url);
      await imageProbe.opened;
      await waitFor(() => imageProbe.channel("hpt/vision/complex_image_vga"), "the image channel");
      imageProbe.ws.on("message", (m, isBinary) => {
        if (!isBinary || m[0] !== 0x01 || phase === null) return;
        if (m.length < 13 + 12) return;
        const stamp = m.readBigInt64LE(13 + 4);  // encapsulation (4 bytes), Header.stamp_ns
        samples.img.push(Number(now() - stamp) / 1e6);
        ++samples.imgCount;
      });
      imageProbe.subscribe(imageProbe.channel("hpt/vision/complex_image_vga").id);
    }
    samples.corr = []; samples.img = []; samples.imgCount = 0;
    const t0 = now(), c0 = cpuTicks(), o0 = demo.out.length;
    phase = n;
    await new Promise((r) => setTimeout(r, phaseS * 1000));
    phase = null;
    const dt = Number(now() - t0) / 1e9, cpu = (cpuTicks() - c0) / ticksPerS / dt * 100;
    const shown = [];
    for (const p of pages) shown.push(Number(await p.locator("#shown-fps").textContent()));
    const linkLost = (demo.out.slice(o0).match(/link lost:/g) || []).length;
    rows.push({ n, label, linkLost, corrN: samples.corr.length, p50: pct(samples.corr, 0.5), p99: pct(samples.corr, 0.99),
                cpu, fps: samples.imgCount / dt, imgP50: pct(samples.img, 0.5), imgP99: pct(samples.img, 0.99),
                shown: shown.length ? Math.min(...shown) : NaN });
    if (demo.exitCode !== null) throw new Error(`hpt_demo ended during phase ${label}: ${demo.out.slice(-2000)}`);
  }
} finally {
  await browser.close();
  fs.rmSync(profile, { recursive: true, force: true });
  reports.ws.close();
  if (imageProbe) imageProbe.ws.close();
  demo.kill("SIGTERM");
  await demo.exited;
  consoleProc.kill("SIGTERM");
  await consoleProc.exited;
  fs.writeFileSync(path.join(out, "demo_output.txt"), demo.out);
  fs.writeFileSync(path.join(out, "console_output.txt"), consoleProc.out);
}
const f = (x, d = 2) => (Number.isFinite(x) ? x.toFixed(d) : "-");
const lines = ["| browsers | corrections | link lost | capture -> CORRECTION p50 / p99 ms | console CPU % of a core | images at a client fps | capture -> client p50 / p99 ms | pages draw fps (slowest) |",
               "|---|---|---|---|---|---|---|---|"];
const metrics = [];
for (const r of rows) {
  const images = r.label !== "0";
  lines.push(`| ${r.label === "client" ? "0, a ws client" : r.n} | ${r.corrN} | ${r.linkLost} | ${f(r.p50)} / ${f(r.p99)} | ` +
             `${f(r.cpu, 1)} | ${images ? f(r.fps, 1) : "-"} | ${images ? `${f(r.imgP50)} / ${f(r.imgP99)}` : "-"} | ` +
             `${r.n ? f(r.shown, 1) : "-"} |`);
  const k = `browsers_${r.label}`;
  metrics.push(`${k}_link_lost ${r.linkLost}`, `${k}_corr_p50_ms ${r.p50}`, `${k}_corr_p99_ms ${r.p99}`,
               `${k}_console_cpu_pct ${r.cpu}`, `${k}_image_fps ${r.fps}`,
               `${k}_image_latency_p50_ms ${r.imgP50}`, `${k}_image_latency_p99_ms ${r.imgP99}`);
}
const demoLoop = (/loop: [^\n]*/.exec(demo.out) || ["loop: (no summary)"])[0];
const demoBreaks = (/segments: [^\n]*/.exec(demo.out) || ["segments: (no summary)"])[0];
const table = `${lines.join("\n")}\n(${os.cpus().length} cores, load ${os.loadavg()[0].toFixed(1)} at the end, ${phaseS} s per ` +
              `phase, one demo run)\nhpt_demo, whole run: ${demoLoop}\nhpt_demo, whole run: ${demoBreaks}\n`;
fs.writeFileSync(path.join(out, "console_cost.txt"), table);
// Only finite values (a phase without pages has no image figures).
fs.writeFileSync(path.join(out, "metrics.txt"), `${metrics.filter((l) => Number.isFinite(Number(l.split(" ")[1]))).join("\n")}\n`);
console.log(table);
