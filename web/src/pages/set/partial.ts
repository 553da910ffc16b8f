// The ranking in progress and its loop count, kept in localStorage: a reload or a second tab of
// the same set finds them. A failing storage costs only this safety net, never the answer.
import { initialRanking, restoreRanking, type RankingState } from "../../lib/ranking";
import type { AssignedSet } from "../../lib/types";

export interface PerSet {
  setId: string;
  ranking: RankingState;
  /** Loops finished in this page (the stage's clock, which a reload restarts). */
  loops: number;
  /** Loops finished before a reload (or in another tab), restored with the ranking. */
  loopsBefore: number;
}

export function fresh(set: AssignedSet, key: string | null): PerSet {
  const labels = set.stimuli.map((s) => s.label);
  const stored = key ? readPartial(key) : null;
  const ranking = stored ? restoreRanking(labels, stored) : initialRanking(labels);
  return { setId: set.set_id, ranking, loops: 0, loopsBefore: key ? readLoops(key) : 0 };
}

export function readPartial(key: string): unknown[] | null {
  try {
    const v = JSON.parse(localStorage.getItem(key) ?? "null") as { ranked?: unknown } | null;
    return v && Array.isArray(v.ranked) ? v.ranked : null;
  } catch {
    return null;
  }
}

export function writePartial(key: string | null, ranking: RankingState): void {
  if (!key) return;
  try {
    localStorage.setItem(key, JSON.stringify({ ranked: ranking.ranked }));
  } catch {
    // A full or blocked storage only costs the reload safety net, never the answer itself.
  }
}

// Loops have their own key: a loop finishing in one tab must never write a ranking the other tab
// has moved on from (the ranking key is written by the participant's own changes only).
export const loopsKey = (key: string) => `${key}:loops`;

export function readLoops(key: string): number {
  const n = Number(localStorage.getItem(loopsKey(key)));
  return Number.isInteger(n) && n > 0 ? n : 0;
}

export function writeLoops(key: string | null, loops: number): void {
  if (!key) return;
  try {
    // Two tabs play the same set: keep the larger count.
    localStorage.setItem(loopsKey(key), String(Math.max(loops, readLoops(key))));
  } catch {
    // As above: only the reload safety net.
  }
}

export function clearPartial(key: string | null): void {
  if (!key) return;
  localStorage.removeItem(key);
  localStorage.removeItem(loopsKey(key));
}
