// A set's ranking in progress and the loops watched of it: reset for each new set, written through
// on each change the participant makes, and following the same set ranked in another tab.
import { useCallback, useEffect, useState } from "react";
import { restoreRanking, type RankingState } from "../../lib/ranking";
import type { AssignedSet } from "../../lib/types";
import { fresh, readPartial, writeLoops, writePartial, type PerSet } from "./partial";

export interface SetRanking {
  current: PerSet;
  rank: (ranking: RankingState) => void;
  onLoop: (loops: number) => void;
  watchedLoops: number;
}

export function useSetRanking(set: AssignedSet, key: string | null): SetRanking {
  const [perSet, setPerSet] = useState<PerSet>(() => fresh(set, key));
  // A new set resets the ranking during render, so the old set's answer is never shown with it.
  let current = perSet;
  if (perSet.setId !== set.set_id) {
    current = fresh(set, key);
    setPerSet(current);
  }
  // Each change the participant makes is written through (never a change that came from the
  // other tab, which would echo back and forth), so a reload or a second tab finds the ranking.
  const rank = (ranking: RankingState) => {
    setPerSet({ ...current, ranking });
    writePartial(key, ranking);
  };
  useEffect(() => {
    if (!key) return;
    const onStorage = (e: StorageEvent) => {
      if (e.key !== key || e.newValue === null) return;
      const stored = readPartial(key);
      if (!stored) return;
      setPerSet((p) => (p.setId === set.set_id ? { ...p, ranking: restoreRanking(p.ranking.labels, stored) } : p));
    };
    window.addEventListener("storage", onStorage);
    return () => window.removeEventListener("storage", onStorage);
  }, [key, set.set_id]);
  const onLoop = useCallback(
    (loops: number) => setPerSet((p) => (p.setId === set.set_id ? { ...p, loops } : p)),
    [set.set_id],
  );
  // Each finished loop is written through, so a reload keeps the count (and does not ask for another
  // loop before Next).
  const watchedLoops = current.loopsBefore + current.loops;
  useEffect(() => {
    if (current.loops > 0) writeLoops(key, watchedLoops);
  }, [key, current.loops, watchedLoops]);
  return { current, rank, onLoop, watchedLoops };
}
