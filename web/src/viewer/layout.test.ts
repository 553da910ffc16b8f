import { PerspectiveCamera, Vector3 } from "three";
import { describe, expect, it } from "vitest";
import { computeLayout, GAP_M, linearFit, sampleAt, smoothPath, type Layout, type SetBounds } from "./layout";

const times = (n: number, d: number) => Array.from({ length: n }, (_, i) => (d * i) / (n - 1));
// 1280 x 720 with the ranking panel beside the canvas (952 x 565 px).
const ASPECT = 952 / 565;
const FOV = 5;
// The demo's spinkick set as the builder measured it: the body about its root over every frame.
const SPIN: SetBounds = {
  min: [-0.66, -0.06, -0.61],
  max: [2.39, 1.97, 1.19],
  about_root: { min: [-0.94, -0.06, -0.72], max: [0.91, 1.97, 0.94] },
};

function rotate(yaw: number, x: number, z: number) {
  return { x: x * Math.cos(yaw) + z * Math.sin(yaw), z: -x * Math.sin(yaw) + z * Math.cos(yaw) };
}

/** The layout's camera, rebuilt from what it returns, with one row's share of the canvas. */
function cameraOf(L: Layout, aspect: number): PerspectiveCamera {
  const cam = new PerspectiveCamera(FOV, aspect * L.rows, 0.1, 200);
  cam.position.fromArray(L.camera.position);
  cam.lookAt(new Vector3().fromArray(L.camera.target));
  cam.updateMatrixWorld(true);
  return cam;
}

const run = () => {
  const t = times(97, 4.8);
  return { t, x: t.map((s) => (16 * s) / 4.8), z: t.map((s) => 0.3 * Math.sin(s * 8)) };
};

describe("lane layout", () => {
  it("turns a run along +x toward the camera and follows it at its mean speed", () => {
    const path = run();
    const L = computeLayout(path, 6, { aspect: ASPECT, fov: FOV, bounds: SPIN });
    const end = rotate(L.yaw, path.x[96], path.z[96]);
    expect(end.z).toBeCloseTo(16, 0);
    expect(Math.abs(end.x)).toBeLessThan(0.5);
    // The camera moves with the run, 16 m toward its start position, and keeps no sideways sway.
    expect(L.follow.z[96]).toBeCloseTo(16, 1);
    expect(Math.max(...L.follow.x.map(Math.abs))).toBeLessThan(0.2);
  });

  it("spaces lanes at least one body width (about its root, from the bounds) apart, left to right", () => {
    for (const n of [2, 5, 8]) {
      const L = computeLayout(run(), n, { aspect: ASPECT, fov: FOV, bounds: SPIN });
      const width = 0.94 + 0.91; // the body box is turned by the yaw: a quarter turn keeps x as z
      expect(L.spacing).toBeGreaterThanOrEqual(Math.min(width, 0.72 + 0.94) + GAP_M - 1e-9);
      for (let r = 0; r < L.rows; r++) {
        const xs = L.lanes.filter((l) => l.row === r).map((l) => l.x);
        xs.slice(1).forEach((x, i) => expect(x - xs[i]).toBeCloseTo(L.spacing, 9));
      }
    }
  });

  it("frames every character, over the whole loop, inside the canvas", () => {
    const path = run();
    for (const n of [2, 6, 8]) {
      const L = computeLayout(path, n, { aspect: ASPECT, fov: FOV, bounds: SPIN });
      const cam = cameraOf(L, ASPECT);
      const about = SPIN.about_root ?? SPIN;
      for (let i = 0; i < path.t.length; i += 8) {
        const t = path.t[i];
        for (const lane of L.lanes) {
          // World root = lane offset + the turned path; the camera has moved by the follow offset.
          const p = rotate(L.yaw, path.x[i], path.z[i]);
          const f = { x: sampleAt(L.follow.t, L.follow.x, t), z: sampleAt(L.follow.t, L.follow.z, t) };
          const root = new Vector3(lane.x + p.x - f.x, 0, lane.z + p.z - f.z);
          for (const y of [about.min[1], about.max[1]]) {
            const q = root.clone().setY(y).project(cam);
            expect(Math.abs(q.x)).toBeLessThan(1);
            expect(Math.abs(q.y)).toBeLessThan(1);
          }
        }
      }
    }
  });

  it("uses two rows when that makes each character bigger", () => {
    const one = computeLayout(run(), 2, { aspect: ASPECT, fov: FOV, bounds: SPIN });
    const eight = computeLayout(run(), 8, { aspect: ASPECT, fov: FOV, bounds: SPIN });
    expect(one.rows).toBe(1);
    expect(eight.rows).toBe(2);
    expect(eight.lanes.filter((l) => l.row === 0)).toHaveLength(4);
    // Six characters at 1280 x 720 reach the 40 % of the canvas height that the study asks for.
    const six = computeLayout(run(), 6, { aspect: ASPECT, fov: FOV, bounds: SPIN });
    expect(six.share).toBeGreaterThanOrEqual(0.4);
    expect(one.share).toBeGreaterThan(six.share);
  });

  it("follows a straight run exactly and averages fast sway away", () => {
    const t = times(97, 4.8);
    const line = t.map((s) => 1 + 3 * s);
    smoothPath(t, line).forEach((v, i) => expect(v).toBeCloseTo(line[i], 9));
    // A 0.25 s sway of 0.3 m (six periods in the 1.5 s window) does not reach the camera path away
    // from the ends, where the path is continued by reflection.
    const swaying = t.map((s, i) => line[i] + 0.3 * Math.sin((2 * Math.PI * s) / 0.25));
    const smooth = smoothPath(t, swaying);
    for (let i = 16; i <= 80; i++) expect(Math.abs(smooth[i] - line[i])).toBeLessThan(0.01);
    expect(sampleAt([0, 1, 2], [0, 10, 30], 1.5)).toBe(20);
    expect(sampleAt([0, 1, 2], [0, 10, 30], 5)).toBe(30);
    expect(linearFit([0, 1, 2], [1, 3, 5])).toEqual({ a: 1, b: 2 });
  });

  it("refuses malformed input", () => {
    const opts = { aspect: ASPECT, fov: FOV };
    expect(() => computeLayout({ t: [0], x: [0], z: [0] }, 6, opts)).toThrow(/at least 2 samples/);
    expect(() => computeLayout({ t: [0, 1], x: [0, 1], z: [0, 1] }, 0, opts)).toThrow(/nLanes/);
    expect(() => computeLayout({ t: [0, 1], x: [0, 1], z: [0, 1] }, 2, { aspect: 0, fov: FOV })).toThrow(/aspect/);
  });
});
