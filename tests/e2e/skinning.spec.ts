// The viewer skins each vertex with one bone matrix (the stimuli weight every vertex to one joint)
// instead of three.js's four: the characters must look exactly as three's own skinning draws them.
// A paused frame is drawn both ways and the canvas pixels compared (a shader that scales the
// skinned position by 1.3 made them differ when tried by hand; the control here: no characters).
import { expect, test, type Page } from "@playwright/test";
import { pausedOnFirstSet } from "./helpers";

async function canvasWith(page: Page, mode: "normal" | "blended"): Promise<Buffer> {
  await page.evaluate((m) => {
    window.__jitterlab?.setCharacterProfile(m);
    window.__jitterlab?.timeDraw(false);
  }, mode);
  await page.waitForTimeout(1000); // a composited frame of the new drawing
  return page.locator("canvas").screenshot();
}

test("one-bone skinning draws the same pixels as three's four-influence skinning", async ({ page }) => {
  await pausedOnFirstSet(page, "skinning");
  const rigid = await canvasWith(page, "normal");
  const stock = await canvasWith(page, "blended");
  const again = await canvasWith(page, "normal");
  expect(Buffer.compare(rigid, again), "a paused frame is drawn the same twice").toBe(0);
  expect(Buffer.compare(rigid, stock), "one-bone and four-influence skinning differ").toBe(0);
  // The comparison can fail: the characters hidden give another picture.
  await page.evaluate(() => window.__jitterlab?.setCharactersVisible(false));
  const empty = await canvasWith(page, "normal");
  expect(Buffer.compare(rigid, empty)).not.toBe(0);
});
