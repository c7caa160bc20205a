// Serves this folder and FILE.mcap over loopback HTTP, opens index.html in headless Chromium
// (Debian's, or CHROMIUM_PATH) with the Rerun web viewer loading the recording through its own
// MCAP importer, waits WAIT seconds for it to draw, and saves the screenshot to OUT. Exits 1
// when the viewer did not start or its importer reported an error for the file.
import http from "node:http";
import fs from "node:fs";
import path from "node:path";
import { chromium } from "playwright-core";

const [file, out, wait = "20"] = process.argv.slice(2);
if (!file || !out) {
  console.error("usage: shot.mjs FILE.mcap OUT.png [WAIT_S]");
  process.exit(2);
}
const here = path.dirname(new URL(import.meta.url).pathname);
const types = { ".html": "text/html", ".js": "text/javascript", ".wasm": "application/wasm", ".mcap": "application/octet-stream" };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, "http://x");
  let target = url.pathname === "/recording.mcap" ? path.resolve(file) : path.join(here, decodeURIComponent(url.pathname));
  // The package imports its modules without the `.js` a bundler would add.
  if (!path.extname(target) && fs.existsSync(`${target}.js`)) target = `${target}.js`;
  fs.readFile(target, (err, data) => {
    if (err) { res.writeHead(404); res.end(); return; }
    res.writeHead(200, { "Content-Type": types[path.extname(target)] ?? "application/octet-stream" });
    res.end(data);
  });
});
await new Promise((r) => server.listen(0, "127.0.0.1", r));
const port = server.address().port;
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM_PATH ?? "/usr/bin/chromium",
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
});
const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
const importErrors = [];
page.on("console", (m) => {
  if (m.type() !== "error") return;
  console.error("page:", m.text());
  if (/import|mcap/i.test(m.text())) importErrors.push(m.text());
});
await page.goto(`http://127.0.0.1:${port}/index.html?file=/recording.mcap`);
await page.waitForTimeout(Number(wait) * 1000);
const state = await page.evaluate(() => window.viewerState);
console.error("viewer:", state);
await page.screenshot({ path: out });
await browser.close();
server.close();
if (state !== "started" || importErrors.length > 0) {
  console.error(`rerun: FAIL: viewer ${state}; ${importErrors.length} import error(s)`);
  process.exit(1);
}
console.log("rerun: the web viewer imported the recording");
