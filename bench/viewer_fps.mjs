#!/usr/bin/env node
// Viewer benchmark: one headless Chromium run against the real server with the demo bundle.
// Prints the frame rate of a set page with six characters playing and of the same page with the
// same ground, lights and shadows but the characters hidden, measured interleaved (A B B A ...,
// --rounds pairs of --seconds each) so that load from other processes falls on both alike; the
// ratio of each pair, their median and spread (the figure that counts under software GL, where
// absolute frame rates mean little); draw calls, triangles and main-thread ms per frame; the same
// two conditions and a profile of where the characters' time goes (shadow pass, animation,
// lighting, per-pixel lighting, skinning, labels) timed frame by frame (--frames rounds, every condition drawn and
// waited for in turn); the time from
// navigation to the first frame with all six characters posed at one shared time (a reload that
// resumes at a set; and the first set after "Begin"); the share of the canvas height a character
// fills; and the bytes of the set's .glb files.
//
//   node bench/viewer_fps.mjs [--seconds 4] [--rounds 6] [--frames 24] [--width 1280] [--height 720] [--no-profile]
//   (JITTERLAB_E2E_BUNDLE=DIR picks another bundle than build/demo)
import { chromium } from "playwright-core";
import { parseArgs } from "node:util";
import { CHROMIUM, CHROMIUM_ARGS, startServer } from "../tests/e2e/harness.mjs";

const { values: opt } = parseArgs({
  options: {
    seconds: { type: "string", default: "4" },
    rounds: { type: "string", default: "6" },
    "no-profile": { type: "boolean", default: false },
    frames: { type: "string", default: "24" },
    width: { type: "string", default: "1280" },
    height: { type: "string", default: "720" },
  },
});
const seconds = Number(opt.seconds);
const drawRounds = Number(opt.frames);
const rounds = Number(opt.rounds);
const viewport = { width: Number(opt.width), height: Number(opt.height) };
for (const [name, v] of Object.entries({ seconds, rounds, frames: drawRounds, width: viewport.width, height: viewport.height })) {
  if (!Number.isFinite(v) || v <= 0) {
    console.error(`viewer_fps: --${name} must be a positive number`);
    process.exit(2);
  }
}

/** One measurement of `seconds` in the condition `setup` puts the page in: fps and per-frame figures. */
async function measure(page, setup) {
  await page.evaluate(setup);
  await page.waitForTimeout(500); // let a frame with the new scene settle
  await page.evaluate(() => window.__jitterlab.takeFrameStats());
  await page.waitForTimeout(seconds * 1000);
  const st = await page.evaluate(() => window.__jitterlab.takeFrameStats());
  const n = Math.max(st.frames, 1);
  // Frames over the time between the first and the last of them: no error from where the window cuts a frame.
  const fps = st.frames > 1 ? ((st.frames - 1) * 1000) / (st.lastAt - st.firstAt) : 0;
  return { fps, frames: st.frames, calls: st.calls / n, triangles: st.triangles / n, tickMs: st.tickMs / n };
}

const CONDITIONS = {
  with: () => window.__jitterlab.setCharactersVisible(true),
  bare: () => window.__jitterlab.setCharactersVisible(false),
};

const median = (a) => {
  const s = [...a].sort((x, y) => x - y);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};
/** Quartiles by linear interpolation (as numpy's default). */
const quantile = (a, q) => {
  const s = [...a].sort((x, y) => x - y);
  const i = (s.length - 1) * q;
  const lo = Math.floor(i);
  return s[lo] + (s[Math.min(lo + 1, s.length - 1)] - s[lo]) * (i - lo);
};
const spread = (a) => `median ${median(a).toFixed(2)}, IQR ${quantile(a, 0.25).toFixed(2)}-${quantile(a, 0.75).toFixed(2)}, range ${Math.min(...a).toFixed(2)}-${Math.max(...a).toFixed(2)}`;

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

  // A B A B ...: each pair is measured back to back, and the pair's ratio is the unit of the figure;
  // the order inside a pair alternates so neither condition always comes first.
  const pairs = [];
  for (let r = 0; r < rounds; r++) {
    const first = r % 2 ? "bare" : "with";
    const a = await measure(page, CONDITIONS[first]);
    const b = await measure(page, CONDITIONS[first === "with" ? "bare" : "with"]);
    const [withChars, bare] = first === "with" ? [a, b] : [b, a];
    pairs.push({ with: withChars, bare, ratio: withChars.fps / bare.fps });
  }
  // Frame by frame: the conditions take turns every frame (order rotating), each frame drawn and waited for
  // (a one-pixel read), so load from other processes cannot fall on one condition more than another. Render
  // time only: the compositor's share of a frame is the same in every condition, so this ratio is the stricter.
  const draws = await page.evaluate(async ([n, profile]) => {
    const j = window.__jitterlab;
    const as = (visible, shadows, mode) => { j.setCharactersVisible(visible); j.setCharacterShadows(shadows); j.setCharacterProfile(mode); };
    const set = {
      with: () => (as(true, true, "normal"), true),
      bare: () => (as(false, true, "normal"), true),
      noShadow: () => (as(true, false, "normal"), true),
      still: () => (as(true, true, "normal"), false),
      unlit: () => (as(true, true, "unlit"), true),
      unskinned: () => (as(true, true, "unskinned"), true),
      blended: () => (as(true, true, "blended"), true),
      noLabels: () => (as(true, true, "nolabels"), true),
      perPixel: () => (as(true, true, "perpixel"), true),
    };
    const names = profile ? Object.keys(set) : ["with", "bare"];
    const out = Object.fromEntries(names.map((k) => [k, []]));
    for (const k of names) j.timeDraw(set[k]()); // warm-up: every condition drawn once
    for (let i = 0; i < n; i++) {
      for (let k = 0; k < names.length; k++) {
        const name = names[(i + k) % names.length];
        out[name].push(j.timeDraw(set[name]()));
      }
      await new Promise((r) => setTimeout(r, 0)); // let the page's own frame loop run in between
    }
    set.with();
    return out;
  }, [drawRounds, !opt["no-profile"]]);
  const drawRatio = (name) => draws.bare.map((b, i) => b / draws[name][i]); // per round: frame-time ratio
  const ratios = pairs.map((p) => p.ratio);
  const fpsWith = pairs.map((p) => p.with.fps);
  const fpsBare = pairs.map((p) => p.bare.fps);
  const per = (key, cond) => median(pairs.map((p) => p[cond][key]));
  console.log(`viewer benchmark: ${viewport.width} x ${viewport.height}, ${rounds} interleaved pairs x ${seconds} s per condition`);
  console.log(`renderer: ${firstSync.renderer}`);
  console.log(`fps, six characters playing:            ${median(fpsWith).toFixed(1)}  (pairs: ${fpsWith.map((v) => v.toFixed(1)).join(", ")})`);
  console.log(`fps, same page without characters:      ${median(fpsBare).toFixed(1)}  (pairs: ${fpsBare.map((v) => v.toFixed(1)).join(", ")})`);
  console.log(`ratio (with / without), per pair:       ${spread(ratios)}  (target >= 0.80)`);
  console.log(`  pairs: ${ratios.map((v) => v.toFixed(2)).join(", ")}`);
  console.log(`per frame, with / without characters:   ${per("calls", "with").toFixed(0)} / ${per("calls", "bare").toFixed(0)} draw calls, ` +
    `${(per("triangles", "with") / 1000).toFixed(1)}k / ${(per("triangles", "bare") / 1000).toFixed(1)}k triangles, ` +
    `${per("tickMs", "with").toFixed(1)} / ${per("tickMs", "bare").toFixed(1)} ms main thread (frame loop: pose + draw submission)`);
  const ms = (name) => median(draws[name]).toFixed(0);
  console.log(`frame by frame (${drawRounds} rounds, render time, ms median): ` +
    Object.keys(draws).map((k) => `${k} ${ms(k)}`).join(", "));
  console.log(`  bare / with (the fps ratio of render time alone): ${spread(drawRatio("with"))}`);
  // Paired within a round (the conditions of one round are drawn back to back): the median of the differences.
  const cost = (name) => `${median(draws.with.map((w, i) => w - draws[name][i])).toFixed(0)} ms`;
  if (!opt["no-profile"]) console.log(`  all six characters: ${cost("bare")}; of that, their shadow pass ${cost("noShadow")}, animation (mixer, bones) ` +
    `${cost("still")}, lighting ${cost("unlit")}, skinning ${cost("unskinned")} (three's four-influence skinning would add ` +
    `${median(draws.blended.map((b, i) => b - draws.with[i])).toFixed(0)} ms), labels ${cost("noLabels")} ` +
    `(the rest: drawing the triangles); lighting them per pixel (three's Lambert) instead of per vertex would add ` +
    `${median(draws.perPixel.map((b, i) => b - draws.with[i])).toFixed(0)} ms`);
  console.log(`navigation -> all playing (reload):     ${Math.round(firstSync.ms)} ms  (target <= 2000)`);
  console.log(`"Begin" click -> all playing (set 1):    ${Math.round(beginToPlaying)} ms`);
  console.log(`character height / canvas height:       ${(firstSync.share * 100).toFixed(1)} %  (${firstSync.rows} rows; target >= 40 %)`);
  console.log(`bytes per set (.glb, as downloaded):     ${firstSync.glbBytes} in ${firstSync.glbFiles} files`);
  console.log(JSON.stringify({
    viewport, seconds, rounds, fps_with: median(fpsWith), fps_without: median(fpsBare), ratio: median(ratios),
    ratio_iqr: [quantile(ratios, 0.25), quantile(ratios, 0.75)], ratio_range: [Math.min(...ratios), Math.max(...ratios)],
    pairs, draw_ms: draws, draw_ratio: median(drawRatio("with")), navigation_to_playing_ms: firstSync.ms, begin_to_playing_ms: beginToPlaying, height_share: firstSync.share,
    rows: firstSync.rows, bytes_per_set: firstSync.glbBytes, renderer: firstSync.renderer,
  }));
} finally {
  await browser.close();
  await server.stop();
}
