import { describe, expect, it } from "vitest";
import { flattenAssignment } from "./flow";
import { MemoryStorage } from "./memoryStorage";
import type { QueueItem } from "./queue";
import { feedbackKey, loadSession, rankingKey, resumeStage, saveSession, type StoredSession } from "./session";
import type { Assignment, ParticipantState } from "./types";

const stim = (id: string) => ["A", "B", "C", "D", "E", "F"].map((l) => ({ label: l, url: `/s/${id}${l}.glb` }));
const assignment: Assignment = {
  sections: [
    { section_id: "j", criterion: "c1", sets: [{ set_id: "j1", stimuli: stim("j1") }, { set_id: "j2", stimuli: stim("j2") }] },
    { section_id: "n", criterion: "c2", sets: [{ set_id: "n1", stimuli: stim("n1") }] },
  ],
};
const steps = flattenAssignment(assignment);
const session: StoredSession = { participantId: "p1", token: "t", instructionsDone: true, completion: null, assignment };
const R = ["A", "B", "C", "D", "E", "F"];

function server(answered: string[], extra: Partial<ParticipantState> = {}): ParticipantState {
  return {
    participant_id: "p1",
    survey_id: "demo",
    assignment,
    answered: Object.fromEntries(answered.map((s) => [s, R])),
    completed: false,
    feedback: null,
    ...extra,
  };
}

function queued(key: string): QueueItem {
  return { key, method: "PUT", url: "/x", token: "t", body: {}, attempts: 0, notBefore: 0 };
}

describe("resume", () => {
  it("continues at the first set the server has no answer for", () => {
    expect(resumeStage(steps, server(["j1"]), [], session, true)).toEqual({ kind: "set", index: 1 });
  });

  it("counts answers still in the local queue as given (a reload while offline)", () => {
    const q = [queued(rankingKey("p1", "j1")), queued(rankingKey("p1", "j2"))];
    expect(resumeStage(steps, null, q, session, true)).toEqual({ kind: "set", index: 2 });
    expect(resumeStage(steps, server(["j1"]), q, session, true)).toEqual({ kind: "set", index: 2 });
  });

  it("ignores another participant's queued answers", () => {
    expect(resumeStage(steps, null, [queued(rankingKey("p2", "j1"))], session, true)).toEqual({ kind: "set", index: 0 });
  });

  it("goes to the instructions before the first set until they were read", () => {
    expect(resumeStage(steps, server([]), [], { ...session, instructionsDone: false }, true)).toEqual({
      kind: "instructions",
    });
  });

  it("asks for feedback after the last set, then finishes", () => {
    const all = server(["j1", "j2", "n1"]);
    expect(resumeStage(steps, all, [], session, true)).toEqual({ kind: "feedback" });
    expect(resumeStage(steps, all, [], session, false)).toEqual({ kind: "finishing" });
    expect(resumeStage(steps, all, [queued(feedbackKey("p1"))], session, true)).toEqual({ kind: "finishing" });
    expect(resumeStage(steps, server(["j1", "j2", "n1"], { feedback: { q: 1 } }), [], session, true)).toEqual({
      kind: "finishing",
    });
  });

  it("shows the stored code once the server had confirmed completion", () => {
    const completion = { completion_code: "C0DE", redirect_url: null };
    expect(resumeStage(steps, server([]), [], { ...session, completion }, true)).toEqual({ kind: "done", completion });
    expect(resumeStage(steps, server(["j1", "j2", "n1"], { completed: true }), [], session, true)).toEqual({
      kind: "finishing",
    });
  });

  it("stores the session per survey and ignores a broken entry", () => {
    const s = new MemoryStorage();
    saveSession(s, "demo", session);
    expect(loadSession(s, "demo")).toEqual(session);
    expect(loadSession(s, "other")).toBeNull();
    s.setItem("jitterlab:session:demo", "[1,2");
    expect(loadSession(s, "demo")).toBeNull();
    s.setItem("jitterlab:session:demo", JSON.stringify({ participantId: "p" }));
    expect(loadSession(s, "demo")).toBeNull();
  });
});
