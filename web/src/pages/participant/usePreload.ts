// Fetch what comes next while the participant reads: the practice set and the first set download
// during the instructions, so they play as soon as they are opened. Preloading is only a download:
// the quality signals time a set from its first frame on screen, never from its fetch.
import { useEffect } from "react";
import type { AssignedSet } from "../../lib/types";
import { preloadSet } from "../../viewer/loader";

export function usePreload(
  active: boolean,
  sets: readonly (AssignedSet | null | undefined)[],
  preload: (urls: string[]) => void = preloadSet,
): void {
  const urls = sets.flatMap((s) => (s ? [s.stimuli.map((x) => x.url)] : []));
  const key = JSON.stringify(urls);
  useEffect(() => {
    if (!active) return;
    for (const u of JSON.parse(key) as string[][]) preload(u);
  }, [active, key, preload]);
}
