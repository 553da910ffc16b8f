import { describe, expect, it } from "vitest";
import { isForward, stageOrder, viewAfterSet } from "./view";

describe("view", () => {
  it("orders the survey: sets, then feedback, finishing, done", () => {
    const order = [{ kind: "set", index: 0 }, { kind: "set", index: 5 }, { kind: "feedback" }, { kind: "finishing" }]
      .map((v) => stageOrder(v as never));
    expect(order).toEqual([...order].sort((a, b) => a - b));
    expect(stageOrder({ kind: "welcome" })).toBe(0);
  });
  it("never moves back, except out of loading", () => {
    expect(isForward({ kind: "set", index: 1 }, { kind: "set", index: 2 })).toBe(false);
    expect(isForward({ kind: "set", index: 3 }, { kind: "set", index: 2 })).toBe(true);
    expect(isForward({ kind: "welcome" }, { kind: "loading" })).toBe(true);
  });
  it("goes from the last set to feedback only when there are questions", () => {
    expect(viewAfterSet(0, 3, true)).toEqual({ kind: "set", index: 1 });
    expect(viewAfterSet(2, 3, true)).toEqual({ kind: "feedback" });
    expect(viewAfterSet(2, 3, false)).toEqual({ kind: "finishing" });
  });
});
