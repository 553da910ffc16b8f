// Where the lanes go and where the camera looks. Each lane is turned so the clip travels toward
// the camera, and the camera follows the clip's mean velocity (a straight-line fit of the root
// path, never the jittery root itself). The set's characters share one root path and one clock,
// so they move in step: lanes spaced by the body's width about its root never collide. The
// body's box about the root comes from the bundle (computed at build time over every frame of
// every stimulus of the set); what the root does about the camera's straight line is measured
// here from the clip. The camera distance is the smallest at which every character's box, over
// the whole loop, projects inside the frame and apart from its neighbours. Many characters go on
// two rows (two viewports of one canvas) when that makes each of them bigger.
import { PerspectiveCamera, Vector3 } from "three";

export interface RootPath {
  /** Sample times, seconds, increasing. */
  t: readonly number[];
  /** Root positions (metres) at those times, in the character's own frame. */
  x: readonly number[];
  z: readonly number[];
}

/** A box in metres: the manifest's per-set `bounds` (`about_root` is the body about its root path). */
export interface Box3Like {
  min: readonly number[];
  max: readonly number[];
}
export interface SetBounds extends Box3Like {
  about_root?: Box3Like;
}

export interface LayoutOptions {
  /** Width / height of the canvas. */
  aspect: number;
  /** Vertical field of view, degrees. */
  fov: number;
  bounds?: SetBounds | null;
}

export interface Layout {
  /** Rotation about y (radians) that turns the travel direction onto +z (toward the camera). */
  yaw: number;
  spacing: number;
  rows: 1 | 2;
  /** Group position and row of each lane, left to right, row by row. */
  lanes: { x: number; z: number; row: number }[];
  /** Camera follow: world offset (x, 0, z) of the camera at the sample times t (0 at t = 0). */
  follow: { t: number[]; x: number[]; z: number[] };
  camera: { position: [number, number, number]; target: [number, number, number] };
  /** Area the characters use (for the shadow camera), world coordinates at t = 0. */
  box: { minX: number; maxX: number; minZ: number; maxZ: number };
  /** Projected standing height of a character over the canvas height. */
  share: number;
}

/** Space between neighbouring bodies, metres. */
export const GAP_M = 0.04;
/** The camera looks down this much (degrees): enough floor to judge foot contact. */
export const ELEVATION_DEG = 4;
/** Free border around the characters, in normalised device units. */
const MARGIN = 0.01;
const MIN_TRAVEL_TO_TURN_M = 0.5;
/** Used when a bundle has no bounds: a standing adult with arms at the sides. */
const DEFAULT_BODY: Box3Like = { min: [-0.45, 0, -0.45], max: [0.45, 1.85, 0.45] };
/** How far in front of its character a floor label sits, metres. */
export const LABEL_AHEAD_M = 0.3;
const LABEL_HALF_M = 0.25;

function check(path: RootPath, nLanes: number, opts: LayoutOptions): void {
  const n = path.t.length;
  if (n < 2 || path.x.length !== n || path.z.length !== n) {
    throw new Error(`path needs at least 2 samples with t, x, z of equal length, got ${n}/${path.x.length}/${path.z.length}`);
  }
  if (!Number.isInteger(nLanes) || nLanes < 1) throw new Error(`nLanes must be a positive integer, got ${nLanes}`);
  if (!(opts.aspect > 0)) throw new Error(`aspect must be positive, got ${opts.aspect}`);
  if (!(opts.fov > 0 && opts.fov < 180)) throw new Error(`fov must be in (0, 180) degrees, got ${opts.fov}`);
}

function range(v: readonly number[]): [number, number] {
  return [Math.min(...v), Math.max(...v)];
}

/** Seconds of root motion the camera's path averages over: slow enough that no jitter reaches it. */
export const FOLLOW_WINDOW_S = 1.5;

/**
 * The root path as the camera follows it: a centred moving average over FOLLOW_WINDOW_S, with the
 * path continued past both ends by point reflection, so a straight run stays exactly straight.
 */
export function smoothPath(t: readonly number[], y: readonly number[]): number[] {
  const n = t.length;
  const dt = (t[n - 1] - t[0]) / (n - 1);
  const half = Math.max(0, Math.min(Math.round(FOLLOW_WINDOW_S / 2 / (dt || 1)), n - 1));
  const at = (i: number): number => {
    if (i < 0) return 2 * y[0] - y[-i];
    if (i >= n) return 2 * y[n - 1] - y[2 * (n - 1) - i];
    return y[i];
  };
  return y.map((_, i) => {
    let sum = 0;
    for (let k = i - half; k <= i + half; k++) sum += at(k);
    return sum / (2 * half + 1);
  });
}

/** Linear interpolation of samples (t, v) at time x, clamped to the ends. */
export function sampleAt(t: readonly number[], v: readonly number[], x: number): number {
  const n = t.length;
  if (x <= t[0]) return v[0];
  if (x >= t[n - 1]) return v[n - 1];
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (t[mid] <= x) lo = mid;
    else hi = mid;
  }
  const f = (x - t[lo]) / (t[hi] - t[lo]);
  return v[lo] + f * (v[hi] - v[lo]);
}

/** Straight-line fit y = a + b t. */
export function linearFit(t: readonly number[], y: readonly number[]): { a: number; b: number } {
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

/** The body about its root over the whole loop, and where the root is about the camera's line at each sample. */
interface Body {
  x: [number, number];
  y: [number, number];
  z: [number, number];
  /** Root offset from the camera's straight line at each sample time, (x, z). */
  residual: [number, number][];
}

interface RowFit {
  spacing: number;
  camera: PerspectiveCamera;
  target: Vector3;
  share: number;
}

function corners(x: [number, number], y: [number, number], z: [number, number]): Vector3[] {
  const out: Vector3[] = [];
  for (const a of x) for (const b of y) for (const c of z) out.push(new Vector3(a, b, c));
  return out;
}

/** Corners of one lane's body and floor label at lane offset x0 when the root is at (rx, rz). */
function laneCorners(body: Body, x0: number, rx: number, rz: number, label: boolean): Vector3[] {
  const x = x0 + rx;
  const out = corners([x + body.x[0], x + body.x[1]], body.y, [rz + body.z[0], rz + body.z[1]]);
  if (label) {
    out.push(...corners([x - LABEL_HALF_M, x + LABEL_HALF_M], [0, 0.3], [rz, rz + LABEL_AHEAD_M + LABEL_HALF_M]));
  }
  return out;
}

function place(camera: PerspectiveCamera, target: Vector3, distance: number): void {
  const e = (ELEVATION_DEG * Math.PI) / 180;
  camera.position.set(target.x, target.y + distance * Math.sin(e), target.z + distance * Math.cos(e));
  camera.lookAt(target);
  camera.updateMatrixWorld(true);
}

const scratch = new Vector3();

function inside(camera: PerspectiveCamera, pts: Vector3[]): boolean {
  const lim = 1 - MARGIN;
  for (const q of pts) {
    scratch.copy(q).applyMatrix4(camera.matrixWorldInverse);
    if (scratch.z > -camera.near) return false;
    scratch.applyMatrix4(camera.projectionMatrix);
    if (Math.abs(scratch.x) > lim || Math.abs(scratch.y) > lim) return false;
  }
  return true;
}

function ndcX(camera: PerspectiveCamera, pts: Vector3[]): [number, number] {
  let lo = Infinity;
  let hi = -Infinity;
  for (const q of pts) {
    const x = scratch.copy(q).project(camera).x;
    lo = Math.min(lo, x);
    hi = Math.max(hi, x);
  }
  return [lo, hi];
}

/** The smallest camera distance that frames `count` lanes of `body`, and lanes that never touch on screen. */
function fitRow(body: Body, count: number, aspect: number, fov: number): RowFit {
  const camera = new PerspectiveCamera(fov, aspect, 0.1, 200);
  const [rz0, rz1] = range(body.residual.map((r) => r[1]));
  const target = new Vector3(0, (body.y[0] + body.y[1]) / 2, (rz0 + rz1 + body.z[0] + body.z[1]) / 2);
  let spacing = body.x[1] - body.x[0] + GAP_M;
  for (let attempt = 0; ; attempt++) {
    const xs = Array.from({ length: count }, (_, i) => (i - (count - 1) / 2) * spacing);
    // The outer lanes bound the row on screen: every lane projects to the same height.
    const ends = [...new Set([xs[0], xs[count - 1]])];
    const outer = body.residual.flatMap(([rx, rz]) => ends.flatMap((x) => laneCorners(body, x, rx, rz, true)));
    let hi = 400;
    // Fit the distance, then centre the picture vertically (the floor labels make the box
    // project lower than it is tall) and fit again.
    for (let pass = 0; pass < 3; pass++) {
      let lo = 0.5;
      hi = 400;
      for (let k = 0; k < 36; k++) {
        const mid = (lo + hi) / 2;
        place(camera, target, mid);
        if (inside(camera, outer)) hi = mid;
        else lo = mid;
      }
      place(camera, target, hi);
      const [y0, y1] = range(outer.map((q) => scratch.copy(q).project(camera).y));
      const metresPerNdc = hi * Math.tan(((fov / 2) * Math.PI) / 180);
      target.y += ((y0 + y1) / 2) * metresPerNdc;
    }
    place(camera, target, hi);
    // At every moment the lanes are where their shared root path puts them; perspective makes a
    // lane's near side look wider than its far side, so neighbours apart in the world can still
    // touch on screen. Widen until they never do.
    const touching = body.residual.some(([rx, rz]) => {
      const spans = xs.map((x) => ndcX(camera, laneCorners(body, x, rx, rz, false)));
      return spans.some((sp, i) => i > 0 && spans[i - 1][1] >= sp[0]);
    });
    if (!touching || attempt >= 100) {
      const top = new Vector3(0, body.y[1], 0).project(camera).y;
      const bottom = new Vector3(0, body.y[0], 0).project(camera).y;
      return { spacing, camera, target, share: (top - bottom) / 2 };
    }
    spacing *= 1.01;
  }
}

export function computeLayout(path: RootPath, nLanes: number, opts: LayoutOptions): Layout {
  check(path, nLanes, opts);
  const n = path.t.length;
  const dx = path.x[n - 1] - path.x[0];
  const dz = path.z[n - 1] - path.z[0];
  const yaw = Math.hypot(dx, dz) > MIN_TRAVEL_TO_TURN_M ? Math.atan2(-dx, dz) : 0;
  const c = Math.cos(yaw);
  const s = Math.sin(yaw);
  // Rotation about +y by yaw: x' = x cos + z sin, z' = -x sin + z cos.
  const xr = path.x.map((x, i) => x * c + path.z[i] * s);
  const zr = path.x.map((x, i) => -x * s + path.z[i] * c);
  const sx = smoothPath(path.t, xr);
  const sz = smoothPath(path.t, zr);
  // Where the root is about the camera's smooth path.
  const residual = path.t.map((_, i): [number, number] => [xr[i] - sx[i], zr[i] - sz[i]]);

  const about = opts.bounds?.about_root ?? DEFAULT_BODY;
  const bx: number[] = [];
  const bz: number[] = [];
  for (const ax of [about.min[0], about.max[0]]) {
    for (const az of [about.min[2], about.max[2]]) {
      bx.push(ax * c + az * s);
      bz.push(-ax * s + az * c);
    }
  }
  const [bx0, bx1] = range(bx);
  const [bz0, bz1] = range(bz);
  const rx = range(residual.map((r) => r[0]));
  const rz = range(residual.map((r) => r[1]));
  const body: Body = { x: [bx0, bx1], y: [Math.min(0, about.min[1]), about.max[1]], z: [bz0, bz1], residual };

  const one = fitRow(body, nLanes, opts.aspect, opts.fov);
  const perRow = Math.ceil(nLanes / 2);
  const two = nLanes >= 3 ? fitRow(body, perRow, opts.aspect * 2, opts.fov) : null;
  const twoShare = two ? two.share / 2 : 0;
  const useTwo = two !== null && twoShare > one.share;
  const fit = useTwo && two ? two : one;

  const lanes: Layout["lanes"] = [];
  for (let i = 0; i < nLanes; i++) {
    const row = useTwo ? Math.floor(i / perRow) : 0;
    const k = useTwo ? i - row * perRow : i;
    const inRow = useTwo ? (row === 0 ? perRow : nLanes - perRow) : nLanes;
    // A shorter second row is centred under the first.
    const x = (k - (inRow - 1) / 2) * fit.spacing;
    lanes.push({ x: x - sx[0], z: -sz[0], row });
  }
  const half = ((perRowCount(useTwo, nLanes) - 1) * fit.spacing) / 2;
  return {
    yaw,
    spacing: fit.spacing,
    rows: useTwo ? 2 : 1,
    lanes,
    follow: { t: [...path.t], x: sx.map((v) => v - sx[0]), z: sz.map((v) => v - sz[0]) },
    camera: { position: fit.camera.position.toArray(), target: fit.target.toArray() },
    box: {
      minX: -half + body.x[0] + rx[0],
      maxX: half + body.x[1] + rx[1],
      minZ: body.z[0] + rz[0],
      maxZ: body.z[1] + rz[1] + LABEL_AHEAD_M,
    },
    share: useTwo ? twoShare : one.share,
  };
}

function perRowCount(two: boolean, n: number): number {
  return two ? Math.ceil(n / 2) : n;
}
