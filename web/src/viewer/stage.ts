// The stage: one renderer (one WebGL context) and one scene for all six lanes, one camera with
// orbit controls, and one render loop that poses every character from the same clock time.
import * as THREE from "three";
import type { GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { Character, makeLabel, type Look } from "./character";
import { SharedClock } from "./clock";
import { buildEnvironment, fitShadow, type Environment } from "./environment";
import { vertexLights, type VertexLights } from "./gouraud";
import { softwareRenderer } from "./gpu";
import { computeLayout, LABEL_AHEAD_M, sampleAt, type Layout, type SetBounds } from "./layout";
import { rootPath, screenRect, type ScreenRect } from "./measure";
import { FrameCounter, PlaybackMeter, type FrameStats, type Playback } from "./meters";

export type { FrameStats, Playback } from "./meters";

/** The benchmark's ways of drawing the characters (see setCharacterProfile). */
export type ProfileMode = "normal" | "unlit" | "unskinned" | "blended" | "perpixel" | "nolabels";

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
  /** 0 = top row. */
  row: number;
}

export interface StageEvents {
  /** Called once per finished loop, never per frame. */
  onLoop?: (loops: number) => void;
}

const EMPTY_RECT: ScreenRect = { x0: Infinity, y0: Infinity, x1: -Infinity, y1: -Infinity };
/**
 * A long lens: the camera stands far back, so every character is seen at nearly the same scale and
 * neighbours in a row never look as if they overlap (the layout measures this over the whole loop).
 */
const FOV_DEG = 5;

export class Stage {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera = new THREE.PerspectiveCamera(FOV_DEG, 16 / 9, 0.5, 800);
  readonly controls: OrbitControls;
  clock: SharedClock | null = null;
  /** Frames rendered since the stage was made (read by the benchmark). */
  frames = 0;
  /** performance.now() of the first frame with every character of the current set posed. */
  firstSyncedFrameAt: number | null = null;
  /** Playback-rate multiplier under every speed choice (the documented test-only `jl_speed` parameter). */
  speedMultiplier = 1;
  private userSpeed = 1;
  private charactersVisible = true;
  private playing = true;
  private readonly played = new PlaybackMeter();
  private readonly stats = new FrameCounter();

  private readonly env: Environment;
  /** The scene's lights for the characters' per-vertex shading (the sun's direction never changes). */
  private readonly lights: VertexLights;
  private lanes: Lane[] = [];
  private layout: Layout | null = null;
  private bounds: SetBounds | null = null;
  /** The follow offset the camera currently has. */
  private readonly followAt = new THREE.Vector3();
  private raf = 0;
  private last = 0;
  private readonly resize: ResizeObserver;
  private readonly tmp = new THREE.Vector3();
  private readonly pixel = new Uint8Array(4);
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
    this.env = buildEnvironment(this.scene);
    this.lights = vertexLights(this.env.hemi, this.env.sun);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.maxPolarAngle = Math.PI / 2 - 0.05; // never look from under the floor
    this.controls.addEventListener("change", this.invalidate);
    this.camera.position.set(0, 2, 9);
    this.controls.target.set(0, 0.9, 0);
    this.controls.update();
    this.resize = new ResizeObserver(() => this.fitCanvas());
    this.resize.observe(canvas);
    document.addEventListener("visibilitychange", this.onVisibility);
    this.fitCanvas();
    this.raf = requestAnimationFrame(this.tick);
  }

  /**
   * Replace the characters. Lanes are laid out left to right in the order given (row by row);
   * `bounds` is the set's box from the manifest, over all frames of all its stimuli.
   */
  setLanes(specs: LaneSpec[], bounds: SetBounds | null = null): void {
    this.bounds = bounds;
    this.clearLanes();
    let duration = 0;
    for (const spec of specs) {
      const group = new THREE.Group();
      group.name = `lane-${spec.label}`;
      const characters = spec.layers.map((l) => new Character(l.gltf, l.look, l.source, this.lights));
      for (const c of characters) {
        group.add(c.root);
        duration = Math.max(duration, c.duration);
      }
      const label = makeLabel(spec.label);
      group.add(label);
      this.scene.add(group);
      this.lanes.push({ name: spec.label, sources: spec.layers.map((l) => l.source), group, label, characters, row: 0 });
    }
    this.clock = duration > 0 ? new SharedClock(duration) : null;
    this.playing = true;
    this.applyClockSettings();
    this.firstSyncedFrameAt = null;
    this.played.reset(document.visibilityState === "hidden");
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
    this.layout = null;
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
    this.charactersVisible = visible;
    for (const lane of this.lanes) lane.group.visible = visible;
    this.dirty = true;
  }

  /** The benchmark's profile: the same page with the characters casting no shadow. */
  setCharacterShadows(cast: boolean): void {
    for (const lane of this.lanes) {
      for (const c of lane.characters) c.root.traverse((o) => (o.castShadow = cast && (o as THREE.Mesh).isMesh));
    }
    this.dirty = true;
  }

  /** The benchmark's profile: characters as made, unlit, unskinned, stock-skinned, lit per pixel, or with their labels hidden. */
  setCharacterProfile(mode: ProfileMode): void {
    for (const lane of this.lanes) {
      lane.label.visible = mode !== "nolabels";
      for (const c of lane.characters) c.setProfile(mode === "nolabels" ? "normal" : mode);
    }
    this.dirty = true;
  }

  /**
   * Totals since the last call (for the benchmark): frames drawn, draw calls, triangles, ms in the
   * frame loop, and when the first and last of those frames were drawn (performance.now()).
   */
  takeFrameStats(): FrameStats {
    return this.stats.take();
  }

  /**
   * The benchmark's frame-by-frame timing: one frame posed (a frame of clip time on when `advance`)
   * and drawn now, waited for until the renderer has finished it (a one-pixel read), in ms.
   */
  timeDraw(advance: boolean): number {
    const started = performance.now();
    const clock = this.clock;
    if (clock && advance) {
      clock.advance(1 / 30);
      this.pose(clock.time);
    }
    this.draw();
    const gl = this.renderer.getContext();
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, this.pixel);
    return performance.now() - started;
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
    this.followAt.set(0, 0, 0);
  }

  /** Rows of lanes on the canvas (1 or 2) and the projected character height over the canvas height. */
  framing(): { rows: number; share: number } | null {
    return this.layout ? { rows: this.layout.rows, share: this.layout.share } : null;
  }

  /** Frame rate and visibility of the current set so far. */
  playback(): Playback {
    return this.played.read();
  }

  private readonly onVisibility = (): void => {
    if (document.visibilityState === "hidden") this.played.markHidden();
  };

  dispose(): void {
    cancelAnimationFrame(this.raf);
    document.removeEventListener("visibilitychange", this.onVisibility);
    this.resize.disconnect();
    this.clearLanes();
    this.controls.dispose();
    this.env.dispose();
    this.renderer.dispose();
    // Free the WebGL context now, not whenever the garbage collector gets to the canvas: the
    // practice page's context must not live on beside the survey's (browsers cap their number).
    this.renderer.forceContextLoss();
  }

  private readonly invalidate = (): void => {
    this.dirty = true;
  };

  private readonly tick = (now: number): void => {
    const started = performance.now();
    this.raf = requestAnimationFrame(this.tick);
    // A hidden tab gets no frames; do not count that gap as watched animation.
    const gap = this.last ? (now - this.last) / 1000 : 0;
    const dt = Math.min(gap, 0.5);
    this.last = now;
    const clock = this.clock;
    if (clock) {
      const looped = clock.advance(dt);
      this.pose(clock.time);
      if (looped) this.events.onLoop?.(clock.loops);
    }
    this.controls.update();
    // A paused, unmoved stage looks the same as last frame: skip the draw and leave the CPU (or
    // battery) to the rest of the page.
    if (!this.dirty && !(clock?.playing ?? false)) return;
    this.dirty = false;
    this.draw();
    this.frames += 1;
    this.stats.addFrame(started, performance.now());
    this.played.count(gap, (clock?.playing ?? false) && this.lanes.length > 0, document.visibilityState === "visible");
    if (clock && this.firstSyncedFrameAt === null && this.lanes.length) this.firstSyncedFrameAt = now;
  };

  /** Pose every character, label and the camera for clip time `t` (the frame loop's one mutation). */
  private pose(t: number): void {
    for (const lane of this.lanes) {
      for (const c of lane.characters) c.setTime(t);
      const head = lane.characters[0];
      if (head) {
        // The label sits on the floor just in front of the character, wherever it walks.
        head.rootPosition(this.tmp);
        this.tmp.set(this.tmp.x, 0.16, this.tmp.z + LABEL_AHEAD_M);
        lane.group.worldToLocal(this.tmp);
        lane.label.position.copy(this.tmp);
      }
    }
    if (this.layout) {
      const f = this.layout.follow;
      this.tmp.set(sampleAt(f.t, f.x, t), 0, sampleAt(f.t, f.z, t));
      this.shiftFollow(this.tmp.x - this.followAt.x, this.tmp.z - this.followAt.z);
      this.followAt.copy(this.tmp);
    }
  }

  /**
   * Where each lane's character is on the canvas at clip time `t` (CSS pixels, from its skinned
   * vertices), for the framing test: poses the stage at `t` exactly as the frame loop does.
   */
  screenRects(t: number): { label: string; row: number; x0: number; y0: number; x1: number; y1: number }[] {
    this.pose(t);
    this.controls.update();
    this.scene.updateMatrixWorld(true);
    this.camera.updateMatrixWorld(true);
    this.dirty = true;
    const rows = this.layout?.rows ?? 1;
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight / rows;
    return this.lanes.map((lane) => {
      const rect = lane.characters[0] ? screenRect(lane.characters[0].root, this.camera, w, h, lane.row * h) : EMPTY_RECT;
      return { label: lane.name, row: lane.row, ...rect };
    });
  }

  /** Render the scene, once per row: each row gets its own band of the canvas and shows only its lanes. */
  private draw(): void {
    const rows = this.layout?.rows ?? 1;
    if (rows === 1) {
      this.renderer.setScissorTest(false);
      this.render();
      return;
    }
    const w = this.canvas.clientWidth || 1;
    const h = (this.canvas.clientHeight || 1) / rows;
    this.renderer.setScissorTest(true);
    for (let r = 0; r < rows; r++) {
      for (const lane of this.lanes) lane.group.visible = this.charactersVisible && lane.row === r;
      // Viewports count from the bottom: row 0 is the top band.
      const y = (rows - 1 - r) * h;
      this.renderer.setViewport(0, y, w, h);
      this.renderer.setScissor(0, y, w, h);
      this.render();
    }
    for (const lane of this.lanes) lane.group.visible = this.charactersVisible;
    this.renderer.setScissorTest(false);
    this.renderer.setViewport(0, 0, w, h * rows);
  }

  private render(): void {
    this.renderer.render(this.scene, this.camera);
    const info = this.renderer.info.render; // reset by each render(): shadow pass and scene pass of this one
    this.stats.addRender(info.calls, info.triangles);
  }

  private fitCanvas(): void {
    const w = this.canvas.clientWidth || 1;
    const h = this.canvas.clientHeight || 1;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
    // A new aspect can need another distance, spacing or number of rows.
    if (this.layout) this.layOut();
  }

  /** Turn, space and frame the lanes from the clip's root path and the set's bounds. */
  private layOut(): void {
    const clock = this.clock;
    const head = this.lanes[0]?.characters[0];
    if (!clock || !head) return;
    const path = rootPath(head, this.lanes[0].group, clock.duration);
    const w = this.canvas.clientWidth || 1;
    const h = this.canvas.clientHeight || 1;
    const rowsBefore = this.layout?.rows;
    const layout = computeLayout(path, this.lanes.length, { aspect: w / h, fov: this.camera.fov, bounds: this.bounds });
    this.lanes.forEach((lane, i) => {
      // A long label (the preview's method names) never reaches into the neighbouring lane.
      const width = lane.label.userData.width as number;
      const fit = Math.min(1, (layout.spacing * 0.9) / width);
      lane.label.scale.set(width * fit, (lane.label.userData.height as number) * fit, 1);
      lane.group.rotation.y = layout.yaw;
      lane.group.position.set(layout.lanes[i].x, 0, layout.lanes[i].z);
      lane.row = layout.lanes[i].row;
      for (const c of lane.characters) c.setTime(clock.time);
    });
    this.layout = layout;
    this.camera.aspect = (w / h) * layout.rows;
    this.camera.updateProjectionMatrix();
    this.camera.position.fromArray(layout.camera.position);
    this.controls.target.fromArray(layout.camera.target);
    const distance = this.camera.position.distanceTo(this.controls.target);
    this.controls.minDistance = distance * 0.3;
    this.controls.maxDistance = distance * 3;
    this.controls.update();
    this.controls.saveState();
    // The fog fades the far floor into the sky; it must start behind the characters.
    if (this.scene.fog instanceof THREE.Fog) {
      this.scene.fog.near = distance + 8;
      this.scene.fog.far = distance + 60;
    }
    const b = layout.box;
    fitShadow(this.env.sun, new THREE.Box3(new THREE.Vector3(b.minX, 0, b.minZ), new THREE.Vector3(b.maxX, 1.9, b.maxZ)));
    // The camera, sun and saved view belong to follow offset 0; the next frame moves them along.
    this.followAt.set(0, 0, 0);
    if (rowsBefore !== layout.rows) this.dirty = true;
  }

  private shiftFollow(dx: number, dz: number): void {
    if (dx === 0 && dz === 0) return;
    for (const v of [this.camera.position, this.controls.target, this.env.sun.position, this.env.sun.target.position]) {
      v.x += dx;
      v.z += dz;
    }
  }
}
