// The focus ring must reach 3:1 against what it is drawn on (WCAG 2.2, 1.4.11 non-text contrast;
// relative luminance and contrast ratio as WCAG defines them).
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { describe, expect, it } from "vitest";

const css = readFileSync(join(import.meta.dirname, "styles.css"), "utf8");

function channel(c: number): number {
  const s = c / 255;
  return s <= 0.04045 ? s / 12.92 : ((s + 0.055) / 1.055) ** 2.4;
}

function luminance(hex: string): number {
  const [r, g, b] = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
  return 0.2126 * channel(r) + 0.7152 * channel(g) + 0.0722 * channel(b);
}

function contrast(a: string, b: string): number {
  const [hi, lo] = [luminance(a), luminance(b)].sort((x, y) => y - x);
  return (hi + 0.05) / (lo + 0.05);
}

function value(re: RegExp): string {
  const m = css.match(re);
  if (!m) throw new Error(`styles.css has no match for ${re}`);
  return m[1];
}

describe("focus ring", () => {
  it("follows WCAG's formula", () => {
    expect(contrast("#000000", "#ffffff")).toBeCloseTo(21, 5);
    expect(contrast("#f0a500", "#f4f5f7")).toBeCloseTo(1.9, 1); // the old ring, measured at 1.9:1
  });
  it("reaches 3:1 on the page, on white controls and on the canvas", () => {
    const focus = value(/--focus:\s*(#[0-9a-f]{6})/i);
    const page = value(/:root\s*{[^}]*background:\s*(#[0-9a-f]{6})/i);
    const canvas = value(/\.viewer-canvas\s*{[^}]*background:\s*(#[0-9a-f]{6})/i);
    for (const bg of [page, "#ffffff", canvas]) expect(contrast(focus, bg), `${focus} on ${bg}`).toBeGreaterThanOrEqual(3);
    expect(value(/:focus-visible\s*{\s*outline:\s*(\d+)px/)).toBe("3");
  });
});
