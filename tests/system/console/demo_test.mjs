// hpt_demo --console: the live teaching session (the emulated PUMA on a pty, the adapter, the
// world and the client) with the operator's console served by the demo itself. An independent
// client (npm `ws`) connects to the address the demo prints, sees the controller tracking and the
// taught path grow on the console's summary and scene, and the demo ends by itself (standard
// input is no terminal: it neither waits to start nor keeps the console after), after the client
// plays the path back on the console's Play back (the world's operator holding the TOB). Debian's
// chromium (playwright-core), when installed, shows the page during the session: the screenshot
// is kept in the artifacts (demo_console.png).
// Usage: node demo_test.mjs <hpt_demo> <artifacts dir>
// Exit 0 pass, 1 fail, 77 skip (npm packages not installed).
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { importOrSkip, check, waitFor, freePort, Client } from "./harness.mjs";

const { WebSocket } = await importOrSkip("ws");
const [demoBin, artifacts] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
const out = fs.mkdtempSync(path.join(os.tmpdir(), "hpt_demo_console_"));
const port = await freePort();
const demo = spawn(demoBin, ["--console", "--console-port", String(port), "--out", out, "--length-mm", "150",
                             "--no-playback", "--timeout-s", "120"],
                   { env: { ...process.env, SKIP_DEFAULT_XML_FILE: "1" }, stdio: ["ignore", "pipe", "pipe"] });
demo.out = "";
demo.stdout.on("data", (d) => (demo.out += d.toString()));
demo.stderr.on("data", (d) => (demo.out += d.toString()));
const exited = new Promise((resolve) => demo.on("exit", (code, signal) => resolve({ code, signal })));
let ok = false;
let context;
try {
  await waitFor(() => /demo: the console: http:\/\/127\.0\.0\.1:[0-9]+\/\?token=/.test(demo.out), "the demo's console line", 30000);
  const token = /demo: the console: http:\/\/127\.0\.0\.1:([0-9]+)\/\?token=([0-9a-f]+)/.exec(demo.out);
  check(Number(token[1]) === port, `the console on port ${token[1]}, asked ${port}`);
  // The page first, so that it is the controlling connection (its screenshot shows the controls live).
  const pw = await import("playwright-core").catch(() => null);
  let page;
  if (pw && fs.existsSync("/usr/bin/chromium")) {
    context = await pw.chromium.launchPersistentContext(fs.mkdtempSync(path.join(out, "chromium_")), {
      executablePath: "/usr/bin/chromium", headless: true, viewport: { width: 1280, height: 860 },
      args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync"],
    });
    page = context.pages()[0] ?? (await context.newPage());
    await page.goto(`http://127.0.0.1:${port}/?token=${token[2]}`);
    await page.waitForFunction(() => document.getElementById("control").textContent === "in control", null,
                               { timeout: 20000 }).catch(() => check(false, "the page in control"));
  }
  const a = new Client(WebSocket, `ws://127.0.0.1:${port}/?token=${token[2]}`);
  await a.opened;
  await waitFor(() => a.channel("hpt_console/state") && a.channel("hpt_console/taught_path"), "the console's channels");
  a.subscribe(a.channel("hpt_console/state").id);
  a.subscribe(a.channel("hpt_console/taught_path").id);
  const state = () => JSON.parse(a.last("hpt_console/state").payload.toString());
  await waitFor(() => a.last("hpt_console/state") && state().mode_name === "tracking", "the controller tracking", 40000);
  await waitFor(() => a.last("hpt_console/state") && state().path_points >= 5, "five taught vectors on the console", 40000);
  let shot = "no screenshot (playwright-core or /usr/bin/chromium missing)";
  if (page) {
    await page.waitForFunction(() => Number(document.getElementById("points").textContent) >= 12 &&
                                     Number(document.getElementById("view3d").dataset.ellipses) >= 12,
                               null, { timeout: 40000 }).catch(() => check(false, "the page: twelve vectors with their ellipses"));
    await page.screenshot({ path: path.join(artifacts, "demo_console.png"), fullPage: true });
    shot = `the page showed ${await page.locator("#points").textContent()} vectors (demo_console.png)`;
    await context.close();
    context = undefined;
  }
  // Play back from the console (the page is gone, so this client controls): the client ends
  // teaching and plays the path back although the demo runs with --no-playback, and the world's
  // operator stops where the TOB is.
  await waitFor(() => a.control()?.level === 0, "control of the console for the ws client");
  const services = a.find((j) => j.op === "advertiseServices");
  const play = services?.services.find((x) => x.name === "session/play_back");
  check(play, `the console offers no session/play_back: ${JSON.stringify(services)}`);
  a.callService(play.id, 1, {});
  await waitFor(() => a.serviceResponses.some((r) => r.callId === 1) ||
                      a.find((j) => j.op === "serviceCallFailure" && j.callId === 1), "session/play_back's answer");
  check(a.serviceResponses.some((r) => r.callId === 1 && JSON.parse(r.payload).ok),
        `session/play_back: ${JSON.stringify(a.find((j) => j.op === "serviceCallFailure"))}`);
  await waitFor(() => /world: play back asked for: the operator holds the TOB where it is/.test(demo.out),
                "the world's operator holding the TOB", 20000);
  const seen = state().path_points;
  const scene = JSON.parse(a.last("hpt_console/taught_path").payload.toString()).entities[0];
  const vectors = scene.lines.reduce((n, l) => n + l.points.length, 0);
  check(vectors >= 5 && scene.spheres.every((x) => x.size.x > 0), `the scene: ${vectors} vectors, every one with an ellipsoid`);
  // A guard against a hang (not a speed bound); unref'd, so that it never holds the test open.
  const end = await Promise.race([exited, new Promise((r) => setTimeout(() => r({ code: "timeout" }), 150000).unref())]);
  check(end.code === 0, `hpt_demo exited ${end.code} (${end.signal ?? ""})`);
  check(/demo: the console stopped \([0-9]+ topics forwarded/.test(demo.out), "the demo's console did not say it stopped");
  const taught = Number(/taught: ([0-9]+) vectors/.exec(demo.out)?.[1] ?? -1);
  check(taught >= seen, `the demo taught ${taught} vectors, the console had seen ${seen}`);
  check(/client: the operator asked to play the path back/.test(demo.out) && /played back vs taught: /.test(demo.out),
        "the demo did not play the path back on the console's command");
  console.log(`demo --console: tracking and ${seen} vectors on the console during the session (${vectors} in the ` +
              `scene, each with its ellipsoid), ${taught} taught in all; ${shot}`);
  ok = true;
} finally {
  if (context) await context.close();
  if (demo.exitCode === null) {
    demo.kill("SIGINT");
    await exited;
  }
  fs.writeFileSync(path.join(artifacts, "demo_console.log"), demo.out);
  fs.rmSync(out, { recursive: true, force: true });
  if (ok) console.log("PASS");
  else console.error(demo.out);
}
