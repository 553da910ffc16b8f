// Ranking state of one set. A set starts with every label unranked, so each rank the server
// receives was placed on purpose; a pre-filled A..F order would record "no opinion" as a ranking
// biased toward screen position.

export interface RankingState {
  /** Labels placed so far, best first. */
  readonly ranked: readonly string[];
  /** Labels not placed yet, in screen order. */
  readonly unranked: readonly string[];
  /** Every label of the set, in screen order (A..F). */
  readonly labels: readonly string[];
}

export function initialRanking(labels: readonly string[]): RankingState {
  if (new Set(labels).size !== labels.length) {
    throw new Error(`labels must be unique, got ${labels.join(",")}`);
  }
  return { ranked: [], unranked: [...labels], labels: [...labels] };
}

function requireLabel(state: RankingState, label: string): void {
  if (!state.labels.includes(label)) {
    throw new Error(`unknown label ${label}; the set has ${state.labels.join(",")}`);
  }
}

/** Place an unranked label at `index` of the ranked list (default: the next free rank). */
export function place(state: RankingState, label: string, index?: number): RankingState {
  requireLabel(state, label);
  if (!state.unranked.includes(label)) return moveTo(state, label, index ?? state.ranked.length - 1);
  const at = clampIndex(index ?? state.ranked.length, state.ranked.length);
  const ranked = [...state.ranked];
  ranked.splice(at, 0, label);
  return { ...state, ranked, unranked: state.unranked.filter((l) => l !== label) };
}

/** Send a ranked label back to the unranked pool, which keeps screen order. */
export function unplace(state: RankingState, label: string): RankingState {
  requireLabel(state, label);
  if (!state.ranked.includes(label)) return state;
  const unranked = state.labels.filter((l) => l === label || state.unranked.includes(l));
  return { ...state, ranked: state.ranked.filter((l) => l !== label), unranked };
}

/** Move a ranked label to another rank (0 = best). */
export function moveTo(state: RankingState, label: string, index: number): RankingState {
  requireLabel(state, label);
  const from = state.ranked.indexOf(label);
  if (from < 0) return place(state, label, index);
  const ranked = [...state.ranked];
  ranked.splice(from, 1);
  ranked.splice(clampIndex(index, ranked.length), 0, label);
  return { ...state, ranked };
}

export function isComplete(state: RankingState): boolean {
  return state.unranked.length === 0 && state.ranked.length === state.labels.length;
}

/** Restore a state from a stored ranking, refusing one that is not a permutation of the labels. */
export function fromRanking(labels: readonly string[], ranking: readonly string[]): RankingState {
  const sorted = [...ranking].sort().join(",");
  if (sorted !== [...labels].sort().join(",")) {
    throw new Error(`ranking ${ranking.join(",")} is not a permutation of ${labels.join(",")}`);
  }
  return { ranked: [...ranking], unranked: [], labels: [...labels] };
}

function clampIndex(index: number, length: number): number {
  if (!Number.isInteger(index)) throw new Error(`index must be an integer, got ${index}`);
  return Math.max(0, Math.min(index, length));
}

/**
 * A partial ranking as stored while the participant works (reload, second tab): labels the set
 * does not have are dropped, duplicates kept once, the rest unranked in screen order.
 */
export function restoreRanking(labels: readonly string[], ranked: readonly unknown[]): RankingState {
  const keep = [...new Set(ranked.filter((l): l is string => typeof l === "string" && labels.includes(l)))];
  return { ranked: keep, unranked: labels.filter((l) => !keep.includes(l)), labels: [...labels] };
}
