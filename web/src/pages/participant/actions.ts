// What the participant's buttons do: start (or join the start of another tab), begin after the
// instructions, answer a set, give feedback. Answers go to the retry queue, never straight out.
import { api, ApiError } from "../../lib/api";
import type { SetStep } from "../../lib/flow";
import { prolificIds } from "../../lib/params";
import type { KeyValueStorage, RetryQueue } from "../../lib/queue";
import { feedbackKey, loadSession, rankingKey, type StoredSession } from "../../lib/session";
import type { TabMessage } from "../../lib/sync";
import type { CreatedParticipant, SurveyInfo } from "../../lib/types";
import type { SetAnswer } from "../SetPage";
import { resumeView } from "./resume";
import { viewAfterSet, type View } from "./view";

export interface FlowState {
  surveyId: string;
  storage: KeyValueStorage;
  queue: RetryQueue;
  survey: SurveyInfo | null;
  session: StoredSession | null;
  steps: SetStep[];
  saveSession: (s: StoredSession) => void;
  showSession: (s: StoredSession) => void;
  setView: (v: View) => void;
  refresh: () => void;
  kick: () => Promise<void>;
  post: (m: TabMessage) => void;
  create?: (surveyId: string, ids: Record<string, string>) => Promise<CreatedParticipant>;
}

// A start the server refuses with 410: the survey is paused, closed or full.
function closedStatus(err: unknown): string | null {
  if (!(err instanceof ApiError) || err.status !== 410) return null;
  const body = err.body?.error;
  return typeof body === "object" ? body.code.replace(/^survey_/, "") : "closed";
}

export async function start(f: FlowState): Promise<void> {
  if (!f.survey) return;
  // Another tab may have created the participant meanwhile; never make a second one.
  const existing = loadSession(f.storage, f.surveyId);
  if (existing) {
    f.showSession(existing);
    f.setView(await resumeView(existing, f.survey, f.queue));
    return;
  }
  let created: CreatedParticipant;
  try {
    created = await (f.create ?? api.createParticipant)(f.surveyId, { ...prolificIds(window.location.search) });
  } catch (err) {
    const status = closedStatus(err);
    if (status === null) throw err;
    f.setView({ kind: "closed", status });
    return;
  }
  f.saveSession({ participantId: created.participant_id, token: created.token, instructionsDone: false,
    completion: null, assignment: created.assignment });
  f.setView({ kind: "instructions" });
}

export function begin(f: FlowState): void {
  if (!f.session) return;
  f.saveSession({ ...f.session, instructionsDone: true });
  f.setView({ kind: "set", index: 0 });
}

export function answer(f: FlowState, step: SetStep, a: SetAnswer): void {
  const { session, survey } = f;
  if (!session || !survey) return;
  f.queue.enqueue({ key: rankingKey(session.participantId, step.set.set_id), method: "PUT",
    url: api.rankingUrl(session.participantId, step.set.set_id), token: session.token, body: a });
  f.refresh();
  const progress: TabMessage = { type: "progress", participantId: session.participantId };
  void f.kick().then(() => f.post(progress));
  f.post(progress);
  // Sets are answered in assignment order, so the next one is simply the following step.
  f.setView(viewAfterSet(step.index, f.steps.length, survey.feedback.length > 0));
}

export function giveFeedback(f: FlowState, answers: Record<string, string | number>): void {
  if (!f.session) return;
  f.queue.enqueue({ key: feedbackKey(f.session.participantId), method: "PUT",
    url: api.feedbackUrl(f.session.participantId), token: f.session.token, body: { answers } });
  f.refresh();
  void f.kick();
  f.setView({ kind: "finishing" });
}
