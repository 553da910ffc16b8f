// One set: the six characters, the playback controls and the ranking. The page stays mounted
// from set to set so the canvas (one WebGL context) lives for the whole survey.
import { useRef } from "react";
import { ProgressBar } from "../components/ProgressBar";
import { RankingBoard } from "../components/RankingBoard";
import { Viewer } from "../components/Viewer";
import { isComplete } from "../lib/ranking";
import type { AssignedSet } from "../lib/types";
import { texts } from "../texts";
import type { SetBounds } from "../viewer/layout";
import type { Playback } from "../viewer/stage";
import { setAnswer, type SetAnswer } from "./set/answer";
import { clearPartial } from "./set/partial";
import { SectionIntro, StageOverlay } from "./set/parts";
import { useSetLoad } from "./set/useSetLoad";
import { useSetRanking } from "./set/useSetRanking";

export type { SetAnswer } from "./set/answer";

export interface SetPageProps {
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

export function SetPage(props: SetPageProps) {
  const { set, nextSet, speedMultiplier, onNext } = props;
  const key = props.storageKey ?? null;
  const { current, rank, onLoop, watchedLoops } = useSetRanking(set, key);
  const load = useSetLoad(set, nextSet);
  const playbackRef = useRef<(() => Playback) | null>(null);
  const shownAtRef = useRef<(() => number | null) | null>(null);
  const intro = props.intro ?? null;
  // While the section's intro is open the characters wait (they start from the beginning after it).
  const lanes = intro ? null : load.lanes;
  const complete = isComplete(current.ranking);
  const watched = watchedLoops >= 1;
  const submit = () => {
    // The answer goes to the retry queue (kept there until the server has it); the draft can go.
    clearPartial(key);
    onNext(setAnswer({ ranked: current.ranking.ranked, now: performance.now(), readyAt: load.readyAt,
      shownAt: shownAtRef.current?.() ?? null, loops: watchedLoops, speed: speedMultiplier,
      playback: playbackRef.current?.() ?? undefined }));
  };
  if (intro) return <SectionIntro setId={set.set_id} title={intro.title} criterion={props.criterion} onDone={intro.onDone} />;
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
          <Viewer lanes={lanes} bounds={props.bounds ?? null} onLoop={onLoop} speedMultiplier={speedMultiplier}
            setKey={set.set_id} playbackRef={playbackRef} shownAtRef={shownAtRef} />
          <StageOverlay ready={lanes !== null} error={load.error} loaded={load.loaded} onRetry={load.retry} />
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
