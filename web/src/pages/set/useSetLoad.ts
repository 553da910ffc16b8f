// Loading a set's characters (with progress), a retry after a failure, and preloading the next set
// once this one is ready.
import { useEffect, useState } from "react";
import type { AssignedSet } from "../../lib/types";
import { loadSet, preloadSet } from "../../viewer/loader";
import type { LaneSpec } from "../../viewer/stage";

export interface SetLoad {
  lanes: LaneSpec[] | null;
  error: string | null;
  loaded: number;
  /** performance.now() when the set's characters were ready (0 before). */
  readyAt: number;
  retry: () => void;
}

export interface Loader {
  load: typeof loadSet;
  preload: (urls: string[]) => void;
}

const three: Loader = { load: loadSet, preload: preloadSet };

export function useSetLoad(set: AssignedSet, nextSet: AssignedSet | null, loader: Loader = three): SetLoad {
  // Results are tagged with their set id, so nothing from the previous set shows while the next loads.
  const [result, setResult] = useState<{ setId: string; lanes?: LaneSpec[]; error?: string; at?: number } | null>(null);
  const [loadedState, setLoaded] = useState<{ setId: string; fraction: number }>({ setId: "", fraction: 0 });
  const [attempt, setAttempt] = useState(0);
  useEffect(() => {
    let cancelled = false;
    const setId = set.set_id;
    const urls = set.stimuli.map((s) => s.url);
    loader.load(urls, (fraction) => !cancelled && setLoaded({ setId, fraction }))
      .then((gltfs) => {
        if (cancelled) return;
        const lanes = set.stimuli.map((s, i): LaneSpec => ({
          label: s.label,
          layers: [{ gltf: gltfs[i], look: "default", source: s.url }],
        }));
        setResult({ setId, lanes, at: performance.now() });
        if (nextSet) loader.preload(nextSet.stimuli.map((s) => s.url));
      })
      .catch((err: unknown) => {
        if (!cancelled) setResult({ setId, error: err instanceof Error ? err.message : String(err) });
      });
    return () => {
      cancelled = true;
    };
  }, [set, nextSet, attempt, loader]);
  const mine = result?.setId === set.set_id ? result : null;
  return {
    lanes: mine?.lanes ?? null,
    error: mine?.error ?? null,
    readyAt: mine?.at ?? 0,
    loaded: loadedState.setId === set.set_id ? loadedState.fraction : 0,
    retry: () => {
      setResult(null);
      setAttempt((a) => a + 1);
    },
  };
}
