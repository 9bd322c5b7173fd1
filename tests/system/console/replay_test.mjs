// The console on a replayed recording: a short live session (hpt_console_test_session, the path
// store recording from the start) is recorded with hpt_record, then hpt_replay plays the MCAP
// file on another domain, where hpt_console has never seen the live session. An independent
// client (npm `ws`) gets the complex images (640x480, decoded), the blobs annotated A-L ... C-R
// (the TOB states came from the recording too), the TOB seen with its three sources and the
// taught path with an ellipsoid per vector, as from a live session; Debian's chromium
// (playwright-core), when installed, shows the page with its six blobs and the path's vectors.
// Usage: node replay_test.mjs <hpt_console> <hpt_console_test_session> <hpt_record> <hpt_replay> <artifacts dir>
// Exit 0 pass, 1 fail, 77 skip (npm packages not installed).
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { importOrSkip, check, waitFor, startConsole, startProcess, leaseDomain, Client } from "./harness.mjs";

const { WebSocket } = await importOrSkip("ws");
const [consoleBin, sessionBin, recordBin, replayBin, artifacts] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
const dir = fs.mkdtempSync(path.join(os.tmpdir(), "hpt_console_replay_"));
const mcap = path.join(dir, "session.mcap");
const live = await leaseDomain(), played = await leaseDomain();
let ok = false;
let context;
const procs = [];
try {
  // Record 6 s of the live session.
  const session = startProcess(sessionBin, ["--domain", String(live), "--duration-s", "40", "--record"], "session");
  procs.push(session);
  const recorder = startProcess(recordBin, ["-o", mcap, "--domain", String(live), "--duration-s", "6",
                                            "--status-period-s", "0"], "record");
  procs.push(recorder);
  const rec = await recorder.exited;
  check(rec.code === 0, `hpt_record exited ${rec.code}: ${recorder.out}`);
  session.kill("SIGTERM");
  await session.exited;
  check(fs.statSync(mcap).size > 100000, `the recording has ${fs.statSync(mcap).size} bytes`);

  // Replay it, looping, on another domain with the console there.
  const c = await startConsole(consoleBin, played);
  procs.push(c.consoleProc);
  const replay = startProcess(replayBin, [mcap, "--domain", String(played), "--loop"], "replay");
  procs.push(replay);
  const a = new Client(WebSocket, `ws://127.0.0.1:${c.port}/?token=${c.token}`);
  await a.opened;
  await waitFor(() => ["hpt/vision/complex_image_vga", "hpt_console/blobs", "hpt_console/state", "hpt_console/taught_path"]
                        .every((t) => a.channel(t)), "the replayed topics and the derived channels", 30000);
  for (const t of ["hpt/vision/complex_image_vga", "hpt_console/blobs", "hpt_console/state", "hpt_console/taught_path"]) {
    a.subscribe(a.channel(t).id);
  }
  await waitFor(() => a.count("hpt/vision/complex_image_vga") >= 5, "five replayed images");
  const image = a.last("hpt/vision/complex_image_vga").payload;
  check(image.readUInt32LE(28) === 640 && image.readUInt32LE(32) === 480, "a replayed image of 640x480");
  const labels = () => JSON.parse(a.last("hpt_console/blobs").payload.toString()).texts.map((x) => x.text)
    .filter((x) => !x.startsWith("D-")).sort().join(" ");
  await waitFor(() => a.last("hpt_console/blobs") && labels() === "A-L A-R B-L B-R C-L C-R", "the blobs named A, B, C");
  const state = () => JSON.parse(a.last("hpt_console/state").payload.toString());
  await waitFor(() => a.last("hpt_console/state") && state().tob?.sources_seen === 3 && state().path_points >= 5,
                "the TOB with three sources and five taught vectors", 30000);
  const scene = JSON.parse(a.last("hpt_console/taught_path").payload.toString()).entities[0];
  const vectors = scene.lines.reduce((n, l) => n + l.points.length, 0);
  check(vectors >= 5 && scene.spheres.length === vectors && scene.spheres.every((x) => x.size.x > 0),
        `the replayed path: ${vectors} vectors, ${scene.spheres.length} ellipsoids`);

  let browser = "chromium not run (playwright-core or /usr/bin/chromium missing)";
  const pw = await import("playwright-core").catch(() => null);
  if (pw && fs.existsSync("/usr/bin/chromium")) {
    context = await pw.chromium.launchPersistentContext(fs.mkdtempSync(path.join(dir, "chromium_")), {
      executablePath: "/usr/bin/chromium", headless: true,
      args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync"],
    });
    const page = context.pages()[0] ?? (await context.newPage());
    await page.goto(`http://127.0.0.1:${c.port}/?token=${c.token}`);
    await page.waitForFunction(() => document.getElementById("blob-count").textContent === "6" &&
                                     Number(document.getElementById("view3d").dataset.ellipses) >= 5,
                               null, { timeout: 20000 }).catch(() => check(false, "the page on the replay: six blobs, five ellipses"));
    browser = `the page showed 6 blobs and ${await page.locator("#points").textContent()} vectors`;
  }
  console.log(`replay: ${fs.statSync(mcap).size} bytes recorded; the console on the replay got ` +
              `${a.count("hpt/vision/complex_image_vga")} images, blobs ${labels()}, ${vectors} vectors; ${browser}`);
  ok = true;
} finally {
  if (context) await context.close();
  for (const p of procs.reverse()) {
    if (p.exitCode === null && p.signalCode === null) {
      p.kill("SIGTERM");
      await p.exited;
    }
  }
  fs.writeFileSync(path.join(artifacts, "replay_console.log"), procs.map((p) => `[${p.label}]\n${p.out}`).join("\n"));
  fs.rmSync(dir, { recursive: true, force: true });
  console.log(ok ? "PASS" : "FAIL");
}
