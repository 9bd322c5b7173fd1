// The console's page in Debian's chromium (playwright-core, no browser download) against a live
// session (hpt_console_test_session over shared memory): the image arrives with its six blobs
// circled and labelled; moving the threshold slider changes the blob extractor's threshold (the
// field shows the value the component reports) and the blob count responds (none at 255); start
// recording and the path points appear in the plot. A screenshot is kept in the artifacts.
// Usage: node page_test.mjs <hpt_console> <hpt_console_test_session> <artifacts dir>
// Exit 0 pass, 1 fail, 77 skip (playwright-core or chromium not installed).
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { importOrSkip, check, startSession, stopSession, SKIP } from "./harness.mjs";

const { chromium } = await importOrSkip("playwright-core");
const browserPath = "/usr/bin/chromium";
if (!fs.existsSync(browserPath)) {
  console.log("SKIP: /usr/bin/chromium is not installed (tools/setup.sh --with-test-tools)");
  process.exit(SKIP);
}
const [consoleBin, sessionBin, artifacts] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
const s = await startSession(consoleBin, sessionBin);
const profile = fs.mkdtempSync(path.join(os.tmpdir(), "hpt_console_chromium_"));
let context;
let ok = false;
try {
  context = await chromium.launchPersistentContext(profile, {
    executablePath: browserPath,
    headless: true,
    viewport: { width: 1280, height: 860 },
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync"],
  });
  const page = context.pages()[0] ?? (await context.newPage());
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${s.port}/`);
  const text = (sel) => page.locator(sel).first().textContent();
  const until = (fn, what) => page.waitForFunction(fn, null, { timeout: 20000 }).catch(() => check(false, `page: ${what}`));

  await until(() => document.getElementById("blob-count").textContent === "6", "six blobs");
  await until(() => document.getElementById("blob-labels").textContent === "L1 L2 L3 R1 R2 R3", "the blob labels");
  const lit = await page.evaluate(() => {
    const c = document.getElementById("image");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 200) ++n;
    return n;
  });
  check(lit > 200, `${lit} bright pixels on the image canvas`);
  await until(() => document.querySelector('[data-rep="extractor.threshold_dn"]').textContent === "128",
              "the reported threshold 128");
  await until(() => document.getElementById("mode").textContent !== "no controller", "the controller's mode");
  const mode = await text("#mode");

  // The slider: 255 is above every disc's peak, so no blob is found; the field shows the report.
  await page.locator("#p-threshold").fill("255");
  await until(() => document.querySelector('[data-rep="extractor.threshold_dn"]').textContent === "255",
              "the reported threshold 255");
  await until(() => document.getElementById("blob-count").textContent === "0", "no blob at threshold 255");
  await page.locator("#p-threshold").fill("128");
  await until(() => document.querySelector('[data-rep="extractor.threshold_dn"]').textContent === "128",
              "the reported threshold 128 again");
  await until(() => document.getElementById("blob-count").textContent === "6", "six blobs again");

  // Teaching: start recording; the path grows in the plots.
  await page.locator("#start").click();
  await until(() => document.querySelector('[data-rep="path.record"]').textContent === "true", "recording on");
  await until(() => Number(document.getElementById("points").textContent) >= 8, "eight path points");
  const drawn = await page.evaluate(() => {
    const c = document.getElementById("plot-xy");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 200 && d[i + 1] > 100 && d[i + 2] < 80) ++n;
    return n;
  });
  check(drawn > 20, `the path plot has ${drawn} path-coloured pixels`);
  await page.screenshot({ path: path.join(artifacts, "console.png"), fullPage: true });
  check(errors.length === 0, `page errors: ${errors.join("; ")}`);
  console.log(`page: 6 blobs labelled ${await text("#blob-labels")}, mode '${mode}', threshold 255 -> 0 blobs, ` +
              `${await text("#points")} path points, ${await text("#fps")} fps, dropped ${await text("#dropped")}`);
  ok = true;
} finally {
  if (context) await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
  const c = await stopSession(s);
  fs.writeFileSync(path.join(artifacts, "page_console.log"), s.consoleProc.out);
  if (ok) {
    check(c.code === 0, `hpt_console exited ${c.code} (${c.signal})`);
    console.log("PASS");
  } else {
    console.error(s.consoleProc.out);
  }
}
