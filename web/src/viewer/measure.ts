// What the stage measures of its characters: the root's path over the loop (the layout turns,
// spaces and frames the lanes from it) and where a character is on the canvas (the framing test).
import * as THREE from "three";
import type { Character } from "./character";

const PATH_SAMPLES = 97;

export interface RootPath {
  t: number[];
  x: number[];
  z: number[];
}

/**
 * The root's floor position over one loop of `duration` seconds, sampled evenly, in the frame of
 * `group` placed at the origin unturned (the group's own placement is restored afterwards).
 */
export function rootPath(head: Character, group: THREE.Object3D, duration: number): RootPath {
  const path: RootPath = { t: [], x: [], z: [] };
  const saved = { p: group.position.clone(), r: group.rotation.y };
  group.position.set(0, 0, 0);
  group.rotation.y = 0;
  const at = new THREE.Vector3();
  for (let i = 0; i < PATH_SAMPLES; i++) {
    const t = (duration * i) / (PATH_SAMPLES - 1);
    head.setTime(t);
    group.updateMatrixWorld(true);
    head.rootPosition(at);
    path.t.push(t);
    path.x.push(at.x);
    path.z.push(at.z);
  }
  group.position.copy(saved.p);
  group.rotation.y = saved.r;
  return path;
}

export interface ScreenRect {
  x0: number;
  y0: number;
  x1: number;
  y1: number;
}

/**
 * The box of every skinned vertex under `root`, projected by `camera` onto a band `width` x `height`
 * CSS pixels whose top is `top` pixels down the canvas. World matrices must be up to date.
 */
export function screenRect(root: THREE.Object3D, camera: THREE.Camera, width: number, height: number, top: number): ScreenRect {
  const v = new THREE.Vector3();
  let [x0, y0, x1, y1] = [Infinity, Infinity, -Infinity, -Infinity];
  root.traverse((o) => {
    const mesh = o as THREE.SkinnedMesh;
    if (!mesh.isSkinnedMesh) return;
    mesh.skeleton.update();
    const n = mesh.geometry.getAttribute("position").count;
    for (let i = 0; i < n; i++) {
      mesh.getVertexPosition(i, v);
      v.applyMatrix4(mesh.matrixWorld).project(camera);
      const x = ((v.x + 1) / 2) * width;
      const y = ((1 - v.y) / 2) * height + top;
      x0 = Math.min(x0, x);
      x1 = Math.max(x1, x);
      y0 = Math.min(y0, y);
      y1 = Math.max(y1, y);
    }
  });
  return { x0, y0, x1, y1 };
}
