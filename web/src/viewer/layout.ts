// Where the six lanes go. DeepMimic clips travel (a run covers 16 m along x), so lanes side by
// side along the travel direction would run into each other. Each lane is turned so the clip
// travels toward the camera, and a long run is followed by the camera at the clip's average speed
// (never by a jittery root, which would make every character look jittery). The six versions
// share one root path and one clock, so they sway in step: a fixed spacing never lets
// neighbours collide, and the frame only has to cover the sway once.

export interface RootPath {
  /** Sample times, seconds, increasing. */
  t: readonly number[];
  /** Root positions (metres) at those times, in the character's own frame. */
  x: readonly number[];
  z: readonly number[];
}

export interface Layout {
  /** Rotation about y (radians) that turns the travel direction onto +z (toward the camera). */
  yaw: number;
  spacing: number;
  /** Group position of each lane, left to right. */
  lanes: { x: number; z: number }[];
  /** Area to frame at time 0, in world coordinates. */
  box: { minX: number; maxX: number; minZ: number; maxZ: number };
  /** Camera follow along z: position a + b t, or null for a fixed camera. */
  follow: { a: number; b: number } | null;
}

export const MIN_SPACING_M = 1.1;
export const BODY_WIDTH_M = 0.8;
/** Travel shorter than this stays in a fixed frame; longer runs are followed. */
export const FOLLOW_THRESHOLD_M = 5;
const FOLLOW_WINDOW_M = 2.5;
const MIN_TRAVEL_TO_TURN_M = 0.5;

export function computeLayout(path: RootPath, nLanes: number): Layout {
  const n = path.t.length;
  if (n < 2 || path.x.length !== n || path.z.length !== n) {
    throw new Error(`path needs at least 2 samples with t, x, z of equal length, got ${n}/${path.x.length}/${path.z.length}`);
  }
  if (!Number.isInteger(nLanes) || nLanes < 1) throw new Error(`nLanes must be a positive integer, got ${nLanes}`);
  const dx = path.x[n - 1] - path.x[0];
  const dz = path.z[n - 1] - path.z[0];
  const yaw = Math.hypot(dx, dz) > MIN_TRAVEL_TO_TURN_M ? Math.atan2(-dx, dz) : 0;
  const c = Math.cos(yaw);
  const s = Math.sin(yaw);
  // Rotation about +y by yaw: x' = x cos + z sin, z' = -x sin + z cos.
  const xr = path.x.map((x, i) => x * c + path.z[i] * s);
  const zr = path.x.map((x, i) => -x * s + path.z[i] * c);
  const [x0, x1] = [Math.min(...xr), Math.max(...xr)];
  const [z0, z1] = [Math.min(...zr), Math.max(...zr)];
  const spacing = MIN_SPACING_M;
  const cx = (x0 + x1) / 2;
  const cz = (z0 + z1) / 2;
  const lanes = Array.from({ length: nLanes }, (_, i) => ({ x: (i - (nLanes - 1) / 2) * spacing - cx, z: -cz }));
  const halfW = ((nLanes - 1) * spacing) / 2 + (x1 - x0) / 2 + BODY_WIDTH_M / 2;
  let follow: Layout["follow"] = null;
  let box = { minX: -halfW, maxX: halfW, minZ: z0 - cz - 0.5, maxZ: z1 - cz + 0.5 };
  if (z1 - z0 > FOLLOW_THRESHOLD_M) {
    const fit = linearFit(path.t, zr.map((z) => z - cz));
    follow = fit;
    box = { minX: -halfW, maxX: halfW, minZ: fit.a - FOLLOW_WINDOW_M, maxZ: fit.a + FOLLOW_WINDOW_M };
  }
  return { yaw, spacing, lanes, box, follow };
}

function linearFit(t: readonly number[], y: readonly number[]): { a: number; b: number } {
  const n = t.length;
  const mt = t.reduce((p, v) => p + v, 0) / n;
  const my = y.reduce((p, v) => p + v, 0) / n;
  let num = 0;
  let den = 0;
  for (let i = 0; i < n; i++) {
    num += (t[i] - mt) * (y[i] - my);
    den += (t[i] - mt) ** 2;
  }
  const b = den > 0 ? num / den : 0;
  return { a: my - b * mt, b };
}
