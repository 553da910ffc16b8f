import { describe, expect, it } from "vitest";
import { ApiError } from "../../lib/api";
import { MemoryStorage } from "../../lib/memoryStorage";
import { RetryQueue } from "../../lib/queue";
import { rankingKey, type StoredSession } from "../../lib/session";
import { firstView, resumeView } from "./resume";
import { ASSIGNMENT, survey } from "./testing";

const stored: StoredSession = { participantId: "p1", token: "t", instructionsDone: true, completion: null, assignment: ASSIGNMENT };
const queue = () => new RetryQueue(new MemoryStorage(), "s");
const server = (answered: Record<string, string[]>) => () =>
  Promise.resolve({ participant_id: "p1", survey_id: "s", assignment: ASSIGNMENT, answered, completed: false, feedback: null });

describe("firstView", () => {
  it("shows a newcomer the closed page when the survey takes nobody new", async () => {
    expect(await firstView(survey({ status: "paused" }), null, queue())).toEqual({ kind: "closed", status: "paused" });
    expect(await firstView(survey({ status: "open" }), null, queue())).toEqual({ kind: "welcome" });
  });
  it("lets a participant already in finish on a closed survey", async () => {
    const v = await firstView(survey({ status: "closed" }), stored, queue(), server({ j1: ["A", "B"] }));
    expect(v).toEqual({ kind: "set", index: 1 });
  });
});

describe("resumeView", () => {
  it("starts over when the server no longer knows the token", async () => {
    const refused = () => Promise.reject(new ApiError(403, "invalid_token"));
    expect(await resumeView(stored, survey(), queue(), refused)).toEqual({ kind: "welcome" });
  });
  it("goes on from the stored assignment when offline", async () => {
    const offline = () => Promise.reject(new ApiError(0, "offline"));
    expect(await resumeView(stored, survey(), queue(), offline)).toEqual({ kind: "set", index: 0 });
  });
  it("counts an answer delivered while the server's record was being read", async () => {
    // The reopened tab's flusher sends the queued answer after the server read the record without it.
    const q = queue();
    const item = { key: rankingKey("p1", "j1"), method: "PUT" as const, url: "/r", token: "t", body: { ranking: ["A"] } };
    q.enqueue(item);
    const deliveredMeanwhile = async () => {
      const before = await server({})();
      await q.flush(() => Promise.resolve({ status: 200 }));
      return before;
    };
    expect(await resumeView(stored, survey(), q, deliveredMeanwhile)).toEqual({ kind: "set", index: 1 });
  });
});
