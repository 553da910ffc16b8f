// The props of the one SetPage the survey keeps mounted: the practice set or the current set.
import { partialKey } from "../../lib/session";
import { texts } from "../../texts";
import type { SetAnswer, SetPageProps } from "../SetPage";
import { answer, begin } from "./actions";
import type { Flow } from "./useParticipantFlow";

export function setPageProps(
  flow: Flow,
  introSeen: ReadonlySet<string>,
  markSeen: (sectionId: string) => void,
): SetPageProps | null {
  const { view, survey, session, steps, surveyId } = flow;
  if (!survey) return null;
  const key = (setId: string) => (session ? partialKey(surveyId, session.participantId, setId) : null);
  if (view.kind === "training" && survey.training) {
    return { set: survey.training, heading: "", criterion: steps[0]?.criterion ?? "", note: texts.trainingNote,
      progressLabel: texts.trainingHeading, progress: 0, nextSet: steps[0]?.set ?? null, speedMultiplier: flow.speed,
      storageKey: key(survey.training.set_id), bounds: survey.bounds?.[survey.training.set_id],
      onNext: () => begin(flow) };
  }
  if (view.kind !== "set") return null;
  const step = steps[view.index];
  if (!step) return null;
  const showIntro = step.startsSection && step.index > 0 && !introSeen.has(step.sectionId);
  return { set: step.set, heading: step.sectionTitle, criterion: step.criterion,
    progressLabel: texts.progress(step.index + 1, steps.length), progress: step.index / steps.length,
    nextSet: steps[view.index + 1]?.set ?? null, speedMultiplier: flow.speed, storageKey: key(step.set.set_id),
    intro: showIntro ? { title: step.sectionTitle, onDone: () => markSeen(step.sectionId) } : null,
    bounds: survey.bounds?.[step.set.set_id], onNext: (a: SetAnswer) => answer(flow, step, a) };
}
