// Resume logic: what the participant sees after a reload follows from the server's record plus
// the answers still waiting in the local queue (given but not yet confirmed).
import { firstUnanswered, type SetStep } from "./flow";
import type { KeyValueStorage, QueueItem } from "./queue";
import type { Assignment, CompletionResult, ParticipantState } from "./types";

export interface StoredSession {
  participantId: string;
  token: string;
  instructionsDone: boolean;
  completion: CompletionResult | null;
  /** Kept so a reload while offline still knows the sets and their order. */
  assignment: Assignment;
}

export type Stage =
  | { kind: "instructions" }
  | { kind: "set"; index: number }
  | { kind: "feedback" }
  | { kind: "finishing" }
  | { kind: "done"; completion: CompletionResult };

export function sessionKey(surveyId: string): string {
  return `jitterlab:session:${surveyId}`;
}

export function loadSession(storage: KeyValueStorage, surveyId: string): StoredSession | null {
  const raw = storage.getItem(sessionKey(surveyId));
  if (!raw) return null;
  try {
    const s = JSON.parse(raw) as Partial<StoredSession>;
    if (typeof s.participantId !== "string" || typeof s.token !== "string" || !s.assignment) return null;
    return {
      participantId: s.participantId,
      token: s.token,
      instructionsDone: s.instructionsDone === true,
      completion: s.completion ?? null,
      assignment: s.assignment,
    };
  } catch {
    return null;
  }
}

export function saveSession(storage: KeyValueStorage, surveyId: string, session: StoredSession): void {
  storage.setItem(sessionKey(surveyId), JSON.stringify(session));
}

export function rankingKey(participantId: string, setId: string): string {
  return `${participantId}/rankings/${setId}`;
}

/** Where a set's ranking in progress is kept (localStorage), so a reload or a second tab keeps it. */
export function partialKey(surveyId: string, participantId: string, setId: string): string {
  return `jitterlab:partial:${surveyId}:${participantId}:${setId}`;
}

export function feedbackKey(participantId: string): string {
  return `${participantId}/feedback`;
}

/** Set ids answered on the server or waiting in the queue for this participant. */
export function answeredSetIds(
  steps: readonly SetStep[],
  server: ParticipantState | null,
  queued: readonly QueueItem[],
  participantId: string,
): Set<string> {
  const answered = new Set(Object.keys(server?.answered ?? {}));
  const queuedKeys = new Set(queued.map((q) => q.key));
  for (const s of steps) {
    if (queuedKeys.has(rankingKey(participantId, s.set.set_id))) answered.add(s.set.set_id);
  }
  return answered;
}

/** Where a returning participant continues. */
export function resumeStage(
  steps: readonly SetStep[],
  server: ParticipantState | null,
  queued: readonly QueueItem[],
  session: StoredSession,
  hasFeedbackQuestions: boolean,
): Stage {
  if (session.completion) return { kind: "done", completion: session.completion };
  if (server?.completed) return { kind: "finishing" };
  const answered = answeredSetIds(steps, server, queued, session.participantId);
  const index = firstUnanswered(steps, answered);
  if (index === 0 && !session.instructionsDone) return { kind: "instructions" };
  if (index < steps.length) return { kind: "set", index };
  const feedbackGiven =
    server?.feedback != null || queued.some((q) => q.key === feedbackKey(session.participantId));
  if (hasFeedbackQuestions && !feedbackGiven) return { kind: "feedback" };
  return { kind: "finishing" };
}
