// The characters are lit per vertex (web/src/viewer/gouraud.ts) with three's Lambert terms, instead of
// per pixel by three's MeshLambertMaterial. Only the interpolation may differ: a paused frame is drawn
// both ways and the characters' pixels compared. The control: the same characters unlit differ far
// more, so the comparison can fail (a shader that dropped the sun's term failed it when tried by hand).
import { expect, test, type Page } from "@playwright/test";
import { pausedOnFirstSet } from "./helpers";

type Mode = "normal" | "perpixel" | "unlit";

/** RGBA bytes of the canvas drawn in `mode` (read in the task that drew it, before it is composited). They
 * travel as base64: a 1280 x 720 frame as an array of numbers took seconds to serialise on software GL's CPU. */
async function pixels(page: Page, mode: Mode, visible = true): Promise<Uint8Array> {
  const encoded = await page.evaluate(
    ([m, v]) => {
      const j = window.__jitterlab;
      const canvas = document.querySelector("canvas");
      if (!j || !canvas) throw new Error("no viewer");
      j.setCharactersVisible(v);
      j.setCharacterProfile(m);
      j.timeDraw(false);
      const copy = document.createElement("canvas");
      copy.width = canvas.width;
      copy.height = canvas.height;
      const g = copy.getContext("2d");
      if (!g) throw new Error("no 2D canvas");
      g.drawImage(canvas, 0, 0);
      const bytes = g.getImageData(0, 0, copy.width, copy.height).data;
      let binary = "";
      for (let i = 0; i < bytes.length; i += 0x8000) {
        binary += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
      }
      return btoa(binary);
    },
    [mode, visible] as const,
  );
  return new Uint8Array(Buffer.from(encoded, "base64"));
}

/** Over the pixels where `mask` differs from `bare`: mean absolute channel difference of a and b, and the share above 24 levels. */
function compare(a: Uint8Array, b: Uint8Array, mask: Uint8Array, bare: Uint8Array): { pixels: number; mean: number; over: number } {
  let n = 0;
  let sum = 0;
  let over = 0;
  for (let i = 0; i < a.length; i += 4) {
    if (mask[i] === bare[i] && mask[i + 1] === bare[i + 1] && mask[i + 2] === bare[i + 2]) continue;
    n++;
    let worst = 0;
    for (let c = 0; c < 3; c++) {
      const d = Math.abs(a[i + c] - b[i + c]);
      sum += d / 3;
      worst = Math.max(worst, d);
    }
    if (worst > 24) over++;
  }
  return { pixels: n, mean: sum / Math.max(n, 1), over: over / Math.max(n, 1) };
}

test("per-vertex lighting draws the characters as three's per-pixel Lambert does, within interpolation", async ({ page }) => {
  await pausedOnFirstSet(page, "shading");
  const bare = await pixels(page, "normal", false);
  const vertex = await pixels(page, "normal");
  const pixel = await pixels(page, "perpixel");
  const unlit = await pixels(page, "unlit");
  await pixels(page, "normal");

  const lit = compare(vertex, pixel, pixel, bare);
  const control = compare(unlit, pixel, pixel, bare);
  console.log(`characters: ${lit.pixels} pixels; per vertex vs per pixel: mean ${lit.mean.toFixed(2)} levels, ` +
    `${(lit.over * 100).toFixed(2)} % over 24; unlit vs per pixel: mean ${control.mean.toFixed(2)}, ${(control.over * 100).toFixed(1)} % over 24`);
  expect(lit.pixels, "the characters cover the canvas").toBeGreaterThan(20_000);
  expect(lit.mean, "mean difference per channel, levels of 255").toBeLessThan(2);
  expect(lit.over, "share of character pixels more than 24 levels off").toBeLessThan(0.005);
  expect(control.mean, "the control differs").toBeGreaterThan(10 * lit.mean);
});
