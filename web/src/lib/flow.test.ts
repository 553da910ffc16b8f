import { describe, expect, it } from "vitest";
import { firstUnanswered, flattenAssignment, labelsOf } from "./flow";
import type { Assignment } from "./types";

function set(id: string, labels = ["B", "A", "C", "D", "F", "E"]) {
  return { set_id: id, stimuli: labels.map((l) => ({ label: l, url: `/api/v1/stimuli/${id}-${l}.glb` })) };
}

const assignment: Assignment = {
  sections: [
    { section_id: "natural", title: "Naturalness", criterion: "Most natural first", sets: [set("n-2"), set("n-1")] },
    { section_id: "jitter", criterion: "Least jitter first", sets: [set("j-1"), set("j-3"), set("j-2")] },
  ],
};

describe("assignment handling", () => {
  it("keeps the server's section order and set order", () => {
    const steps = flattenAssignment(assignment);
    expect(steps.map((s) => s.set.set_id)).toEqual(["n-2", "n-1", "j-1", "j-3", "j-2"]);
    expect(steps.map((s) => s.index)).toEqual([0, 1, 2, 3, 4]);
    expect(steps.map((s) => s.startsSection)).toEqual([true, false, true, false, false]);
    expect(steps[2].criterion).toBe("Least jitter first");
    expect(steps[2].sectionTitle).toBe("jitter");
    expect(steps[0].sectionTitle).toBe("Naturalness");
  });

  it("shows stimuli at the positions the labels name (A leftmost)", () => {
    const steps = flattenAssignment(assignment);
    expect(steps[0].set.stimuli.map((s) => s.label)).toEqual(["A", "B", "C", "D", "E", "F"]);
    expect(steps[0].set.stimuli[0].url).toBe("/api/v1/stimuli/n-2-A.glb");
    expect(labelsOf(steps[0].set)).toEqual(["A", "B", "C", "D", "E", "F"]);
  });

  it("finds the first set without an answer", () => {
    const steps = flattenAssignment(assignment);
    expect(firstUnanswered(steps, new Set())).toBe(0);
    expect(firstUnanswered(steps, new Set(["n-2", "n-1"]))).toBe(2);
    expect(firstUnanswered(steps, new Set(["n-2", "n-1", "j-1", "j-3", "j-2"]))).toBe(5);
  });

  it("refuses a malformed assignment", () => {
    expect(() => flattenAssignment({} as Assignment)).toThrow(/sections/);
    const dup: Assignment = { sections: [{ section_id: "x", criterion: "c", sets: [set("s"), set("s")] }] };
    expect(() => flattenAssignment(dup)).toThrow(/s appears twice/);
    const empty: Assignment = { sections: [{ section_id: "x", criterion: "c", sets: [set("e", [])] }] };
    expect(() => flattenAssignment(empty)).toThrow(/e has no stimuli/);
  });
});
