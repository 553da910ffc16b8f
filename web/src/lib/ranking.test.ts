import { describe, expect, it } from "vitest";
import { fromRanking, initialRanking, isComplete, moveTo, place, restoreRanking, unplace } from "./ranking";

const L = ["A", "B", "C", "D", "E", "F"];

describe("ranking state", () => {
  it("starts with every label unranked, so no answer is pre-filled", () => {
    const s = initialRanking(L);
    expect(s.ranked).toEqual([]);
    expect(s.unranked).toEqual(L);
    expect(isComplete(s)).toBe(false);
  });

  it("is complete only when all six are placed, each once", () => {
    let s = initialRanking(L);
    for (const l of ["C", "A", "F", "B", "E"]) s = place(s, l);
    expect(isComplete(s)).toBe(false);
    s = place(s, "D");
    expect(s.ranked).toEqual(["C", "A", "F", "B", "E", "D"]);
    expect(new Set(s.ranked).size).toBe(6);
    expect(isComplete(s)).toBe(true);
  });

  it("inserts at a drop position and reorders like a sortable list", () => {
    let s = place(place(initialRanking(L), "A"), "B");
    s = place(s, "C", 0);
    expect(s.ranked).toEqual(["C", "A", "B"]);
    s = moveTo(s, "C", 2);
    expect(s.ranked).toEqual(["A", "B", "C"]);
    s = moveTo(s, "B", 0);
    expect(s.ranked).toEqual(["B", "A", "C"]);
  });

  it("placing a label twice moves it instead of duplicating it", () => {
    let s = place(place(initialRanking(L), "A"), "B");
    s = place(s, "A");
    expect(s.ranked).toEqual(["B", "A"]);
  });

  it("unplacing returns the label to the pool in screen order", () => {
    let s = initialRanking(L);
    for (const l of ["E", "B", "D"]) s = place(s, l);
    s = unplace(s, "B");
    expect(s.ranked).toEqual(["E", "D"]);
    expect(s.unranked).toEqual(["A", "B", "C", "F"]);
  });

  it("refuses unknown labels and non-permutations with a message naming them", () => {
    expect(() => place(initialRanking(L), "G")).toThrow(/unknown label G/);
    expect(() => initialRanking(["A", "A"])).toThrow(/unique/);
    expect(() => fromRanking(L, ["A", "B", "C", "D", "E", "E"])).toThrow(/not a permutation/);
    expect(fromRanking(L, ["F", "E", "D", "C", "B", "A"]).ranked[0]).toBe("F");
  });
});

describe("a stored partial ranking", () => {
  it("comes back as it was, the rest unranked in screen order", () => {
    const r = restoreRanking(["A", "B", "C", "D"], ["C", "A"]);
    expect(r.ranked).toEqual(["C", "A"]);
    expect(r.unranked).toEqual(["B", "D"]);
  });
  it("drops what this set does not have and repeats", () => {
    expect(restoreRanking(["A", "B"], ["B", "Z", 3, "B", null]).ranked).toEqual(["B"]);
  });
});
