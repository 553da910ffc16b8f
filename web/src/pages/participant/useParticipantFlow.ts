// The participant's survey as state: the survey, this browser's session, the view, and the hooks
// that keep them current (the page load, the retry queue, the other tabs, the finishing call).
import { useCallback, useEffect, useMemo, useRef, useState } from "react";
import { flattenAssignment, type SetStep } from "../../lib/flow";
import { speedMultiplier } from "../../lib/params";
import { RetryQueue } from "../../lib/queue";
import { loadSession, saveSession, type StoredSession } from "../../lib/session";
import type { SurveyInfo } from "../../lib/types";
import type { FlowState } from "./actions";
import { resumeView } from "./resume";
import { useFinishing } from "./useFinishing";
import { useFlusher } from "./useFlusher";
import { usePreload } from "./usePreload";
import { useQueueState } from "./useQueueState";
import { useSurveyLoad } from "./useSurveyLoad";
import { useTabSync } from "./useTabSync";
import { isForward, type View } from "./view";

export interface Flow extends FlowState {
  view: View;
  speed: number;
  pending: number;
  rejected: string | null;
  online: boolean;
  otherTab: boolean;
}

export function useParticipantFlow(surveyId: string): Flow {
  const storage = window.localStorage;
  const queue = useMemo(() => new RetryQueue(storage, surveyId), [storage, surveyId]);
  const [survey, setSurvey] = useState<SurveyInfo | null>(null);
  const [session, showSession] = useState<StoredSession | null>(null);
  const [view, setView] = useState<View>({ kind: "loading" });
  const viewRef = useRef(view);
  useEffect(() => {
    viewRef.current = view;
  }, [view]);
  // jl_speed plays faster only where the survey's config allows it (its browser tests), never in a study.
  const speed = useMemo(() => (survey?.allow_speed ? speedMultiplier(window.location.search) : 1), [survey]);
  const steps: SetStep[] = useMemo(() => (session ? flattenAssignment(session.assignment) : []), [session]);
  const saveAndShow = useCallback((s: StoredSession) => {
    saveSession(storage, surveyId, s);
    showSession(s);
  }, [storage, surveyId]);

  const { pending, rejected, refresh } = useQueueState(queue);
  const { online, kick } = useFlusher(queue, surveyId, refresh);
  useSurveyLoad(surveyId, storage, queue, { setSurvey, setSession: showSession, setView });
  // Another tab answered or finished: follow it forward.
  const onTabProgress = useCallback(() => {
    const s = loadSession(storage, surveyId);
    if (!s || !survey) return;
    showSession(s);
    void resumeView(s, survey, queue).then((next) => isForward(next, viewRef.current) && setView(next));
  }, [storage, surveyId, survey, queue]);
  const { otherTab, post } = useTabSync(surveyId, onTabProgress);
  usePreload(view.kind === "instructions", [survey?.training, steps[0]?.set]);
  useFinishing(view.kind === "finishing", session, queue, kick, (completion) => {
    if (!session) return;
    saveAndShow({ ...session, completion });
    post({ type: "completed", participantId: session.participantId });
    setView({ kind: "done", completion });
  });
  return { surveyId, storage, queue, survey, session, steps, saveSession: saveAndShow, showSession, setView,
    refresh, kick, post, view, speed, pending, rejected, online, otherTab };
}
