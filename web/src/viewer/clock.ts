// One clock for all six characters: every rendered frame reads the same time from it, so the
// characters can never drift apart (the thesis's survey played six separate videos).

export class SharedClock {
  /** Current animation time in seconds, in [0, duration). */
  time = 0;
  playing = true;
  speed = 1;
  /** Complete passes through the clip since the set started. */
  loops = 0;
  /** Seconds of clip played since the last restart; a restart does not undo finished loops. */
  private played = 0;

  constructor(readonly duration: number) {
    if (!(duration > 0) || !Number.isFinite(duration)) {
      throw new Error(`duration must be a positive number of seconds, got ${duration}`);
    }
  }

  /**
   * Advance by `dt` wall-clock seconds. Returns true when this step finished a loop.
   * `dt` is scaled by the playback speed; a paused clock does not move.
   */
  advance(dt: number): boolean {
    if (!(dt >= 0)) throw new Error(`dt must be >= 0, got ${dt}`);
    if (!this.playing || dt === 0) return false;
    const step = dt * this.speed;
    const before = Math.floor(this.played / this.duration);
    this.played += step;
    this.time = (this.time + step) % this.duration;
    const finished = Math.floor(this.played / this.duration) - before;
    this.loops += finished;
    return finished > 0;
  }

  restart(): void {
    this.time = 0;
    this.played = 0;
  }
}
