// hpt_console over TLS (--tls): a certificate for 127.0.0.1 made by the openssl command for this
// run; the console serves the page over https and the Foxglove protocol over wss. An independent
// client (npm `ws`) that trusts only that certificate verifies it, gets serverInfo and the
// advertisements, and receives complex images that decode to 640x480; Node's https client fetches
// the page the same way. A client that does not trust the certificate is refused by its own TLS
// check, and plain http on the port gets no page. Debian's chromium (playwright-core), told to
// accept the certificate, shows the page with the six blobs over wss. Bad PEM files (missing, a
// certificate without its key, the key of another certificate) exit 2 naming the file and the
// problem, before anything starts.
// Usage: node tls_test.mjs <hpt_console> <hpt_console_test_session> <artifacts dir>
// Exit 0 pass, 1 fail, 77 skip (npm packages or the openssl command not installed).
import { execFileSync, spawnSync } from "node:child_process";
import fs from "node:fs";
import https from "node:https";
import os from "node:os";
import path from "node:path";
import { importOrSkip, check, waitFor, startSession, endSession, Client, SKIP } from "./harness.mjs";

const { WebSocket } = await importOrSkip("ws");
const [consoleBin, sessionBin, artifacts] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
if (spawnSync("openssl", ["version"]).status !== 0) {
  console.log("SKIP: the openssl command is not installed (tools/setup.sh installs it)");
  process.exit(SKIP);
}

// A self-signed certificate for 127.0.0.1 (P-256), and the PEM hpt_console takes: certificate, then key.
const dir = fs.mkdtempSync(path.join(os.tmpdir(), "hpt_console_tls_"));
function makeCertificate(name) {
  const key = path.join(dir, `${name}.key`), crt = path.join(dir, `${name}.crt`);
  execFileSync("openssl", ["req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
                           "-keyout", key, "-out", crt, "-days", "2", "-subj", `/CN=${name}`,
                           "-addext", "subjectAltName=IP:127.0.0.1"], { stdio: "ignore" });
  return { key: fs.readFileSync(key, "utf8"), crt: fs.readFileSync(crt, "utf8") };
}
const mine = makeCertificate("hpt-console-test"), other = makeCertificate("another");
const pem = path.join(dir, "console.pem");
fs.writeFileSync(pem, mine.crt + mine.key);

// Bad PEM files: exit 2, the file and the problem named, before the participant or the port.
for (const [content, why] of [[null, /no such file/], [mine.crt, /no unencrypted PEM private key/],
                              [mine.crt + other.key, /the private key is not the certificate's/]]) {
  const bad = path.join(dir, "bad.pem");
  fs.rmSync(bad, { force: true });
  if (content !== null) fs.writeFileSync(bad, content);
  const r = spawnSync(consoleBin, ["--domain", "1", "--port", "0", "--tls", bad], { encoding: "utf8", timeout: 20000 });
  check(r.status === 2 && r.stderr.includes(`tls_pem '${bad}'`) && why.test(r.stderr),
        `--tls with a bad file: exit ${r.status}, '${r.stderr.trim()}' (expected ${why})`);
}

const s = await startSession(consoleBin, sessionBin, ["--tls", pem]);
let ok = false;
let context;
try {
  check(s.consoleProc.out.includes(`https://127.0.0.1:${s.port}/?token=${s.token}`) &&
        s.consoleProc.out.includes(`wss://127.0.0.1:${s.port}/?token=`), `the start line: ${s.consoleProc.out}`);
  // wss, verifying the certificate against the one made above (and its IP address).
  const a = new Client(WebSocket, `wss://127.0.0.1:${s.port}/?token=${s.token}`, { ca: mine.crt });
  await a.opened;
  await waitFor(() => a.find((j) => j.op === "serverInfo") && a.channel("hpt/vision/complex_image_vga"),
                "serverInfo and the image channel over wss");
  a.subscribe(a.channel("hpt/vision/complex_image_vga").id);
  await waitFor(() => a.count("hpt/vision/complex_image_vga") >= 3, "three complex images over wss");
  const image = a.last("hpt/vision/complex_image_vga").payload;
  const width = image.readUInt32LE(28), height = image.readUInt32LE(32);
  check(width === 640 && height === 480, `a complex image of ${width}x${height} over wss`);
  const tls = a.ws._socket;
  const protocol = tls.getProtocol();
  check(/^TLSv1\.[23]$/.test(protocol) && tls.authorized, `the TLS session: ${protocol}, authorized ${tls.authorized}`);
  a.ws.close();
  await a.closed;
  // The page over https, verified the same way.
  const page = await new Promise((resolve, reject) => {
    https.get(`https://127.0.0.1:${s.port}/`, { ca: mine.crt }, (res) => {
      let body = "";
      res.on("data", (d) => (body += d));
      res.on("end", () => resolve({ status: res.statusCode, body }));
    }).on("error", reject);
  });
  check(page.status === 200 && /<title>HumanPT console<\/title>/.test(page.body), `GET / over https: ${page.status}`);
  // A client that does not trust the certificate: its TLS check refuses the server.
  const untrusting = await new Promise((resolve) => {
    const w = new WebSocket(`wss://127.0.0.1:${s.port}/?token=${s.token}`, ["foxglove.websocket.v1"]);
    w.on("open", () => resolve("open"));
    w.on("error", (e) => resolve(e.code || String(e)));
  });
  check(/SELF_SIGNED|self-signed/.test(untrusting), `a client without the certificate: ${untrusting}`);
  // Plain http on the TLS port: no page.
  const plain = await fetch(`http://127.0.0.1:${s.port}/`).then((r) => `HTTP ${r.status}`, (e) => `error: ${e.cause?.code ?? e}`);
  check(!/HTTP 200/.test(plain), `plain http on the TLS port: ${plain}`);

  // The page in chromium over https and wss.
  const pw = await import("playwright-core").catch(() => null);
  let browser = "chromium not run (playwright-core or /usr/bin/chromium missing)";
  if (pw && fs.existsSync("/usr/bin/chromium")) {
    const profile = fs.mkdtempSync(path.join(dir, "chromium_"));
    context = await pw.chromium.launchPersistentContext(profile, {
      executablePath: "/usr/bin/chromium", headless: true, ignoreHTTPSErrors: true,
      args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync"],
    });
    const p = context.pages()[0] ?? (await context.newPage());
    await p.goto(`https://127.0.0.1:${s.port}/?token=${s.token}`);
    await p.waitForFunction(() => document.getElementById("blob-count").textContent === "6", null, { timeout: 20000 })
      .catch(() => check(false, "the page over https: six blobs"));
    check(await p.locator("#link").textContent() === "connected", "the page's WebSocket over wss");
    browser = "the page over https showed 6 blobs through wss";
  }
  console.log(`tls: bad PEM files refused (3); wss ${protocol} verified, 640x480 images; https page; ` +
              `untrusted client: ${untrusting}; plain http: ${plain}; ${browser}`);
  ok = true;
} finally {
  if (context) await context.close();
  fs.rmSync(dir, { recursive: true, force: true });
  await endSession(s, ok, path.join(artifacts, "tls_console.log"));
}
