// @vitest-environment happy-dom
// The set page's parts: the saved draft, the answer it sends, its ranking and loading hooks.
import { act, cleanup, renderHook, waitFor } from "@testing-library/react";
import { afterEach, beforeEach, describe, expect, it, vi } from "vitest";
import { place } from "../../lib/ranking";
import { setAnswer } from "./answer";
import { clearPartial, fresh, readLoops, writeLoops, writePartial } from "./partial";
import { useSetLoad } from "./useSetLoad";
import { useSetRanking } from "./useSetRanking";

const set = (id: string) => ({ set_id: id, stimuli: ["A", "B", "C"].map((l) => ({ label: l, url: `/${id}/${l}.glb` })) });

beforeEach(() => localStorage.clear());
afterEach(cleanup);

describe("partial", () => {
  it("keeps a draft and the larger loop count until the answer is sent", () => {
    const draft = fresh(set("s1"), "k");
    expect(draft.ranking.ranked).toEqual([]);
    writeLoops("k", 3);
    writeLoops("k", 1); // another tab with fewer loops never lowers the count
    expect(readLoops("k")).toBe(3);
    writePartial("k", { ...draft.ranking, ranked: ["B"] });
    expect(fresh(set("s1"), "k")).toMatchObject({ loopsBefore: 3 });
    clearPartial("k");
    expect([localStorage.getItem("k"), readLoops("k")]).toEqual([null, 0]);
  });
});

describe("setAnswer", () => {
  it("times the set from its first frame on screen, not from its download", () => {
    const a = setAnswer({ ranked: ["B", "A"], now: 20_000, readyAt: 2_000, shownAt: 12_340, loops: 2, speed: 1 });
    expect(a).toEqual({ ranking: ["B", "A"], seconds_on_set: 18, seconds_shown: 7.7, loops_watched: 2, speed: 1,
      playback: undefined });
    expect(setAnswer({ ranked: [], now: 5, readyAt: 0, shownAt: null, loops: 0, speed: 8 }).seconds_shown).toBeNull();
  });
});

describe("useSetRanking", () => {
  it("resets for a new set and counts loops of this one only", () => {
    const { result, rerender } = renderHook(({ s }) => useSetRanking(s, `key-${s.set_id}`), { initialProps: { s: set("s1") } });
    act(() => result.current.onLoop(2));
    expect(result.current.watchedLoops).toBe(2);
    rerender({ s: set("s2") });
    expect(result.current.current.setId).toBe("s2");
    expect(result.current.watchedLoops).toBe(0);
    expect(readLoops("key-s1")).toBe(2);
  });
  it("writes each change through for a reload", () => {
    const { result } = renderHook(() => useSetRanking(set("s1"), "draft"));
    const labels = result.current.current.ranking;
    act(() => result.current.rank(place(labels, "C", 0)));
    expect(JSON.parse(localStorage.getItem("draft") ?? "{}").ranked[0]).toBe("C");
  });
});

describe("useSetLoad", () => {
  it("reports progress, then the lanes, and preloads the next set", async () => {
    const preload = vi.fn();
    const load = vi.fn((urls: readonly string[], progress: (f: number) => void) => {
      progress(0.5);
      return Promise.resolve(urls.map(() => ({}) as never));
    });
    // the page hands the same set and loader on every render (a new object would load again: the effect's deps)
    const [s1, s2, loader] = [set("s1"), set("s2"), { load, preload }];
    const { result } = renderHook(() => useSetLoad(s1, s2, loader));
    await waitFor(() => expect(result.current.lanes).not.toBeNull());
    expect(result.current.lanes?.map((l) => l.label)).toEqual(["A", "B", "C"]);
    expect(result.current.readyAt).toBeGreaterThan(0);
    expect(preload).toHaveBeenCalledWith(["/s2/A.glb", "/s2/B.glb", "/s2/C.glb"]);
  });
  it("shows a failure and loads again on retry", async () => {
    const load = vi.fn().mockRejectedValueOnce(new Error("network")).mockResolvedValue([{}, {}, {}]);
    const [s1, loader] = [set("s1"), { load, preload: vi.fn() }];
    const { result } = renderHook(() => useSetLoad(s1, null, loader));
    await waitFor(() => expect(result.current.error).toBe("network"));
    act(() => result.current.retry());
    await waitFor(() => expect(result.current.lanes).not.toBeNull());
    expect(load).toHaveBeenCalledTimes(2);
  });
});
