// Drives the page of `impulse live --serve` by real input (typing, Enter, clicks) in headless
// Chromium through playwright-core, and checks each step against /api/stats and the live folder.
// Usage: node page_input.js BASE_URL LIVE_DIR WORK_DIR IMPULSE   (NODE_PATH holds playwright-core;
// PAGE_SHOT_DIR=DIR keeps the screenshot of the page, page.png, there rather than in WORK_DIR)
"use strict";
const fs = require("fs");
const path = require("path");
const { execFileSync } = require("child_process");
const { chromium } = require("playwright-core");

const [base, liveDir, workDir, impulse] = process.argv.slice(2);
const t0 = Date.now();
let page = null;

function fail(what) { throw new Error(what); }
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function stats() {
  const r = await fetch(base + "/api/stats");
  if (!r.ok) fail("/api/stats answered " + r.status);
  return r.json();
}
const param = (s, key) => (s.steerable.find((p) => p.key === key) || {}).value;
// Polls until test() holds (or fails after `ms`), returning its last truthy value.
async function until(what, test, ms = 8000) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await test();
    if (v) return v;
    if (Date.now() > end) fail("timed out waiting until " + what);
    await sleep(100);
  }
}
async function frame() { return Buffer.from(await (await fetch(base + "/frame.png")).arrayBuffer()); }
// Clears a control and types into it, then presses Enter: what a viewer does.
async function typeInto(key, text) {
  const input = page.locator(`input[data-key="${key}"]`);
  await input.click();
  await input.fill("");
  await page.keyboard.type(text, { delay: 20 });
  await page.keyboard.press("Enter");
}
function step(text) { console.log(`test_page: ${((Date.now() - t0) / 1000).toFixed(1)} s  ${text}`); }

async function main() {
  const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true,
                                          args: ["--no-sandbox", "--disable-gpu", "--no-first-run"] });
  try {
    page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
    const errors = [];
    page.on("pageerror", (e) => errors.push(e.message));
    await page.goto(base + "/");
    const first = await stats();
    if (param(first, "hopper.opening") !== 9) fail("the opening did not start at 9: " + param(first, "hopper.opening"));

    // A control for every key the server steers, physics.wall_tangential among them.
    await page.waitForSelector("form.param");
    const keys = await page.$$eval("form.param", (fs) => fs.map((f) => f.dataset.key));
    const want = first.steerable.map((p) => p.key);
    if (keys.join() !== want.join()) fail(`controls ${keys} but the server steers ${want}`);
    if (!keys.includes("physics.wall_tangential")) fail("no control for physics.wall_tangential");
    step(`controls for ${keys.join(", ")}`);

    // Pause: the collision counter stands still for a second; Run: it moves again.
    await until("the page shows it running", () => page.textContent("#state").then((t) => t === "running"));
    await page.click("#run");
    await until("the API reports paused", async () => !(await stats()).running);
    const held = (await stats()).event;
    await sleep(1000);
    if ((await stats()).event !== held) fail("collisions advanced while paused");
    if ((await page.textContent("#state")) !== "paused") fail("the page does not say paused");
    step(`paused at event ${held}: no collision in 1 s`);

    // A new opening, typed: the API reports it, and the frame (the engine paused) shows it.
    const before = await frame();
    await typeInto("hopper.opening", "10");
    await until("the API reports opening 10", async () => param(await stats(), "hopper.opening") === 10);
    await until("the page reports it", () => page.textContent("#msg").then((t) => t.includes("hopper.opening = 10")));
    const after = await frame();
    if (before.equals(after)) fail("the frame did not change with the opening");
    step("typed opening 10: the API and the frame follow");

    // A refused value: the page shows the server's reason, and nothing changed.
    const event = (await stats()).event;
    await typeInto("hopper.opening", "-2");
    await until("the page shows the refusal", () => page.$eval("#msg", (m) => m.className === "err" && m.textContent));
    const msg = await page.textContent("#msg");
    if (!/^refused: hopper\.opening.*positive/.test(msg)) fail("the refusal reads: " + msg);
    const s = await stats();
    if (param(s, "hopper.opening") !== 10 || s.event !== event) fail("a refused value changed the session");
    if (!(await frame()).equals(after)) fail("a refused value changed the frame");
    step(`typed opening -2: "${msg}", the API unchanged`);

    // The key the page had no control for.
    await typeInto("physics.wall_tangential", "0.9");
    await until("the API reports wall_tangential 0.9", async () => param(await stats(), "physics.wall_tangential") === 0.9);
    step("typed wall_tangential 0.9: the API follows");

    await page.click("#run");
    await until("collisions advance after Run", async () => (await stats()).event > event + 1000, 5000);
    step(`running again: event ${(await stats()).event}`);

    // Save checkpoint and Save frame: the files the page names are in the live folder; the
    // checkpoint loads in a new session (impulse's own reader) at the event and with the
    // parameters typed above, the frame is a PNG.
    await page.click("#savecheckpoint");
    const saved = await until("the page reports the checkpoint", () => page.textContent("#msg").then((t) => /^saved /.test(t) && t));
    const [, checkpoint, savedAt] = saved.match(/^saved (\S+) at event (\d+)/) || fail("the save reply reads: " + saved);
    if (path.dirname(checkpoint) !== path.resolve(liveDir)) fail(`the checkpoint ${checkpoint} is outside ${liveDir}`);
    const loaded = execFileSync(impulse, ["live", "-q", "--out", path.join(workDir, "reload")],
                                { input: `load ${checkpoint}\nstats\n`, encoding: "utf8" });
    if (!loaded.includes(`at event ${savedAt}`) || !/opening 10,.*wall_tangential 0\.9/.test(loaded))
      fail("the checkpoint loads as: " + loaded);
    step(`Save checkpoint: ${path.basename(checkpoint)} loads at event ${savedAt} with opening 10, wall_tangential 0.9`);
    await page.click("#saveframe");
    const wrote = await until("the page reports the frame", () => page.textContent("#msg").then((t) => /^wrote /.test(t) && t));
    const png = wrote.slice("wrote ".length).trim();
    if (path.dirname(png) !== path.resolve(liveDir)) fail(`the frame ${png} is outside ${liveDir}`);
    if (!fs.readFileSync(png).subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a])))
      fail(png + " is not a PNG");
    step(`Save frame: ${path.basename(png)}`);

    // The plots: ticks along both axes, titles with units. P(I) spans I/<I> in [0, 6].
    await until("the flow history has 3 points", async () => (await stats()).flow_history.length >= 3, 10000);
    await sleep(1200);
    const plots = await page.$$eval("canvas", (cs) => cs.map((c) => ({ ...c.dataset })));
    const [pi, vf] = plots;
    if (pi.xticks !== "0|1|2|3|4|5|6") fail("P(I)'s x ticks: " + pi.xticks);
    if (pi.yticks.split("|").length < 2 || !/^10/.test(pi.yticks)) fail("P(I)'s y ticks: " + pi.yticks);
    // At least 4 labelled ticks on a linear axis, each a round number (1, 2 or 5 times a power of ten apart).
    for (const axis of [vf.xticks, vf.yticks]) {
      const v = axis.split("|").map(Number), d = v.slice(1).map((x, k) => x - v[k]);
      if (v.length < 4 || d.some((x) => Math.abs(x - d[0]) > 1e-9 * Math.abs(d[0])) ||
          !/^[125]$/.test((d[0] / Math.pow(10, Math.floor(Math.log10(d[0]) + 1e-9))).toFixed(6).replace(/\.?0+$/, "")))
        fail(`v_f's ticks: ${vf.xticks} / ${vf.yticks}`);
    }
    for (const p of plots)
      if (!/\(.+\)/.test(p.xtitle) || !/\(.+\)/.test(p.ytitle)) fail(`an axis title without units: ${p.xtitle} / ${p.ytitle}`);
    if (!vf.xtitle.includes("√(d/g)") || !vf.ytitle.includes("√(g d)")) fail("v_f's units: " + vf.xtitle + " / " + vf.ytitle);
    step(`plots: P(I) x ${pi.xticks}, y ${pi.yticks}; v_f x ${vf.xticks}, y ${vf.yticks}`);
    await page.screenshot({ path: path.join(process.env.PAGE_SHOT_DIR || workDir, "page.png") });

    // ?set= in the address changes a control through the page, as a bookmark would.
    const other = await browser.newPage();
    await other.goto(base + "/?set=physics.gravity:1.1");
    await until("the API reports gravity 1.1", async () => param(await stats(), "physics.gravity") === 1.1);
    await other.close();
    step("?set=physics.gravity:1.1: the API follows");

    // Stop: the server goes, the page says so plainly and asks nothing more.
    let asked = 0;
    page.on("request", (r) => { if (r.url().startsWith(base)) ++asked; });
    await page.click("#quit");
    // Up to three missed polls when the quit reply is lost with the server: 30 s leaves room for a
    // loaded machine (8 s timed out once beside other test suites).
    await until("the page says the server stopped", () => page.textContent("#state").then((t) => t === "server stopped"),
                30000);
    await until("the server is gone", () => fetch(base + "/api/progress").then(() => false, () => true));
    const quitAsks = asked;
    await sleep(2500);
    if (asked !== quitAsks) fail(`the page asked ${asked - quitAsks} more times after it said the server stopped`);
    const text = await page.textContent("body");
    if (/Failed to fetch/i.test(text)) fail("the page shows 'Failed to fetch'");
    if (!(await page.textContent("#msg")).startsWith("server stopped")) fail("the message reads: " + (await page.textContent("#msg")));
    if (errors.length) fail("errors in the page: " + errors.join("; "));
    step("Stop: the server exited; the page says \"server stopped\" and polls no more");
  } finally {
    await browser.close();
  }
}

main().then(() => console.log(`test_page: every step passed in ${((Date.now() - t0) / 1000).toFixed(1)} s`),
            (e) => { console.error("test_page: FAILED: " + e.message); process.exit(1); });
