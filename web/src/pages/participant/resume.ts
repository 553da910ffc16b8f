// Where a returning participant continues: the server's record plus what is still queued here.
import { api, ApiError } from "../../lib/api";
import { flattenAssignment } from "../../lib/flow";
import type { RetryQueue } from "../../lib/queue";
import { resumeStage, type StoredSession } from "../../lib/session";
import type { ParticipantState, SurveyInfo } from "../../lib/types";
import type { View } from "./view";

export type FetchParticipant = (participantId: string, token: string) => Promise<ParticipantState>;

export async function resumeView(
  s: StoredSession,
  info: SurveyInfo,
  queue: RetryQueue,
  fetchParticipant: FetchParticipant = api.participant,
): Promise<View> {
  // The queue is read before the server: the flusher may deliver an item while the request is out, and
  // an item read after its delivery but beside a record from before it would be lost from both.
  const queued = queue.pending();
  let server: ParticipantState | null = null;
  try {
    server = await fetchParticipant(s.participantId, s.token);
  } catch (err) {
    // Unknown participant or a token the server no longer accepts: start over cleanly.
    if (err instanceof ApiError && [401, 403, 404].includes(err.status)) return { kind: "welcome" };
    // Offline or a server error: the stored assignment and the queue are enough to go on.
  }
  const assignment = server?.assignment ?? s.assignment;
  const current = { ...s, assignment };
  return resumeStage(flattenAssignment(assignment), server, queued, current, info.feedback.length > 0);
}

/** The first view of a page load: a stored session resumes (also on a closed survey: who is in may
 * finish), a newcomer gets the welcome page, or the page saying that the study takes no new starts. */
export async function firstView(
  info: SurveyInfo,
  stored: StoredSession | null,
  queue: RetryQueue,
  fetchParticipant?: FetchParticipant,
): Promise<View> {
  if (stored) return resumeView(stored, info, queue, fetchParticipant);
  const status = info.status ?? "open";
  return status === "open" ? { kind: "welcome" } : { kind: "closed", status };
}
