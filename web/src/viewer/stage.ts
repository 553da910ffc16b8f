// The stage: one renderer (one WebGL context) and one scene for all six lanes, one camera with
// orbit controls, and one render loop that poses every character from the same clock time.
import * as THREE from "three";
import type { GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { Character, makeLabel, type Look } from "./character";
import { SharedClock } from "./clock";
import { buildEnvironment, fitShadow, type Environment } from "./environment";
import { computeLayout, type Layout } from "./layout";

export interface LaneSpec {
  label: string;
  layers: { gltf: GLTF; look: Look; source: string }[];
}

interface Lane {
  name: string;
  sources: string[];
  group: THREE.Group;
  label: THREE.Sprite;
  characters: Character[];
}

export interface StageEvents {
  /** Called once per finished loop, never per frame. */
  onLoop?: (loops: number) => void;
}

const PATH_SAMPLES = 33;

let software: boolean | null = null;

/** True when WebGL runs on the CPU (SwiftShader, llvmpipe): judged once from a throwaway context. */
export function softwareRenderer(): boolean {
  if (software !== null) return software;
  const gl = document.createElement("canvas").getContext("webgl");
  const ext = gl?.getExtension("WEBGL_debug_renderer_info");
  const name = gl && ext ? String(gl.getParameter(ext.UNMASKED_RENDERER_WEBGL)) : "";
  gl?.getExtension("WEBGL_lose_context")?.loseContext();
  software = /swiftshader|llvmpipe|software/i.test(name);
  return software;
}

export class Stage {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera = new THREE.PerspectiveCamera(32, 16 / 9, 0.1, 100);
  readonly controls: OrbitControls;
  clock: SharedClock | null = null;
  /** Frames rendered since the stage was made (read by the benchmark). */
  frames = 0;
  /** performance.now() of the first frame with every character of the current set posed. */
  firstSyncedFrameAt: number | null = null;
  /** Playback-rate multiplier under every speed choice (the documented test-only `jl_speed` parameter). */
  speedMultiplier = 1;
  private userSpeed = 1;
  private playing = true;

  private readonly env: Environment;
  private lanes: Lane[] = [];
  private follow: Layout["follow"] = null;
  private framed: THREE.Box3 | null = null;
  /** The follow offset the camera currently has. */
  private followAt = 0;
  private raf = 0;
  private last = 0;
  private readonly resize: ResizeObserver;
  private readonly tmp = new THREE.Vector3();
  /** Something changed that a paused stage must still draw (camera move, resize, new set). */
  private dirty = true;

  constructor(
    private readonly canvas: HTMLCanvasElement,
    private readonly events: StageEvents = {},
  ) {
    // Multisampling is nearly free on a GPU but costs a software renderer a quarter of its frames.
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: !softwareRenderer(), powerPreference: "high-performance" });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.shadowMap.enabled = true;
    this.renderer.shadowMap.type = THREE.PCFShadowMap;
    this.renderer.toneMapping = THREE.ACESFilmicToneMapping;
    this.env = buildEnvironment(this.scene, this.renderer);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.maxPolarAngle = Math.PI / 2 - 0.05; // never look from under the floor
    this.controls.minDistance = 1.5;
    this.controls.addEventListener("change", this.invalidate);
    this.controls.maxDistance = 30;
    this.frame(new THREE.Box3(new THREE.Vector3(-4, 0, -1), new THREE.Vector3(4, 1.8, 1)));
    this.resize = new ResizeObserver(() => this.fitCanvas());
    this.resize.observe(canvas);
    this.fitCanvas();
    this.raf = requestAnimationFrame(this.tick);
  }

  /** Replace the characters. Lanes are laid out left to right in the order given. */
  setLanes(specs: LaneSpec[]): void {
    this.clearLanes();
    let duration = 0;
    for (const spec of specs) {
      const group = new THREE.Group();
      group.name = `lane-${spec.label}`;
      const characters = spec.layers.map((l) => new Character(l.gltf, l.look, l.source));
      for (const c of characters) {
        group.add(c.root);
        duration = Math.max(duration, c.duration);
      }
      const label = makeLabel(spec.label);
      group.add(label);
      this.scene.add(group);
      this.lanes.push({ name: spec.label, sources: spec.layers.map((l) => l.source), group, label, characters });
    }
    this.clock = duration > 0 ? new SharedClock(duration) : null;
    this.playing = true;
    this.applyClockSettings();
    this.firstSyncedFrameAt = null;
    this.layOut();
    this.dirty = true;
  }

  clearLanes(): void {
    for (const lane of this.lanes) {
      for (const c of lane.characters) c.dispose();
      lane.label.material.map?.dispose();
      lane.label.material.dispose();
      this.scene.remove(lane.group);
    }
    this.lanes = [];
    this.clock = null;
    this.follow = null;
    this.framed = null;
  }

  /** Current action time of every character, lane by lane (the synchronisation test reads it). */
  times(): number[] {
    return this.lanes.flatMap((l) => l.characters.map((c) => c.action.time));
  }

  /** What each lane shows, left to right (the tests compare it with the stored ranking). */
  laneInfo(): { label: string; sources: string[] }[] {
    return this.lanes.map((l) => ({ label: l.name, sources: [...l.sources] }));
  }

  setCharactersVisible(visible: boolean): void {
    for (const lane of this.lanes) lane.group.visible = visible;
    this.dirty = true;
  }

  /** 1 for normal speed, 0.5 for half speed. */
  setSpeed(factor: number): void {
    if (!(factor > 0)) throw new Error(`speed must be positive, got ${factor}`);
    this.userSpeed = factor;
    this.applyClockSettings();
  }

  setPlaying(playing: boolean): void {
    this.playing = playing;
    this.applyClockSettings();
  }

  restart(): void {
    this.clock?.restart();
    this.dirty = true;
  }

  private applyClockSettings(): void {
    if (!this.clock) return;
    this.clock.speed = this.userSpeed * this.speedMultiplier;
    this.clock.playing = this.playing;
    this.dirty = true;
  }

  resetCamera(): void {
    this.controls.reset();
    this.dirty = true;
    // The saved view belongs to the follow position at time 0; the next frame moves it along.
    this.shiftFollow(-this.followAt + (this.follow?.a ?? 0));
    this.followAt = this.follow?.a ?? 0;
  }

  dispose(): void {
    cancelAnimationFrame(this.raf);
    this.resize.disconnect();
    this.clearLanes();
    this.controls.dispose();
    this.env.dispose();
    this.renderer.dispose();
  }

  private readonly invalidate = (): void => {
    this.dirty = true;
  };

  private readonly tick = (now: number): void => {
    this.raf = requestAnimationFrame(this.tick);
    // A hidden tab gets no frames; do not count that gap as watched animation.
    const dt = this.last ? Math.min((now - this.last) / 1000, 0.5) : 0;
    this.last = now;
    const clock = this.clock;
    if (clock) {
      const looped = clock.advance(dt);
      const t = clock.time;
      for (const lane of this.lanes) {
        for (const c of lane.characters) c.setTime(t);
        const head = lane.characters[0];
        if (head) {
          // The label sits on the floor just in front of the character, wherever it walks.
          head.rootPosition(this.tmp);
          this.tmp.set(this.tmp.x, 0.16, this.tmp.z + 0.45);
          lane.group.worldToLocal(this.tmp);
          lane.label.position.copy(this.tmp);
        }
      }
      if (this.follow) {
        const z = this.follow.a + this.follow.b * t;
        this.shiftFollow(z - this.followAt);
        this.followAt = z;
      }
      if (looped) this.events.onLoop?.(clock.loops);
    }
    this.controls.update();
    // A paused, unmoved stage looks the same as last frame: skip the draw and leave the CPU (or
    // battery) to the rest of the page.
    if (!this.dirty && !(clock?.playing ?? false)) return;
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
    this.frames += 1;
    if (clock && this.firstSyncedFrameAt === null && this.lanes.length) this.firstSyncedFrameAt = now;
  };

  private fitCanvas(): void {
    const w = this.canvas.clientWidth || 1;
    const h = this.canvas.clientHeight || 1;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
    // A new aspect needs a new distance to keep all six in view.
    if (this.framed) {
      this.frame(this.framed);
      this.shiftFollow(this.followAt - (this.follow?.a ?? 0));
    }
  }

  /** Turn, space and frame the lanes from the clip's root path (a walk or run travels). */
  private layOut(): void {
    const clock = this.clock;
    const head = this.lanes[0]?.characters[0];
    if (!clock || !head) return;
    const path = { t: [] as number[], x: [] as number[], z: [] as number[] };
    const lane0 = this.lanes[0].group;
    for (let i = 0; i < PATH_SAMPLES; i++) {
      const t = (clock.duration * i) / (PATH_SAMPLES - 1);
      head.setTime(t);
      lane0.updateMatrixWorld(true);
      head.rootPosition(this.tmp);
      path.t.push(t);
      path.x.push(this.tmp.x);
      path.z.push(this.tmp.z);
    }
    const layout = computeLayout(path, this.lanes.length);
    this.lanes.forEach((lane, i) => {
      lane.group.rotation.y = layout.yaw;
      lane.group.position.set(layout.lanes[i].x, 0, layout.lanes[i].z);
      for (const c of lane.characters) c.setTime(0);
    });
    const b = layout.box;
    const box = new THREE.Box3(new THREE.Vector3(b.minX, 0, b.minZ), new THREE.Vector3(b.maxX, 1.9, b.maxZ));
    this.follow = layout.follow;
    this.followAt = layout.follow?.a ?? 0;
    this.framed = box;
    this.frame(box);
    fitShadow(this.env.sun, box);
  }

  private shiftFollow(dz: number): void {
    if (dz === 0) return;
    this.camera.position.z += dz;
    this.controls.target.z += dz;
    this.env.sun.position.z += dz;
    this.env.sun.target.position.z += dz;
  }

  private frame(box: THREE.Box3): void {
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    const vfov = THREE.MathUtils.degToRad(this.camera.fov);
    const aspect = Math.max(this.camera.aspect, 1);
    const hfov = 2 * Math.atan(Math.tan(vfov / 2) * aspect);
    const distance = Math.max((size.x / 2) / Math.tan(hfov / 2), (size.y / 2) / Math.tan(vfov / 2)) * 1.1;
    const target = new THREE.Vector3(center.x, size.y * 0.45, center.z);
    this.camera.position.set(target.x, target.y + distance * 0.25, target.z + size.z / 2 + distance);
    this.controls.target.copy(target);
    this.controls.update();
    this.controls.saveState();
  }
}
