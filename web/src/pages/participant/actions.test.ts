// @vitest-environment happy-dom
import { describe, expect, it, vi } from "vitest";
import { ApiError } from "../../lib/api";
import { flattenAssignment } from "../../lib/flow";
import { MemoryStorage } from "../../lib/memoryStorage";
import { RetryQueue } from "../../lib/queue";
import type { StoredSession } from "../../lib/session";
import { answer, begin, giveFeedback, start, type FlowState } from "./actions";
import { ASSIGNMENT, survey } from "./testing";

function flow(extra: Partial<FlowState> = {}): FlowState {
  const storage = new MemoryStorage();
  return { surveyId: "s", storage, queue: new RetryQueue(storage, "s"), survey: survey(), session: null,
    steps: flattenAssignment(ASSIGNMENT), saveSession: vi.fn(), showSession: vi.fn(), setView: vi.fn(),
    refresh: vi.fn(), kick: vi.fn(() => Promise.resolve()), post: vi.fn(), ...extra };
}
const session: StoredSession = { participantId: "p1", token: "t", instructionsDone: false, completion: null, assignment: ASSIGNMENT };

describe("start", () => {
  it("saves the new participant and shows the instructions", async () => {
    const f = flow({ create: () => Promise.resolve({ participant_id: "p1", token: "t", assignment: ASSIGNMENT }) });
    await start(f);
    expect(f.saveSession).toHaveBeenCalledWith(session);
    expect(f.setView).toHaveBeenCalledWith({ kind: "instructions" });
  });
  it("shows the closed page when the server answers 410", async () => {
    const body = { error: { status: 410, code: "survey_full", message: "full" } };
    const f = flow({ create: () => Promise.reject(new ApiError(410, "full", body)) });
    await start(f);
    expect(f.setView).toHaveBeenCalledWith({ kind: "closed", status: "full" });
    expect(f.saveSession).not.toHaveBeenCalled();
  });
  it("passes any other refusal to the welcome page", async () => {
    const f = flow({ create: () => Promise.reject(new ApiError(403, "open it from Prolific")) });
    await expect(start(f)).rejects.toThrow("open it from Prolific");
  });
});

describe("answers", () => {
  it("queues a ranking and moves to the next set, then feedback", () => {
    const f = flow({ session, survey: survey({ feedback: [{ id: "q", text: "?", kind: "text" }] }) });
    const a = { ranking: ["B", "A"], seconds_on_set: 4, seconds_shown: 3.5, loops_watched: 1, speed: 1 };
    answer(f, f.steps[0], a);
    expect(f.queue.pending().map((q) => [q.key, q.body])).toEqual([["p1/rankings/j1", a]]);
    expect(f.setView).toHaveBeenLastCalledWith({ kind: "set", index: 1 });
    answer(f, f.steps[2], a);
    expect(f.setView).toHaveBeenLastCalledWith({ kind: "feedback" });
    expect(f.post).toHaveBeenCalledWith({ type: "progress", participantId: "p1" });
  });
  it("queues feedback and finishes; begin marks the instructions done", () => {
    const f = flow({ session });
    giveFeedback(f, { q: "fine" });
    expect(f.queue.pending()[0].key).toBe("p1/feedback");
    expect(f.setView).toHaveBeenLastCalledWith({ kind: "finishing" });
    begin(f);
    expect(f.saveSession).toHaveBeenCalledWith({ ...session, instructionsDone: true });
    expect(f.setView).toHaveBeenLastCalledWith({ kind: "set", index: 0 });
  });
});
