// One set: the six characters, the playback controls and the ranking. The page stays mounted
// from set to set so the canvas (one WebGL context) lives for the whole survey.
import { useCallback, useEffect, useRef, useState } from "react";
import { ProgressBar } from "../components/ProgressBar";
import { RankingBoard } from "../components/RankingBoard";
import { Viewer } from "../components/Viewer";
import { initialRanking, isComplete, restoreRanking, type RankingState } from "../lib/ranking";
import type { AssignedSet } from "../lib/types";
import { texts } from "../texts";
import { loadSet, preloadSet } from "../viewer/loader";
import type { SetBounds } from "../viewer/layout";
import type { LaneSpec, Playback } from "../viewer/stage";

export interface SetAnswer {
  ranking: string[];
  seconds_on_set: number;
  loops_watched: number;
  /** The frame rate the participant actually saw (jitter perception depends on it). */
  playback?: Playback;
}

interface Props {
  set: AssignedSet;
  heading: string;
  criterion: string;
  progressLabel: string;
  progress: number;
  nextSet: AssignedSet | null;
  speedMultiplier: number;
  onNext: (answer: SetAnswer) => void;
  note?: string;
  bounds?: SetBounds | null;
  /** localStorage key for the ranking in progress (kept across a reload and shared with a second tab). */
  storageKey?: string | null;
  /** The criterion changed: say so before this set plays (the set loads meanwhile). */
  intro?: { title: string; onDone: () => void } | null;
}

interface PerSet {
  setId: string;
  ranking: RankingState;
  /** Loops finished in this page (the stage's clock, which a reload restarts). */
  loops: number;
  /** Loops finished before a reload (or in another tab), restored with the ranking. */
  loopsBefore: number;
}

function fresh(set: AssignedSet, key: string | null): PerSet {
  const labels = set.stimuli.map((s) => s.label);
  const stored = key ? readPartial(key) : null;
  const ranking = stored ? restoreRanking(labels, stored) : initialRanking(labels);
  return { setId: set.set_id, ranking, loops: 0, loopsBefore: key ? readLoops(key) : 0 };
}

function readPartial(key: string): unknown[] | null {
  try {
    const v = JSON.parse(localStorage.getItem(key) ?? "null") as { ranked?: unknown } | null;
    return v && Array.isArray(v.ranked) ? v.ranked : null;
  } catch {
    return null;
  }
}

function writePartial(key: string | null, ranking: RankingState): void {
  if (!key) return;
  try {
    localStorage.setItem(key, JSON.stringify({ ranked: ranking.ranked }));
  } catch {
    // A full or blocked storage only costs the reload safety net, never the answer itself.
  }
}

// Loops have their own key: a loop finishing in one tab must never write a ranking the other tab
// has moved on from (the ranking key is written by the participant's own changes only).
const loopsKey = (key: string) => `${key}:loops`;

function readLoops(key: string): number {
  const n = Number(localStorage.getItem(loopsKey(key)));
  return Number.isInteger(n) && n > 0 ? n : 0;
}

function writeLoops(key: string | null, loops: number): void {
  if (!key) return;
  try {
    // Two tabs play the same set: keep the larger count.
    localStorage.setItem(loopsKey(key), String(Math.max(loops, readLoops(key))));
  } catch {
    // As above: only the reload safety net.
  }
}

export function SetPage(props: Props) {
  const { set, nextSet, speedMultiplier, onNext } = props;
  const key = props.storageKey ?? null;
  const [perSet, setPerSet] = useState<PerSet>(() => fresh(set, key));
  // Each change the participant makes is written through (never a change that came from the
  // other tab, which would echo back and forth), so a reload or a second tab finds the ranking.
  const rank = (ranking: RankingState) => {
    setPerSet({ ...current, ranking });
    writePartial(key, ranking);
  };

  // Results are tagged with their set id, so nothing from the previous set shows while the next loads.
  const [result, setResult] = useState<{ setId: string; lanes?: LaneSpec[]; error?: string } | null>(null);
  const [loadedState, setLoaded] = useState<{ setId: string; fraction: number }>({ setId: "", fraction: 0 });
  const [attempt, setAttempt] = useState(0);
  const shownAt = useRef(0);
  const playbackRef = useRef<(() => Playback) | null>(null);

  // A new set resets the ranking during render, so the old set's answer is never shown with it.
  let current = perSet;
  if (perSet.setId !== set.set_id) {
    current = fresh(set, key);
    setPerSet(current);
  }

  // The same set ranked in another tab: follow it.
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

  useEffect(() => {
    let cancelled = false;
    const setId = set.set_id;
    const urls = set.stimuli.map((s) => s.url);
    loadSet(urls, (fraction) => !cancelled && setLoaded({ setId, fraction }))
      .then((gltfs) => {
        if (cancelled) return;
        const lanes = set.stimuli.map((s, i): LaneSpec => ({
          label: s.label,
          layers: [{ gltf: gltfs[i], look: "default", source: s.url }],
        }));
        setResult({ setId, lanes });
        shownAt.current = performance.now();
        if (nextSet) preloadSet(nextSet.stimuli.map((s) => s.url));
      })
      .catch((err: unknown) => {
        if (!cancelled) setResult({ setId, error: err instanceof Error ? err.message : String(err) });
      });
    return () => {
      cancelled = true;
    };
  }, [set, nextSet, attempt]);

  const intro = props.intro ?? null;
  // While the section's intro is open the characters wait (they start from the beginning after it).
  const lanes = result?.setId === set.set_id && !intro ? (result.lanes ?? null) : null;
  const error = result?.setId === set.set_id ? (result.error ?? null) : null;
  const loaded = loadedState.setId === set.set_id ? loadedState.fraction : 0;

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

  const complete = isComplete(current.ranking);
  const watched = watchedLoops >= 1;
  const submit = () => {
    // The answer goes to the retry queue (kept there until the server has it); the draft can go.
    if (key) {
      localStorage.removeItem(key);
      localStorage.removeItem(loopsKey(key));
    }
    onNext({
      ranking: [...current.ranking.ranked],
      seconds_on_set: Math.round((performance.now() - shownAt.current) / 100) / 10,
      loops_watched: watchedLoops,
      playback: playbackRef.current?.() ?? undefined,
    });
  };

  if (intro) {
    return (
      <main className="page narrow section-intro" data-set-id={set.set_id}>
        <h1>{texts.sectionIntro(intro.title)}</h1>
        <p>{texts.sectionIntroBody}</p>
        <p className="criterion-box">{props.criterion}</p>
        <button type="button" className="primary" onClick={intro.onDone}>
          {texts.sectionIntroContinue}
        </button>
      </main>
    );
  }

  return (
    <main className="page set-page" data-set-id={set.set_id}>
      <header className="set-header">
        <ProgressBar value={props.progress} label={props.progressLabel} />
        {props.heading ? <p className="section-title">{props.heading}</p> : null}
        <h1 className="criterion">{props.criterion}</h1>
        {props.note ? <p className="muted">{props.note}</p> : null}
      </header>
      <div className="set-body">
        <div className="stage-wrap">
          <Viewer lanes={lanes} bounds={props.bounds ?? null} onLoop={onLoop} speedMultiplier={speedMultiplier} setKey={set.set_id} playbackRef={playbackRef} />
          {!lanes && !error ? (
            <div className="stage-overlay">
              <ProgressBar value={loaded} label={texts.loadingSet(Math.round(loaded * 100))} />
            </div>
          ) : null}
          {error ? (
            <div className="stage-overlay" role="alert">
              <p>
                {texts.loadSetFailed} {error}
              </p>
              <button
                type="button"
                onClick={() => {
                  setResult(null);
                  setAttempt((a) => a + 1);
                }}
              >
                {texts.retry}
              </button>
            </div>
          ) : null}
        </div>
        <aside className="side">
          <RankingBoard state={current.ranking} onChange={rank} />
          <p className="status" aria-live="polite" data-testid="loops">
            {watched ? texts.loopsWatched(watchedLoops) : texts.watchOnce}
          </p>
          {!complete ? <p className="muted">{texts.rankAllSix(current.ranking.labels.length)}</p> : null}
          <button type="button" className="primary next" disabled={!complete || !watched || !lanes} onClick={submit}>
            {texts.next}
          </button>
        </aside>
      </div>
    </main>
  );
}
