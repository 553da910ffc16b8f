#!/usr/bin/env node
// Viewer benchmark: one headless Chromium run against the real server with the demo bundle.
// Prints the frame rate of a set page with six characters playing, of the same page with the
// same ground, lights and shadows but the characters hidden, their ratio (the figure that counts
// under software GL, where absolute frame rates mean little: compare ratios measured in one run), the
// time from navigation to the first frame with all six characters posed at one shared time (a reload
// that resumes at a set; and the first set after "Begin"), the share of the canvas height a character
// fills, and the bytes of the set's .glb files.
//
//   node bench/viewer_fps.mjs [--seconds 6] [--rounds 2] [--width 1280] [--height 720]
//   (JITTERLAB_E2E_BUNDLE=DIR picks another bundle than build/demo)
import { chromium } from "playwright-core";
import { parseArgs } from "node:util";
import { CHROMIUM, CHROMIUM_ARGS, startServer } from "../tests/e2e/harness.mjs";

const { values: opt } = parseArgs({
  options: {
    seconds: { type: "string", default: "6" },
    rounds: { type: "string", default: "2" },
    width: { type: "string", default: "1280" },
    height: { type: "string", default: "720" },
  },
});
const seconds = Number(opt.seconds);
const rounds = Number(opt.rounds);
const viewport = { width: Number(opt.width), height: Number(opt.height) };
for (const [name, v] of Object.entries({ seconds, rounds, width: viewport.width, height: viewport.height })) {
  if (!Number.isFinite(v) || v <= 0) {
    console.error(`viewer_fps: --${name} must be a positive number`);
    process.exit(2);
  }
}

async function fps(page, visible) {
  await page.evaluate((v) => window.__jitterlab.setCharactersVisible(v), visible);
  await page.waitForTimeout(500); // let a frame with the new scene settle
  const f0 = await page.evaluate(() => [window.__jitterlab.frames(), performance.now()]);
  await page.waitForTimeout(seconds * 1000);
  const f1 = await page.evaluate(() => [window.__jitterlab.frames(), performance.now()]);
  return ((f1[0] - f0[0]) * 1000) / (f1[1] - f0[1]);
}

const server = await startServer();
const browser = await chromium.launch({ executablePath: CHROMIUM, args: CHROMIUM_ARGS });
try {
  const page = await browser.newPage({ viewport });
  await page.goto(`${server.baseURL}/s/${server.surveyId}?PROLIFIC_PID=bench`);
  await page.getByRole("checkbox").check();
  await page.getByRole("button", { name: "Start" }).click();
  const tBegin = await page.evaluate(() => performance.now());
  await page.getByRole("button", { name: "Begin the study" }).click();
  await page.waitForFunction(() => window.__jitterlab?.firstSyncedFrameAt() != null, null, { timeout: 120_000 });
  const beginToPlaying = (await page.evaluate(() => window.__jitterlab.firstSyncedFrameAt())) - tBegin;

  // Load to first synchronised frame: a fresh page load that resumes at the first set
  // (app, stimuli over HTTP, parse, six clones, first frame with all six posed).
  await page.reload();
  await page.waitForFunction(() => window.__jitterlab?.firstSyncedFrameAt() != null, null, { timeout: 120_000 });
  const firstSync = await page.evaluate(() => ({
    // performance.now() counts from the navigation's start.
    ms: window.__jitterlab.firstSyncedFrameAt(),
    times: window.__jitterlab.times(),
    renderer: window.__jitterlab.renderer(),
    share: window.__jitterlab.framing()?.share ?? null,
    rows: window.__jitterlab.framing()?.rows ?? null,
    urls: window.__jitterlab.lanes().flatMap((l) => l.sources),
  }));
  // What the set's files weigh on the wire (the server's Content-Length, compressed if it compresses).
  firstSync.glbFiles = firstSync.urls.length;
  firstSync.glbBytes = 0;
  for (const u of firstSync.urls) {
    const r = await page.request.get(new URL(u, server.baseURL).href);
    firstSync.glbBytes += Number(r.headers()["content-length"] ?? (await r.body()).length);
  }
  if (new Set(firstSync.times).size !== 1) throw new Error(`characters out of sync: ${firstSync.times}`);

  const withChars = [];
  const without = [];
  const noShadows = [];
  for (let r = 0; r < rounds; r++) {
    // Interleaved, so load from other processes affects all conditions alike.
    withChars.push(await fps(page, true));
    without.push(await fps(page, false));
    // Where the characters' time goes: the same with their shadow pass left out.
    await page.evaluate(() => window.__jitterlab.setCharacterShadows(false));
    noShadows.push(await fps(page, true));
    await page.evaluate(() => window.__jitterlab.setCharacterShadows(true));
  }
  const mean = (a) => a.reduce((s, v) => s + v, 0) / a.length;
  const a = mean(withChars);
  const b = mean(without);
  console.log(`viewer benchmark: ${viewport.width} x ${viewport.height}, ${rounds} x ${seconds} s per condition`);
  console.log(`renderer: ${firstSync.renderer}`);
  console.log(`fps, six characters playing:            ${a.toFixed(1)}  (rounds: ${withChars.map((v) => v.toFixed(1)).join(", ")})`);
  console.log(`fps, same page without characters:      ${b.toFixed(1)}  (rounds: ${without.map((v) => v.toFixed(1)).join(", ")})`);
  console.log(`ratio (with / without characters):      ${(a / b).toFixed(2)}  (target >= 0.80)`);
  const c = mean(noShadows);
  console.log(`fps, characters casting no shadow:      ${c.toFixed(1)}  (ratio to bare ${(c / b).toFixed(2)}: the rest of the characters' cost is skinning + shading)`);
  console.log(`navigation -> all playing (reload):     ${Math.round(firstSync.ms)} ms  (target <= 2000)`);
  console.log(`"Begin" click -> all playing (set 1):    ${Math.round(beginToPlaying)} ms`);
  console.log(`character height / canvas height:       ${(firstSync.share * 100).toFixed(1)} %  (${firstSync.rows} rows; target >= 40 %)`);
  console.log(`bytes per set (.glb, as downloaded):     ${firstSync.glbBytes} in ${firstSync.glbFiles} files`);
  console.log(JSON.stringify({
    viewport, fps_with: a, fps_without: b, ratio: a / b, fps_no_character_shadows: c, navigation_to_playing_ms: firstSync.ms,
    begin_to_playing_ms: beginToPlaying, height_share: firstSync.share, rows: firstSync.rows,
    bytes_per_set: firstSync.glbBytes, renderer: firstSync.renderer,
  }));
} finally {
  await browser.close();
  await server.stop();
}
