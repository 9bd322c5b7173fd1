// The console's page in Debian's chromium (playwright-core, no browser download) against a live
// session (hpt_console_test_session over shared memory): the image arrives with its six blobs
// circled and labelled A-L ... C-R and D drawn; moving the threshold slider changes the blob extractor's threshold (the
// field shows the value the component reports) and the blob count responds (none at 255); start
// recording and the path points appear in the plots, the 3D view (with its 2-sigma ellipses and
// the frames F and G; a drag turns it) and the uncertainty band; stop and start, and the path has
// a second segment, its break listed as an operator stop; Save path writes the files (the break in
// them) where the console was told. A second browser page is read-only (told so,
// its controls disabled, a setParameters it sends refused) until it takes control; a page with a
// wrong session token is refused and says why. A screenshot is kept in the artifacts.
// Usage: node page_test.mjs <hpt_console> <hpt_console_test_session> <artifacts dir>
// Exit 0 pass, 1 fail, 77 skip (playwright-core or chromium not installed).
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { importOrSkip, check, startSession, endSession, waitFor, SKIP } from "./harness.mjs";

const { chromium } = await importOrSkip("playwright-core");
const browserPath = "/usr/bin/chromium";
if (!fs.existsSync(browserPath)) {
  console.log("SKIP: /usr/bin/chromium is not installed (tools/setup.sh --with-test-tools)");
  process.exit(SKIP);
}
const [consoleBin, sessionBin, artifacts] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
const savedDir = path.join(artifacts, "page_saved");
fs.rmSync(savedDir, { recursive: true, force: true });
const s = await startSession(consoleBin, sessionBin, ["--save-dir", savedDir]);
const profile = fs.mkdtempSync(path.join(os.tmpdir(), "hpt_console_chromium_"));
let context;
let page;
let ok = false;
try {
  context = await chromium.launchPersistentContext(profile, {
    executablePath: browserPath,
    headless: true,
    viewport: { width: 1280, height: 860 },
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync"],
  });
  page = context.pages()[0] ?? (await context.newPage());
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${s.port}/?token=${s.token}`);
  const text = (sel) => page.locator(sel).first().textContent();
  const until = (fn, what) => page.waitForFunction(fn, null, { timeout: 20000 }).catch(() => check(false, `page: ${what}`));

  await until(() => document.getElementById("blob-count").textContent === "6", "six blobs");
  await until(() => document.getElementById("blob-labels").textContent === "A-L A-R B-L B-R C-L C-R", "the blob labels A, B, C");
  await until(() => document.getElementById("desired").textContent === "drawn", "the desired point D");
  const lit = await page.evaluate(() => {
    const c = document.getElementById("image");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 200) ++n;
    return n;
  });
  check(lit > 200, `${lit} bright pixels on the image canvas`);
  // The image's age when drawn, from its capture stamp (the console's monotonic clock) on the
  // page's wall clock: positive, and not the clocks' whole difference (some 1.8e12 ms).
  await until(() => document.getElementById("age99").textContent !== "-", "the image age");
  const ages = [Number(await text("#age50")), Number(await text("#age99"))];
  check(ages[0] > 0 && ages[0] <= ages[1] && ages[1] < 60000, `image capture -> drawn p50 / p99 ${ages.join(" / ")} ms`);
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
  // The 3D view (the path, its 2-sigma ellipses, the frames F and G) and the uncertainty band.
  await until(() => Number(document.getElementById("view3d").dataset.ellipses) >= 8 &&
                    document.getElementById("view3d").dataset.frames.split(" ").sort().join(" ") === "F G",
              "the 3D view with eight ellipses and the frames F and G");
  const view = await page.evaluate(() => {
    // Pixels that pass `test`, outside the bottom-left corner where W's axes are drawn.
    const count = (id, test) => {
      const c = document.getElementById(id);
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) {
        const x = (i / 4) % c.width, y = Math.floor(i / 4 / c.width);
        if ((x > 70 || y < c.height - 60) && test(d[i], d[i + 1], d[i + 2])) ++n;
      }
      return n;
    };
    const c = document.getElementById("view3d");
    return {
      path: count("view3d", (r, g, b) => r > 200 && g > 100 && g < 180 && b < 80),
      red: count("view3d", (r, g, b) => r > 200 && g < 100 && b < 100),
      blue: count("view3d", (r, g, b) => b > 200 && r < 120),
      band: count("plot-sigma", (r, g, b) => r + g + b > 60),
      k: Number(c.dataset.exaggeration), sigma: document.getElementById("sigma").textContent,
    };
  });
  check(view.path > 20, `the 3D view has ${view.path} path-coloured pixels`);
  check(view.red > 20 && view.blue > 20, `the frames' x and z axes: ${view.red} red, ${view.blue} blue pixels`);
  check(view.band > 100, `the uncertainty plot has ${view.band} lit pixels`);
  const sigmas = view.sigma.split(" / ").map(Number);
  check(sigmas.length === 3 && sigmas.every((x) => x > 0 && x < 1000), `2 sigma x / y / z '${view.sigma}' um`);
  check(view.k >= 1, `the ellipses' enlargement ${view.k}`);
  // A drag turns the view about W's z.
  await page.locator("#view3d").scrollIntoViewIfNeeded();
  const box = await page.locator("#view3d").boundingBox();
  await page.mouse.move(box.x + 100, box.y + 100);
  await page.mouse.down();
  await page.mouse.move(box.x + 220, box.y + 100, { steps: 6 });
  await page.mouse.up();
  const azimuth = Number(await page.locator("#view3d").getAttribute("data-azimuth"));
  check(Math.abs(azimuth - (-2.2 - 1.2)) < 0.05, `the view's azimuth after a drag of 120 px: ${azimuth} rad`);
  // Stop and start: the path gets a second segment, the break its reason.
  await page.locator("#stop").click();
  await until(() => document.querySelector('[data-rep="path.record"]').textContent === "false", "recording off");
  await page.locator("#start").click();
  await until(() => document.getElementById("segments").textContent === "2", "a second segment after stop and start");
  await until(() => /^1: operator_stop before vector [0-9]+$/.test(document.getElementById("breaks").textContent),
              "the break listed with its reason");
  // Save: the console writes the path files where it was told, and the page says so.
  await page.locator("#save").click();
  await until(() => [...document.querySelectorAll("#log li")].some((li) => /saved [0-9]+ points to /.test(li.textContent)),
              "the save's answer in the alerts");
  const savedCsv = fs.readFileSync(path.join(savedDir, "taught_path.csv"), "utf8").trim().split("\n");
  check(savedCsv.filter((l) => /^[0-9]/.test(l)).length >= 8 && savedCsv.some((l) => /^#break,operator_stop,/.test(l)),
        `the saved CSV: ${savedCsv.length} lines, its break ${savedCsv.find((l) => l.startsWith("#break")) ?? "missing"}`);
  check(fs.existsSync(path.join(savedDir, "taught_path.txt")), "no taught_path.txt saved");
  await until(() => document.getElementById("control").textContent === "in control", "the first page in control");
  // Play back: the button sends the session command, which the session (as hpt_client) gets.
  await page.locator("#play").click();
  await waitFor(() => /session command 1 \(seq [0-9]+\): play back/.test(s.session.out), "the session's play-back command");

  // A second browser page: read-only, told so, its settings disabled; what it sends is refused.
  const page2 = await context.newPage();
  page2.on("pageerror", (e) => errors.push(String(e)));
  await page2.goto(`http://127.0.0.1:${s.port}/?token=${s.token}`);
  const until2 = (fn, what) => page2.waitForFunction(fn, null, { timeout: 20000 }).catch(() => check(false, `page 2: ${what}`));
  await until2(() => document.getElementById("control").textContent === "read-only", "the second page read-only");
  await until2(() => document.getElementById("p-threshold").disabled && document.getElementById("start").disabled &&
                     !document.getElementById("take").hidden, "the second page's controls disabled, Take control offered");
  await page2.evaluate(() => send({ op: "setParameters", id: "ro", parameters: [{ name: "extractor.threshold_dn", value: 200 }] }));
  await until2(() => [...document.querySelectorAll("#log li.error")].some((li) => /read-only/.test(li.textContent)),
               "the refusal of its setParameters in the alerts");
  check(await text('[data-rep="extractor.threshold_dn"]') === "128", "the read-only page's request changed the threshold");
  // It takes control; the first page becomes read-only.
  await page2.locator("#take").click();
  await until2(() => document.getElementById("control").textContent === "in control", "the second page in control");
  await until(() => document.getElementById("control").textContent === "read-only" &&
                    document.getElementById("p-threshold").disabled, "the first page read-only");
  await page2.close();
  await until(() => document.getElementById("control").textContent === "in control", "control back to the first page");

  // A wrong token: refused, and the page says why.
  const page3 = await context.newPage();
  await page3.goto(`http://127.0.0.1:${s.port}/?token=wrong${s.token}`);
  await page3.waitForFunction(() => /refused: session token wrong/.test(document.getElementById("link").textContent),
                              null, { timeout: 20000 }).catch(() => check(false, "page 3: the wrong token's refusal"));
  check(await page3.locator("#blob-count").textContent() === "0", "a refused page shows blobs");
  const refusedText = await page3.locator("#link").textContent();
  await page3.close();
  await page.screenshot({ path: path.join(artifacts, "console.png"), fullPage: true });
  check(errors.length === 0, `page errors: ${errors.join("; ")}`);
  console.log(`page: 6 blobs labelled ${await text("#blob-labels")}, mode '${mode}', threshold 255 -> 0 blobs, ` +
              `image capture -> drawn p50 ${await text("#age50")} p99 ${await text("#age99")} ms, ` +
              `${await text("#points")} path points, ${await text("#fps")} fps, dropped ${await text("#dropped")}; ` +
              `a second page read-only until it took control; wrong token: '${refusedText}'`);
  ok = true;
} finally {
  // A failure's screenshot, to see what the page showed.
  if (!ok && page) await page.screenshot({ path: path.join(artifacts, "console_failed.png"), fullPage: true }).catch(() => {});
  if (context) await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
  await endSession(s, ok, path.join(artifacts, "page_console.log"));
}
