// The React shell around the stage: one canvas for the lifetime of the page, controls that call
// into the stage. Nothing here sets React state per frame; the stage reports finished loops only.
import { useEffect, useRef, useState, type RefObject } from "react";
import { texts } from "../texts";
import type { SetBounds } from "../viewer/layout";
import { Stage, type FrameStats, type LaneSpec, type Playback, type ProfileMode } from "../viewer/stage";

export interface JitterlabHooks {
  times(): number[];
  lanes(): { label: string; sources: string[] }[];
  camera(): number[];
  clockTime(): number | null;
  loops(): number;
  frames(): number;
  firstSyncedFrameAt(): number | null;
  setCharactersVisible(visible: boolean): void;
  renderer(): string;
  framing(): { rows: number; share: number } | null;
  screenRects(t: number): { label: string; row: number; x0: number; y0: number; x1: number; y1: number }[];
  duration(): number | null;
  playback(): Playback | null;
  setCharacterShadows(cast: boolean): void;
  takeFrameStats(): FrameStats;
  timeDraw(advance: boolean): number;
  setCharacterProfile(mode: ProfileMode): void;
}

declare global {
  interface Window {
    __jitterlab?: JitterlabHooks;
  }
}

function exposeHooks(stage: Stage): void {
  // Read-only introspection for the end-to-end tests and the benchmark; it changes nothing a
  // participant sees except through setCharactersVisible, which the benchmark uses.
  window.__jitterlab = {
    times: () => stage.times(),
    lanes: () => stage.laneInfo(),
    camera: () => stage.camera.position.toArray(),
    clockTime: () => stage.clock?.time ?? null,
    loops: () => stage.clock?.loops ?? 0,
    frames: () => stage.frames,
    firstSyncedFrameAt: () => stage.firstSyncedFrameAt,
    setCharactersVisible: (v) => stage.setCharactersVisible(v),
    framing: () => stage.framing(),
    screenRects: (t) => stage.screenRects(t),
    duration: () => stage.clock?.duration ?? null,
    playback: () => stage.playback(),
    setCharacterShadows: (v) => stage.setCharacterShadows(v),
    takeFrameStats: () => stage.takeFrameStats(),
    timeDraw: (advance) => stage.timeDraw(advance),
    setCharacterProfile: (mode) => stage.setCharacterProfile(mode),
    renderer: () => {
      const gl = stage.renderer.getContext();
      const ext = gl.getExtension("WEBGL_debug_renderer_info");
      return String(ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
    },
  };
}

interface Props {
  lanes: LaneSpec[] | null;
  bounds?: SetBounds | null;
  onLoop?: (loops: number) => void;
  speedMultiplier?: number;
  /** Changes when a new set starts, so the controls return to playing. */
  setKey: string;
  /** Filled with a function that reads the current set's playback record. */
  playbackRef?: RefObject<(() => Playback) | null>;
  /** Filled with a function that reads when the current set was first drawn with every character posed
   * (performance.now(); null until then): the moment the set is shown, whatever was preloaded before. */
  shownAtRef?: RefObject<(() => number | null) | null>;
}

export function Viewer({ lanes, bounds = null, onLoop, speedMultiplier = 1, setKey, playbackRef, shownAtRef }: Props) {
  const canvasRef = useRef<HTMLCanvasElement>(null);
  const stageRef = useRef<Stage | null>(null);
  const onLoopRef = useRef(onLoop);
  const [playing, setPlaying] = useState(true);
  const [half, setHalf] = useState(false);
  const halfRef = useRef(false);
  const [shownKey, setShownKey] = useState(setKey);
  // A new set plays from the start: reset the button during render, not in an effect.
  if (shownKey !== setKey) {
    setShownKey(setKey);
    setPlaying(true);
  }

  useEffect(() => {
    onLoopRef.current = onLoop;
  }, [onLoop]);

  useEffect(() => {
    const canvas = canvasRef.current;
    if (!canvas) return;
    const stage = new Stage(canvas, { onLoop: (n) => onLoopRef.current?.(n) });
    stageRef.current = stage;
    if (playbackRef) playbackRef.current = () => stage.playback();
    if (shownAtRef) shownAtRef.current = () => stage.firstSyncedFrameAt;
    if (import.meta.env.VITE_TEST_HOOKS === "1") exposeHooks(stage);
    return () => {
      if (playbackRef) playbackRef.current = null;
      if (shownAtRef) shownAtRef.current = null;
      stage.dispose();
      stageRef.current = null;
      if (import.meta.env.VITE_TEST_HOOKS === "1") delete window.__jitterlab;
    };
  }, [playbackRef, shownAtRef]);

  useEffect(() => {
    const stage = stageRef.current;
    if (!stage) return;
    stage.speedMultiplier = speedMultiplier;
    if (lanes) stage.setLanes(lanes, bounds);
    else stage.clearLanes();
    // Playback restarts with every set; the half-speed choice carries over.
    stage.setSpeed(halfRef.current ? 0.5 : 1);
  }, [lanes, bounds, speedMultiplier]);

  const togglePlay = () => {
    const next = !playing;
    stageRef.current?.setPlaying(next);
    setPlaying(next);
  };
  const toggleHalf = () => {
    const next = !half;
    stageRef.current?.setSpeed(next ? 0.5 : 1);
    halfRef.current = next;
    setHalf(next);
  };

  return (
    <div className="viewer">
      <canvas ref={canvasRef} className="viewer-canvas" role="img" aria-label={texts.viewerLabel} />
      <div className="viewer-controls" role="toolbar" aria-label={texts.cameraHint}>
        <button type="button" onClick={togglePlay} aria-pressed={!playing}>
          {playing ? texts.pause : texts.play}
        </button>
        <button type="button" onClick={() => stageRef.current?.restart()}>
          {texts.restart}
        </button>
        <button type="button" onClick={toggleHalf} aria-pressed={half}>
          {texts.halfSpeed}
        </button>
        <button type="button" onClick={() => stageRef.current?.resetCamera()}>
          {texts.resetCamera}
        </button>
        <span className="hint">{texts.cameraHint}</span>
      </div>
    </div>
  );
}
