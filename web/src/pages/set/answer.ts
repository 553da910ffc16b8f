// What goes to the server with a set's ranking: the order, and how the set was watched.
import type { Playback } from "../../viewer/stage";

export interface SetAnswer {
  ranking: string[];
  /** Seconds from the set's characters being ready to the answer. */
  seconds_on_set: number;
  /** Seconds from the first frame with every character on screen to the answer (null: never drawn). */
  seconds_shown: number | null;
  loops_watched: number;
  /** The playback rate the set was watched at (1 unless the config allows `jl_speed`). */
  speed: number;
  /** The frame rate the participant actually saw (jitter perception depends on it). */
  playback?: Playback;
}

export interface Watched {
  ranked: readonly string[];
  now: number;
  readyAt: number;
  shownAt: number | null;
  loops: number;
  speed: number;
  playback?: Playback;
}

const tenths = (ms: number) => Math.round(ms / 100) / 10;

export function setAnswer(w: Watched): SetAnswer {
  return {
    ranking: [...w.ranked],
    seconds_on_set: tenths(w.now - w.readyAt),
    seconds_shown: w.shownAt === null ? null : tenths(w.now - w.shownAt),
    loops_watched: w.loops,
    speed: w.speed,
    playback: w.playback,
  };
}
