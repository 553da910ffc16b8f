// What the stage counts while it plays: the participant's playback (sent with each ranking, so a
// researcher can drop answers given on a hidden tab or a stuttering screen) and the benchmark's
// frame totals. Both are plain counters updated once per frame; nothing here touches React state.

/** What the participant's screen actually played during the current set (sent with the ranking). */
export interface Playback {
  /** Frames drawn per second while the animation played in a visible tab. */
  fps: number;
  /** Whether the tab was hidden at some point during the set. */
  hidden: boolean;
  /** Frames drawn while playing. */
  frames: number;
}

/** A gap between frames longer than this is a hidden or frozen tab, not a slow frame. */
const MAX_FRAME_GAP_S = 1;

export class PlaybackMeter {
  private frames = 0;
  private seconds = 0;
  private hidden = false;

  /** Start counting a new set; `hidden` is whether the tab is hidden as it starts. */
  reset(hidden: boolean): void {
    this.frames = 0;
    this.seconds = 0;
    this.hidden = hidden;
  }

  markHidden(): void {
    this.hidden = true;
  }

  /** One drawn frame, `gap` seconds after the one before, counted only while playing in a visible tab. */
  count(gap: number, playing: boolean, visible: boolean): void {
    if (playing && visible && gap > 0 && gap < MAX_FRAME_GAP_S) {
      this.frames += 1;
      this.seconds += gap;
    }
  }

  /** Frame rate and visibility of the current set so far. */
  read(): Playback {
    const fps = this.seconds > 0 ? this.frames / this.seconds : 0;
    return { fps: Math.round(Math.min(fps, 1000) * 100) / 100, hidden: this.hidden, frames: this.frames };
  }
}

export interface FrameStats {
  frames: number;
  calls: number;
  triangles: number;
  tickMs: number;
  firstAt: number;
  lastAt: number;
}

const ZERO: FrameStats = { frames: 0, calls: 0, triangles: 0, tickMs: 0, firstAt: 0, lastAt: 0 };

/** The benchmark's totals: frames drawn, draw calls, triangles, ms in the frame loop, first and last frame. */
export class FrameCounter {
  private stats: FrameStats = { ...ZERO };

  /** Draw calls and triangles of one renderer.render() (three resets its counts at each). */
  addRender(calls: number, triangles: number): void {
    this.stats.calls += calls;
    this.stats.triangles += triangles;
  }

  /** One frame of the loop, `started` and `done` from performance.now(). */
  addFrame(started: number, done: number): void {
    this.stats.frames += 1;
    this.stats.tickMs += done - started;
    if (!this.stats.firstAt) this.stats.firstAt = done;
    this.stats.lastAt = done;
  }

  /** Totals since the last call. */
  take(): FrameStats {
    const out = this.stats;
    this.stats = { ...ZERO };
    return out;
  }
}
