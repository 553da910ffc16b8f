import { describe, expect, it } from "vitest";
import { computeLayout, FOLLOW_THRESHOLD_M, MIN_SPACING_M } from "./layout";

const times = (n: number, d: number) => Array.from({ length: n }, (_, i) => (d * i) / (n - 1));

function rotate(yaw: number, x: number, z: number) {
  return { x: x * Math.cos(yaw) + z * Math.sin(yaw), z: -x * Math.sin(yaw) + z * Math.cos(yaw) };
}

describe("lane layout", () => {
  it("turns a run along +x toward the camera and follows it at its mean speed", () => {
    const t = times(33, 4.8);
    const path = { t, x: t.map((s) => (16 * s) / 4.8), z: t.map((s) => 0.3 * Math.sin(s * 8)) };
    const L = computeLayout(path, 6);
    const end = rotate(L.yaw, path.x[32], path.z[32]);
    expect(end.z).toBeCloseTo(16, 0);
    expect(Math.abs(end.x)).toBeLessThan(0.5);
    expect(L.follow).not.toBeNull();
    expect(L.follow?.b).toBeCloseTo(16 / 4.8, 1);
    // Lanes far enough apart for the sideways sway, left to right, centred.
    expect(L.spacing).toBeGreaterThanOrEqual(MIN_SPACING_M);
    const xs = L.lanes.map((l) => l.x);
    expect(xs).toEqual([...xs].sort((a, b) => a - b));
    xs.slice(1).forEach((x, i) => expect(x - xs[i]).toBeCloseTo(L.spacing, 9));
  });

  it("keeps a clip that stays in place in a fixed frame covering its whole path", () => {
    const t = times(17, 5);
    const path = { t, x: t.map((s) => 0.4 * Math.sin(s)), z: t.map((s) => 0.2 * Math.cos(s)) };
    const L = computeLayout(path, 6);
    expect(L.follow).toBeNull();
    expect(L.box.maxX - L.box.minX).toBeGreaterThan(5 * L.spacing);
  });

  it("frames the sideways sway once: the six move in step, so the spacing stays fixed", () => {
    const t = times(17, 5);
    // 3 m forward (along z) with 1.4 m of sideways drift.
    const path = { t, x: t.map((s) => (1.4 * s) / 5), z: t.map((s) => (-3 * s) / 5) };
    const L = computeLayout(path, 6);
    const pts = path.x.map((x, i) => rotate(L.yaw, x, path.z[i]).x);
    const sway = Math.max(...pts) - Math.min(...pts);
    expect(L.spacing).toBe(MIN_SPACING_M);
    expect(L.box.maxX - L.box.minX).toBeCloseTo(5 * MIN_SPACING_M + sway + 0.8, 5);
    expect(L.follow).toBeNull(); // 3.3 m of travel is below the follow threshold
    expect(FOLLOW_THRESHOLD_M).toBeGreaterThan(3.3);
  });

  it("refuses malformed input", () => {
    expect(() => computeLayout({ t: [0], x: [0], z: [0] }, 6)).toThrow(/at least 2 samples/);
    expect(() => computeLayout({ t: [0, 1], x: [0, 1], z: [0, 1] }, 0)).toThrow(/nLanes/);
  });
});
