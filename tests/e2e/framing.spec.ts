// Framing in the real browser: 2, 6 and 8 characters at three common screen sizes. Over the whole
// loop, every character's skinned mesh (projected vertex by vertex) stays inside the canvas (its
// row's band), never overlaps another, and fills at least 40 % of the canvas height: from its
// lowest point (feet on the floor) to its highest (the head, arms up) over the loop. The tallest
// single frame is logged too; a runner in flight or a crouch is shorter than that.
import { expect, test, type Page } from "@playwright/test";
import { BASE, DATABASE_URL, SURVEY } from "./helpers";
import { buildAndPublish } from "./harness.mjs";

const SIZES = [
  { width: 1280, height: 720 },
  { width: 1366, height: 768 },
  { width: 1920, height: 1080 },
];
const MIN_SHARE = 0.4;
const SAMPLES = 72;

interface Rect {
  label: string;
  row: number;
  x0: number;
  y0: number;
  x1: number;
  y1: number;
}

// The demo's six, two and eight on the widest DeepMimic motion, and four on a BVH clip with its
// own 21-joint skeleton (built from tests/stimuli/bvh.yaml), all played in this browser.
const CASES = [
  { name: "2 characters", n: 2, config: "tests/e2e/configs/framing-2.yaml" },
  { name: "6 characters", n: 6, config: null },
  { name: "8 characters", n: 8, config: "tests/e2e/configs/framing-8.yaml" },
  { name: "4 characters on a BVH clip", n: 4, config: "tests/stimuli/bvh.yaml" },
];

function surveyFor(config: string | null): string {
  if (!config) return SURVEY();
  const db = DATABASE_URL();
  return buildAndPublish(config, db);
}

async function openFirstSet(page: Page, survey: string, n: number): Promise<string> {
  await page.goto(`${BASE()}/s/${survey}?PROLIFIC_PID=framing-${n}-${Date.now()}`);
  await page.getByRole("checkbox").check();
  await page.getByRole("button", { name: "Start" }).click();
  await page.getByRole("button", { name: "Begin the study" }).click();
  await page.waitForFunction((k) => (window.__jitterlab?.lanes().length ?? 0) === k, n, { timeout: 90_000 });
  const setId = await page.locator(".set-page").getAttribute("data-set-id");
  if (!setId) throw new Error("the set page has no data-set-id");
  await page.getByRole("button", { name: "Pause" }).click();
  return setId;
}

for (const { name, n, config } of CASES) {
  test(`${name}: big, whole and apart over the whole loop`, async ({ page }) => {
    const survey = surveyFor(config);
    const info = (await (await page.request.get(`${BASE()}/api/v1/surveys/${survey}`)).json()) as {
      bounds?: Record<string, unknown>;
    };
    const setId = await openFirstSet(page, survey, n);
    // The framing comes from the build's bounds over all frames, not from a guess in the browser.
    expect(info.bounds?.[setId], `survey info carries the bounds of ${setId}`).toBeDefined();
    for (const size of SIZES) {
      await page.setViewportSize(size);
      // The stage re-lays out on resize (ResizeObserver); wait until the canvas has the new size.
      await page.waitForFunction(
        (w) => (document.querySelector("canvas")?.clientWidth ?? 0) > w * 0.6,
        size.width,
      );
      await page.waitForTimeout(300);
      const canvas = await page.evaluate(() => {
        const c = document.querySelector("canvas");
        return { w: c?.clientWidth ?? 0, h: c?.clientHeight ?? 0 };
      });
      const { rows, planned, samples } = await page.evaluate(
        (k) => {
          const hooks = window.__jitterlab;
          const d = hooks?.duration() ?? 0;
          const out: Rect[][] = [];
          for (let i = 0; i < k; i++) out.push(hooks?.screenRects((d * i) / k) ?? []);
          return { rows: hooks?.framing()?.rows ?? 0, planned: hooks?.framing()?.share ?? 0, samples: out };
        },
        SAMPLES,
      );
      const where = `${name} at ${size.width} x ${size.height} (canvas ${canvas.w} x ${canvas.h}, ${rows} rows, planned ${(planned * 100).toFixed(1)} %)`;
      const band = canvas.h / rows;
      const tallest = new Map<string, number>();
      const reach = new Map<string, [number, number]>();
      // Every breach is collected and the list checked once: one expect() per check and sample (some
      // 13,000 at eight characters) cost Playwright a stack capture each, most of a minute.
      const breaches: string[] = [];
      samples.forEach((rects, i) => {
        if (rects.length !== n) breaches.push(`sample ${i}: ${rects.length} characters, not ${n}`);
        for (const r of rects) {
          const at = `${r.label} at sample ${i}`;
          if (r.x0 < 0) breaches.push(`${at}: left edge ${r.x0} < 0`);
          if (r.x1 > canvas.w) breaches.push(`${at}: right edge ${r.x1} > ${canvas.w}`);
          if (r.y0 < r.row * band) breaches.push(`${at}: top ${r.y0} above its row (${r.row * band})`);
          if (r.y1 > (r.row + 1) * band) breaches.push(`${at}: bottom ${r.y1} below its row (${(r.row + 1) * band})`);
          tallest.set(r.label, Math.max(tallest.get(r.label) ?? 0, (r.y1 - r.y0) / canvas.h));
          const [lo, hi] = reach.get(r.label) ?? [Infinity, -Infinity];
          reach.set(r.label, [Math.min(lo, r.y0), Math.max(hi, r.y1)]);
        }
        for (const a of rects) {
          for (const b of rects) {
            if (a.label >= b.label) continue;
            const apart = a.x1 <= b.x0 || b.x1 <= a.x0 || a.y1 <= b.y0 || b.y1 <= a.y0;
            if (!apart) breaches.push(`${a.label} and ${b.label} overlap at sample ${i}`);
          }
        }
      });
      expect(breaches, where).toEqual([]);
      for (const [label, [lo, hi]] of reach) {
        const share = (hi - lo) / canvas.h;
        const single = tallest.get(label) ?? 0;
        console.log(`${where}: ${label} fills ${(share * 100).toFixed(1)} % of the canvas height (tallest frame ${(single * 100).toFixed(1)} %)`);
        expect(share, `${where}: ${label}`).toBeGreaterThanOrEqual(MIN_SHARE);
      }
    }
  });
}
