// The participant's survey: consent -> instructions (+ practice) -> every assigned set in order
// -> feedback -> completion. Answers go through the retry queue; the stage after a reload is
// worked out from the server's record plus whatever is still queued.
import { useCallback, useEffect, useMemo, useRef, useState } from "react";
import { api, ApiError, sendQueueItem } from "../lib/api";
import { flattenAssignment, type SetStep } from "../lib/flow";
import { browserFlusherEnv, Flusher } from "../lib/flusher";
import { prolificIds, speedMultiplier } from "../lib/params";
import { RetryQueue } from "../lib/queue";
import {
  feedbackKey,
  loadSession,
  partialKey,
  rankingKey,
  resumeStage,
  saveSession,
  type Stage,
  type StoredSession,
} from "../lib/session";
import { TabSync, type TabMessage } from "../lib/sync";
import type { CompletionResult, ParticipantState, SurveyInfo } from "../lib/types";
import { texts } from "../texts";
import { preloadSet } from "../viewer/loader";
import { Completion } from "./Completion";
import { Feedback } from "./Feedback";
import { Instructions } from "./Instructions";
import { SetPage, type SetAnswer } from "./SetPage";
import { Welcome } from "./Welcome";

type View = Stage | { kind: "loading" } | { kind: "welcome" } | { kind: "training" } | { kind: "error"; message: string };

function stageOrder(v: View): number {
  switch (v.kind) {
    case "set":
      return 10 + v.index;
    case "feedback":
      return 100000;
    case "finishing":
      return 100001;
    case "done":
      return 100002;
    default:
      return 0;
  }
}

export function Participant({ surveyId }: { surveyId: string }) {
  const storage = window.localStorage;
  const queue = useMemo(() => new RetryQueue(storage, surveyId), [storage, surveyId]);
  const speed = useMemo(() => speedMultiplier(window.location.search), []);
  const [survey, setSurvey] = useState<SurveyInfo | null>(null);
  const [session, setSessionState] = useState<StoredSession | null>(null);
  const [view, setView] = useState<View>({ kind: "loading" });
  const [pending, setPending] = useState(() => queue.pending().length);
  const [rejected, setRejected] = useState<string | null>(null);
  const [online, setOnline] = useState(navigator.onLine);
  const [otherTab, setOtherTab] = useState(false);
  // Sections whose "the question changes" page has been seen in this tab.
  const [introSeen, setIntroSeen] = useState<ReadonlySet<string>>(() => new Set());
  const viewRef = useRef(view);
  useEffect(() => {
    viewRef.current = view;
  }, [view]);
  const flusherRef = useRef<Flusher | null>(null);
  const syncRef = useRef<TabSync | null>(null);
  const kick = useCallback(() => flusherRef.current?.kick() ?? Promise.resolve(), []);
  const post = useCallback((m: TabMessage) => syncRef.current?.post(m), []);

  const steps: SetStep[] = useMemo(() => (session ? flattenAssignment(session.assignment) : []), [session]);

  // Fetch what comes next while the participant reads: the practice set and the first set download
  // during the instructions, so they play as soon as they are opened.
  const firstSet = steps[0]?.set ?? null;
  useEffect(() => {
    if (view.kind !== "instructions") return;
    if (survey?.training) preloadSet(survey.training.stimuli.map((s) => s.url));
    if (firstSet) preloadSet(firstSet.stimuli.map((s) => s.url));
  }, [view.kind, survey, firstSet]);

  const setSession = useCallback(
    (s: StoredSession) => {
      saveSession(storage, surveyId, s);
      setSessionState(s);
    },
    [storage, surveyId],
  );

  const refreshQueueState = useCallback(() => {
    setPending(queue.pending().length);
    const r = queue.rejected()[0];
    setRejected(r?.rejected ? r.rejected.message : null);
  }, [queue]);

  // Move forward only: another tab (or a late server answer) must never send this tab back.
  const advanceTo = useCallback((next: View) => {
    if (stageOrder(next) >= stageOrder(viewRef.current) || viewRef.current.kind === "loading") setView(next);
  }, []);

  const resume = useCallback(
    async (s: StoredSession, info: SurveyInfo): Promise<View> => {
      let server: ParticipantState | null = null;
      try {
        server = await api.participant(s.participantId, s.token);
      } catch (err) {
        // Unknown participant or a token the server no longer accepts: start over cleanly.
        if (err instanceof ApiError && (err.status === 401 || err.status === 403 || err.status === 404)) return { kind: "welcome" };
        // Offline or a server error: the stored assignment and the queue are enough to go on.
      }
      const assignment = server?.assignment ?? s.assignment;
      const current = { ...s, assignment };
      return resumeStage(flattenAssignment(assignment), server, queue.pending(), current, info.feedback.length > 0);
    },
    [queue],
  );

  useEffect(() => {
    let cancelled = false;
    (async () => {
      try {
        const info = await api.survey(surveyId);
        if (cancelled) return;
        setSurvey(info);
        const s = loadSession(storage, surveyId);
        if (!s) return setView({ kind: "welcome" });
        setSessionState(s);
        const v = await resume(s, info);
        if (!cancelled) setView(v);
      } catch (err) {
        if (!cancelled) setView({ kind: "error", message: err instanceof Error ? err.message : String(err) });
      }
    })();
    return () => {
      cancelled = true;
    };
  }, [surveyId, storage, resume]);

  useEffect(() => {
    const flusher = new Flusher(queue, sendQueueItem, browserFlusherEnv(`jitterlab-queue:${surveyId}`), refreshQueueState);
    flusherRef.current = flusher;
    void flusher.kick();
    const goOnline = () => {
      setOnline(true);
      void flusher.online();
    };
    const goOffline = () => setOnline(false);
    window.addEventListener("online", goOnline);
    window.addEventListener("offline", goOffline);
    return () => {
      window.removeEventListener("online", goOnline);
      window.removeEventListener("offline", goOffline);
      flusher.stop();
      flusherRef.current = null;
    };
  }, [queue, surveyId, refreshQueueState]);

  // Another tab answered or finished: follow it forward.
  const onTabMessage = useCallback(() => {
    const s = loadSession(storage, surveyId);
    if (!s || !survey) return;
    setSessionState(s);
    void resume(s, survey).then(advanceTo);
  }, [storage, surveyId, survey, resume, advanceTo]);
  const onTabMessageRef = useRef(onTabMessage);
  useEffect(() => {
    onTabMessageRef.current = onTabMessage;
  }, [onTabMessage]);
  useEffect(() => {
    const sync = new TabSync(surveyId, (m) => {
      // Another tab of this survey is open: say so, and answer a newcomer so it knows too.
      if (m.type === "hello" || m.type === "here") setOtherTab(true);
      if (m.type === "hello") sync.post({ type: "here" });
      if (m.type === "progress" || m.type === "completed") onTabMessageRef.current();
    });
    syncRef.current = sync;
    sync.post({ type: "hello" });
    return () => {
      sync.close();
      syncRef.current = null;
    };
  }, [surveyId]);

  const start = async () => {
    if (!survey) return;
    // Another tab may have created the participant meanwhile; never make a second one.
    const existing = loadSession(storage, surveyId);
    if (existing) {
      setSessionState(existing);
      setView(await resume(existing, survey));
      return;
    }
    const created = await api.createParticipant(surveyId, { ...prolificIds(window.location.search) });
    setSession({
      participantId: created.participant_id,
      token: created.token,
      instructionsDone: false,
      completion: null,
      assignment: created.assignment,
    });
    setView({ kind: "instructions" });
  };

  const begin = () => {
    if (!session) return;
    setSession({ ...session, instructionsDone: true });
    setView({ kind: "set", index: 0 });
  };

  const answer = (step: SetStep, a: SetAnswer) => {
    if (!session || !survey) return;
    queue.enqueue({
      key: rankingKey(session.participantId, step.set.set_id),
      method: "PUT",
      url: api.rankingUrl(session.participantId, step.set.set_id),
      token: session.token,
      body: a,
    });
    refreshQueueState();
    const progress: TabMessage = { type: "progress", participantId: session.participantId };
    void kick().then(() => post(progress));
    post(progress);
    // Sets are answered in assignment order, so the next one is simply the following step.
    const nextIndex = step.index + 1;
    if (nextIndex < steps.length) setView({ kind: "set", index: nextIndex });
    else setView(survey.feedback.length > 0 ? { kind: "feedback" } : { kind: "finishing" });
  };

  const giveFeedback = (answers: Record<string, string | number>) => {
    if (!session) return;
    queue.enqueue({
      key: feedbackKey(session.participantId),
      method: "PUT",
      url: api.feedbackUrl(session.participantId),
      token: session.token,
      body: { answers },
    });
    refreshQueueState();
    void kick();
    setView({ kind: "finishing" });
  };

  useFinishing(view.kind === "finishing", session, queue, kick, (completion) => {
    if (!session) return;
    setSession({ ...session, completion });
    post({ type: "completed", participantId: session.participantId });
    setView({ kind: "done", completion });
  });

  const banner = (
    <>
      {otherTab ? (
        <p className="banner subtle" role="status" data-testid="other-tab">
          {texts.otherTab}
        </p>
      ) : null}
      {!online ? (
        <p className="banner" role="status">
          {texts.offline}
        </p>
      ) : null}
      {pending > 0 && view.kind !== "finishing" ? (
        <p className="banner subtle" role="status" data-testid="pending">
          {texts.pendingAnswers(pending)}
        </p>
      ) : null}
      {rejected ? (
        <p className="banner error" role="alert">
          {texts.rejectedAnswer(rejected)}
        </p>
      ) : null}
    </>
  );

  if (view.kind === "loading") return <p className="page">{texts.loading}</p>;
  if (view.kind === "error") {
    return (
      <main className="page narrow" role="alert">
        <p>{texts.loadFailed(view.message)}</p>
        <button type="button" onClick={() => window.location.reload()}>
          {texts.retry}
        </button>
      </main>
    );
  }
  if (!survey) return null;
  if (view.kind === "welcome") return <Welcome survey={survey} onStart={start} />;
  if (view.kind === "instructions") {
    return (
      <>
        {banner}
        <Instructions survey={survey} onTraining={survey.training ? () => setView({ kind: "training" }) : null} onBegin={begin} />
      </>
    );
  }
  if (view.kind === "training" && survey.training) {
    const criterion = steps[0]?.criterion ?? "";
    return (
      <div className="shell">
        {banner}
        <SetPage
        set={survey.training}
        heading=""
        criterion={criterion}
        note={texts.trainingNote}
        progressLabel={texts.trainingHeading}
        progress={0}
        nextSet={steps[0]?.set ?? null}
        speedMultiplier={speed}
        storageKey={session ? partialKey(surveyId, session.participantId, survey.training.set_id) : null}
        bounds={survey.bounds?.[survey.training.set_id]}
        onNext={begin}
      />
      </div>
    );
  }
  if (view.kind === "set") {
    const step = steps[view.index];
    if (!step) return null;
    return (
      <div className="shell">
        {banner}
        <SetPage
          set={step.set}
          heading={step.sectionTitle}
          criterion={step.criterion}
          progressLabel={texts.progress(step.index + 1, steps.length)}
          progress={step.index / steps.length}
          nextSet={steps[view.index + 1]?.set ?? null}
          speedMultiplier={speed}
          storageKey={session ? partialKey(surveyId, session.participantId, step.set.set_id) : null}
          intro={
            step.startsSection && step.index > 0 && !introSeen.has(step.sectionId)
              ? { title: step.sectionTitle, onDone: () => setIntroSeen((s) => new Set([...s, step.sectionId])) }
              : null
          }
          bounds={survey.bounds?.[step.set.set_id]}
          onNext={(a) => answer(step, a)}
        />
      </div>
    );
  }
  if (view.kind === "feedback") {
    return (
      <>
        {banner}
        <Feedback questions={survey.feedback} onSubmit={giveFeedback} />
      </>
    );
  }
  if (view.kind === "finishing") {
    return (
      <main className="page narrow">
        {banner}
        <p role="status">{texts.finishing}</p>
        {pending > 0 ? <p className="muted">{texts.pendingAnswers(pending)}</p> : null}
      </main>
    );
  }
  if (view.kind === "done") return <Completion survey={survey} completion={view.completion} />;
  return null;
}

/** While finishing: wait until the queue is empty, then ask the server for the completion code. */
function useFinishing(
  active: boolean,
  session: StoredSession | null,
  queue: RetryQueue,
  kick: () => Promise<void>,
  onDone: (c: CompletionResult) => void,
) {
  const onDoneRef = useRef(onDone);
  useEffect(() => {
    onDoneRef.current = onDone;
  }, [onDone]);
  useEffect(() => {
    if (!active || !session) return;
    let cancelled = false;
    let timer = 0;
    let attempts = 0;
    const step = async () => {
      if (cancelled) return;
      await kick();
      const waiting = queue.pending().filter((q) => q.key.startsWith(`${session.participantId}/`));
      if (waiting.length === 0) {
        try {
          const c = await api.complete(session.participantId, session.token);
          if (!cancelled) onDoneRef.current(c);
          return;
        } catch {
          // A network cut or a 5xx: keep trying; a 409 lists missing sets, which the queue is
          // still delivering or has shown as refused.
        }
      }
      attempts += 1;
      timer = window.setTimeout(step, Math.min(1000 * 2 ** Math.min(attempts, 5), 30000));
    };
    void step();
    const wake = () => {
      window.clearTimeout(timer);
      void step();
    };
    window.addEventListener("online", wake);
    return () => {
      cancelled = true;
      window.clearTimeout(timer);
      window.removeEventListener("online", wake);
    };
  }, [active, session, queue, kick]);
}
