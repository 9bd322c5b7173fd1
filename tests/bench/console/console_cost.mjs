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
// CLOCK_MONOTONIC, which Node's hrtime reads), the rate the pages draw and their images' age when
// their message event ran and when drawn (the page's own measures, of the images it drew).
// With HPT_CONSOLE_ROUNDS=R the phases are interleaved instead: R rounds of three blocks of
// `phase seconds` each with 0, 1 and 3 pages shown (in the order 0 1 3, then 3 1 0, ...; pages
// not shown wait on about:blank, 1 s to settle after each switch), so that the machine's drift
// falls on every setting alike; each setting's p99 is pooled over its blocks, and its ratio to
// no page comes with a 90 % interval from resampling the blocks (2000 draws, seeded).
// Usage: node console_cost.mjs <hpt_demo> <hpt_console> <out dir> [phase seconds, default 9]
// Writes <out>/console_cost.txt (the table) and <out>/metrics.txt (key value lines).
// Exit 0 done, 1 failed, 77 the npm test tools or chromium missing.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { spawn } from "node:child_process";
import { importOrSkip, freePort, waitFor, leaseDomain, Client, SKIP } from "../../system/console/harness.mjs";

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
const rounds = Number(process.env.HPT_CONSOLE_ROUNDS || 0);
// The phases (or the rounds, each switch taking about 3 s with its page loads) and the pages'
// start must fit the client's longest teaching phase (teach_timeout_s), which ends the session:
// the demo runs its own session file with that set to the run's length and 60 s to spare.
const runS = rounds > 0 ? rounds * 3 * (phaseS + 3) : 4 * phaseS;
if (!(phaseS > 0 && Number.isInteger(rounds) && rounds >= 0 && runS <= 3600)) {
  console.error(`console_cost.mjs: phase ${phaseArg} s, ${rounds} rounds: the run (${runS} s) must be within 1 h`);
  process.exit(2);
}
fs.mkdirSync(out, { recursive: true });
const demoSession = fs.readFileSync(new URL("../../../config/deploy/teach_demo_session.yaml", import.meta.url), "utf8");
if (!/^session:\n/m.test(demoSession)) throw new Error("teach_demo_session.yaml has no 'session:' block");
const sessionFile = path.join(out, "session.yaml");
fs.writeFileSync(sessionFile, demoSession.replace(/^session:\n/m, `session:\n  teach_timeout_s: ${runS + 100}\n`));
const domain = await leaseDomain();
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
// A slow operator over 900 mm (10 mm/s, slower for long runs): the teaching outlasts the start
// of the pages and the run, with 40 s to spare.
const speed = Math.min(10, 900 / (runS + 40));
const demo = start(demoBin, ["--domain", String(domain), "--session", sessionFile, "--out", path.join(out, "demo"),
                             "--length-mm", "900",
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
// Each command once: a cycle without a new screw repeats the last one with its old stamp (a
// cycle later), which is not a latency (the demo's report counts each capture once, too).
let lastCmd = 0;
reports.ws.on("message", (m, isBinary) => {
  if (!isBinary || m[0] !== 0x01) return;
  const r = corrReader.readMessage(m.subarray(13));
  const stamp = Number(r.header.stamp_ns), cmd = Number(r.command_stamp_ns);
  const fresh = cmd !== lastCmd;
  lastCmd = cmd;
  if (phase !== null && fresh && cmd > 0 && stamp >= cmd) samples.corr.push((stamp - cmd) / 1e6);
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
const blocks = [];  // interleaved: {n, corr, cpu}
const sleep = (s) => new Promise((r) => setTimeout(r, s * 1000));
try {
  if (rounds > 0) {
    for (let i = 0; i < 3; ++i) {
      const page = await browser.newPage({ viewport: { width: 1280, height: 860 } });
      page.shown = false;
      pages.push(page);
    }
    const show = async (n) => {
      for (let i = 0; i < pages.length; ++i) {
        if (i < n && !pages[i].shown) {
          await pages[i].goto(`http://127.0.0.1:${port}/?token=${token}`);
          await pages[i].waitForFunction(() => Number(document.getElementById("blob-count").textContent) > 0, null,
                                         { timeout: 30000 });
        } else if (i >= n && pages[i].shown) {
          await pages[i].goto("about:blank");
        }
        pages[i].shown = i < n;
      }
    };
    for (let r = 0; r < rounds; ++r) {
      for (const n of r % 2 === 0 ? [0, 1, 3] : [3, 1, 0]) {
        await show(n);
        await sleep(1);
        samples.corr = [];
        const t0 = now(), c0 = cpuTicks();
        phase = n;
        await sleep(phaseS);
        phase = null;
        const dt = Number(now() - t0) / 1e9;
        blocks.push({ n, corr: samples.corr, cpu: (cpuTicks() - c0) / ticksPerS / dt * 100 });
        if (demo.exitCode !== null) throw new Error(`hpt_demo ended in round ${r + 1}: ${demo.out.slice(-2000)}`);
      }
    }
  }
  // "client": no page, the image probe alone.
  for (const label of rounds > 0 ? [] : ["0", "client", "1", "3"]) {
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
    const pageT0 = [];
    for (const p of pages) pageT0.push(await p.evaluate(() => performance.now()));
    const t0 = now(), c0 = cpuTicks(), o0 = demo.out.length;
    phase = n;
    await new Promise((r) => setTimeout(r, phaseS * 1000));
    phase = null;
    const dt = Number(now() - t0) / 1e9, cpu = (cpuTicks() - c0) / ticksPerS / dt * 100;
    const shown = [], drawnAges = [], receivedAges = [];
    for (const [i, p] of pages.entries()) {
      shown.push(Number(await p.locator("#shown-fps").textContent()));
      // The page's own capture -> drawn ages (console.js state.ages) of this phase.
      const ages = await p.evaluate((t) => state.ages.filter((a) => a[0] >= t), pageT0[i]);
      drawnAges.push(...ages.map((a) => a[1]));
      receivedAges.push(...ages.map((a) => a[2]));
    }
    const linkLost = (demo.out.slice(o0).match(/link lost:/g) || []).length;
    rows.push({ n, label, linkLost, corrN: samples.corr.length, p50: pct(samples.corr, 0.5), p99: pct(samples.corr, 0.99),
                cpu, fps: samples.imgCount / dt, imgP50: pct(samples.img, 0.5), imgP99: pct(samples.img, 0.99),
                shown: shown.length ? Math.min(...shown) : NaN, drawnN: drawnAges.length,
                drawnP50: pct(drawnAges, 0.5), drawnP99: pct(drawnAges, 0.99),
                receivedP50: pct(receivedAges, 0.5), receivedP99: pct(receivedAges, 0.99) });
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
if (rounds > 0) {
  // Each setting's pooled p99 and its ratio to no page; the interval resamples each setting's
  // blocks with replacement (a small LCG, seeded: the same draws in every run).
  let seed = 12345;
  const rand = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);
  const of = (n) => blocks.filter((b) => b.n === n);
  const pooled = (bs) => pct(bs.flatMap((b) => b.corr), 0.99);
  const resample = (bs) => Array.from(bs, () => bs[Math.floor(rand() * bs.length)]);
  const lines = ["| browsers | blocks | corrections | capture -> CORRECTION p50 / p99 ms (pooled) | p99 / p99 with no page (90 % interval) | console CPU % of a core |",
                 "|---|---|---|---|---|---|"];
  const metrics = [];
  const base = of(0);
  for (const n of [0, 1, 3]) {
    const bs = of(n), all = bs.flatMap((b) => b.corr);
    const ratio = pooled(bs) / pooled(base);
    const draws = [];
    for (let k = 0; k < 2000; ++k) draws.push(pooled(resample(bs)) / pooled(resample(base)));
    const lo = pct(draws, 0.05), hi = pct(draws, 0.95);
    const cpu = bs.reduce((a, b) => a + b.cpu, 0) / bs.length;
    lines.push(`| ${n} | ${bs.length} | ${all.length} | ${f(pct(all, 0.5))} / ${f(pooled(bs))} | ` +
               `${n === 0 ? "1" : `${f(ratio, 3)} (${f(lo, 3)}-${f(hi, 3)})`} | ${f(cpu, 1)} |`);
    metrics.push(`browsers_${n}_corr_p99_ms ${pooled(bs)}`, `browsers_${n}_p99_ratio ${ratio}`,
                 `browsers_${n}_p99_ratio_lo ${lo}`, `browsers_${n}_p99_ratio_hi ${hi}`, `browsers_${n}_console_cpu_pct ${cpu}`);
  }
  const demoLoop = (/loop: [^\n]*/.exec(demo.out) || ["loop: (no summary)"])[0];
  const linkLost = (demo.out.match(/link lost:/g) || []).length;
  const table = `${lines.join("\n")}\n(${os.cpus().length} cores, load ${os.loadavg()[0].toFixed(1)} at the end, ${rounds} rounds ` +
                `of 0 / 1 / 3 pages, ${phaseS} s blocks, one demo run; ${linkLost} link-lost reports in the whole run)\n` +
                `hpt_demo, whole run: ${demoLoop}\n`;
  fs.writeFileSync(path.join(out, "console_cost.txt"), table);
  fs.writeFileSync(path.join(out, "metrics.txt"), `${metrics.join("\n")}\n`);
  console.log(table);
  process.exit(0);
}
const lines = ["| browsers | corrections | link lost | capture -> CORRECTION p50 / p99 ms | console CPU % of a core | images at a client fps | capture -> client p50 / p99 ms | pages draw fps (slowest) | capture -> in the page p50 / p99 ms | capture -> drawn p50 / p99 ms (drawn images, all pages) |",
               "|---|---|---|---|---|---|---|---|---|---|"];
const metrics = [];
for (const r of rows) {
  const images = r.label !== "0";
  lines.push(`| ${r.label === "client" ? "0, a ws client" : r.n} | ${r.corrN} | ${r.linkLost} | ${f(r.p50)} / ${f(r.p99)} | ` +
             `${f(r.cpu, 1)} | ${images ? f(r.fps, 1) : "-"} | ${images ? `${f(r.imgP50)} / ${f(r.imgP99)}` : "-"} | ` +
             `${r.n ? f(r.shown, 1) : "-"} | ${r.n ? `${f(r.receivedP50)} / ${f(r.receivedP99)}` : "-"} | ` +
             `${r.n ? `${f(r.drawnP50)} / ${f(r.drawnP99)} (${r.drawnN})` : "-"} |`);
  const k = `browsers_${r.label}`;
  metrics.push(`${k}_link_lost ${r.linkLost}`, `${k}_corr_p50_ms ${r.p50}`, `${k}_corr_p99_ms ${r.p99}`,
               `${k}_console_cpu_pct ${r.cpu}`, `${k}_image_fps ${r.fps}`,
               `${k}_image_latency_p50_ms ${r.imgP50}`, `${k}_image_latency_p99_ms ${r.imgP99}`,
               `${k}_drawn_latency_p50_ms ${r.drawnP50}`, `${k}_drawn_latency_p99_ms ${r.drawnP99}`,
               `${k}_received_latency_p99_ms ${r.receivedP99}`);
}
const demoLoop = (/loop: [^\n]*/.exec(demo.out) || ["loop: (no summary)"])[0];
const demoBreaks = (/segments: [^\n]*/.exec(demo.out) || ["segments: (no summary)"])[0];
const table = `${lines.join("\n")}\n(${os.cpus().length} cores, load ${os.loadavg()[0].toFixed(1)} at the end, ${phaseS} s per ` +
              `phase, one demo run)\nhpt_demo, whole run: ${demoLoop}\nhpt_demo, whole run: ${demoBreaks}\n`;
fs.writeFileSync(path.join(out, "console_cost.txt"), table);
// Only finite values (a phase without pages has no image figures).
fs.writeFileSync(path.join(out, "metrics.txt"), `${metrics.filter((l) => Number.isFinite(Number(l.split(" ")[1]))).join("\n")}\n`);
console.log(table);
