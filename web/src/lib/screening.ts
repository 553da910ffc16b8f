// Before consent: can this browser show the study as it is meant to be seen? No WebGL, a
// phone-sized window or a machine that cannot draw the scene smoothly would change what the
// participant judges, so they are told so in plain words (and the server records why they stopped).

import { CapsuleGeometry, Mesh, PerspectiveCamera, Scene, WebGLRenderer } from "three";
import { buildEnvironment } from "../viewer/environment";
import { gouraudMaterial, vertexLights } from "../viewer/gouraud";

export type ScreenoutReason = "no_webgl" | "low_fps" | "small_screen" | "declined";

/** The smallest window the set page lays out for: the canvas beside the ranking. */
export const MIN_WIDTH_PX = 800;
export const MIN_HEIGHT_PX = 500;

export interface ScreenCheck {
  reason: ScreenoutReason | null;
  fps?: number;
  screen: { width: number; height: number };
}

/** The decision, from what was measured (kept apart from the browser so it can be tested). */
export function judge(m: { webgl: boolean; width: number; height: number; fps: number | null; minFps: number }): ScreenoutReason | null {
  if (!m.webgl) return "no_webgl";
  if (m.width < MIN_WIDTH_PX || m.height < MIN_HEIGHT_PX) return "small_screen";
  if (m.minFps > 0 && m.fps !== null && m.fps < m.minFps) return "low_fps";
  return null;
}

function hasWebgl(): boolean {
  const canvas = document.createElement("canvas");
  const gl = canvas.getContext("webgl2") ?? canvas.getContext("webgl");
  gl?.getExtension("WEBGL_lose_context")?.loseContext();
  return gl !== null;
}

/**
 * Frames per second this browser draws the study's own floor, lights and shadows with six
 * skinned-size stand-ins, for `seconds`. The probe's WebGL context is released before it returns.
 */
async function probeFps(seconds: number, width: number, height: number): Promise<number> {
  const canvas = document.createElement("canvas");
  canvas.width = width;
  canvas.height = height;
  const renderer = new WebGLRenderer({ canvas, antialias: false });
  renderer.setSize(width, height, false);
  renderer.shadowMap.enabled = true;
  const scene = new Scene();
  const env = buildEnvironment(scene);
  const camera = new PerspectiveCamera(5, width / height, 0.5, 800);
  camera.position.set(0, 3, 60);
  camera.lookAt(0, 0.9, 0);
  const geometry = new CapsuleGeometry(0.3, 1.2, 8, 16);
  // Shaded as the viewer shades its characters (per vertex).
  const material = gouraudMaterial(vertexLights(env.hemi, env.sun), { color: "#3a6fc4" });
  for (let i = 0; i < 6; i++) {
    const m = new Mesh(geometry, material);
    m.position.set((i - 2.5) * 1.2, 0.9, 0);
    m.castShadow = true;
    scene.add(m);
  }
  try {
    return await new Promise<number>((resolve) => {
      let frames = 0;
      let start = 0;
      const step = (now: number) => {
        if (!start) start = now;
        scene.children.forEach((o, i) => (o.rotation.y = now / 500 + i));
        renderer.render(scene, camera);
        frames += 1;
        if (now - start < seconds * 1000) requestAnimationFrame(step);
        else resolve(((frames - 1) * 1000) / Math.max(1, now - start));
      };
      requestAnimationFrame(step);
    });
  } finally {
    geometry.dispose();
    material.dispose();
    env.dispose();
    renderer.dispose();
    renderer.forceContextLoss();
  }
}

export async function checkBrowser(minFps: number): Promise<ScreenCheck> {
  const screen = { width: window.innerWidth, height: window.innerHeight };
  const webgl = hasWebgl();
  const early = judge({ webgl, ...screen, fps: null, minFps });
  if (early || minFps <= 0) return { reason: early, screen };
  const fps = await probeFps(1.5, Math.min(screen.width, 960), Math.min(screen.height, 560));
  return { reason: judge({ webgl, ...screen, fps, minFps }), fps: Math.round(fps * 100) / 100, screen };
}
