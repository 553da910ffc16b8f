// @vitest-environment happy-dom
// The participant page's hooks, each rendered alone (Testing Library's renderHook on a happy-dom window).
import { act, cleanup, render, renderHook, screen, waitFor } from "@testing-library/react";
import { afterEach, describe, expect, it, vi } from "vitest";

afterEach(cleanup);
import { MemoryStorage } from "../../lib/memoryStorage";
import { RetryQueue } from "../../lib/queue";
import { saveSession, type StoredSession } from "../../lib/session";
import { texts } from "../../texts";
import { Banner } from "./Banner";
import { ASSIGNMENT, survey } from "./testing";
import { useFinishing } from "./useFinishing";
import { useFlusher } from "./useFlusher";
import { usePreload } from "./usePreload";
import { useQueueState } from "./useQueueState";
import { useSurveyLoad } from "./useSurveyLoad";
import { useTabSync } from "./useTabSync";

const item = (key: string) => ({ key, method: "PUT" as const, url: `/api/${key}`, token: "t", body: {} });
const session: StoredSession = { participantId: "p1", token: "t", instructionsDone: true, completion: null, assignment: ASSIGNMENT };
const timers = { setTimer: (fn: () => void, ms: number) => setTimeout(fn, ms), clearTimer: (h: unknown) => clearTimeout(h as number), now: () => Date.now() };

describe("useQueueState", () => {
  it("counts what waits and shows the first refusal", () => {
    const queue = new RetryQueue(new MemoryStorage(), "s");
    const { result } = renderHook(() => useQueueState(queue));
    queue.enqueue(item("p1/rankings/j1"));
    act(() => result.current.refresh());
    expect(result.current).toMatchObject({ pending: 1, rejected: null });
  });
});

describe("useFlusher", () => {
  it("delivers the queue at once and again when the browser is online", async () => {
    const queue = new RetryQueue(new MemoryStorage(), "s");
    queue.enqueue(item("p1/rankings/j1"));
    const send = vi.fn(() => Promise.resolve({ status: 200 }));
    const onChange = vi.fn();
    const deps = { send, env: () => timers };
    const { result, unmount } = renderHook(() => useFlusher(queue, "s", onChange, deps));
    await waitFor(() => expect(queue.pending()).toHaveLength(0));
    expect(send).toHaveBeenCalledTimes(1);
    queue.enqueue(item("p1/rankings/j2"));
    act(() => void window.dispatchEvent(new Event("online")));
    await waitFor(() => expect(send).toHaveBeenCalledTimes(2));
    expect(result.current.online).toBe(true);
    unmount();
  });
});

describe("useTabSync", () => {
  it("knows of another tab and follows its progress", async () => {
    const onProgress = vi.fn();
    const mine = renderHook(() => useTabSync("s", onProgress));
    const other = renderHook(() => useTabSync("s", () => undefined));
    await waitFor(() => expect(mine.result.current.otherTab).toBe(true));
    act(() => other.result.current.post({ type: "progress", participantId: "p1" }));
    await waitFor(() => expect(onProgress).toHaveBeenCalled());
    mine.unmount();
    other.unmount();
  });
});

describe("usePreload", () => {
  it("fetches the practice set and the first set only during the instructions", () => {
    const preload = vi.fn();
    const sets = [survey().training, ASSIGNMENT.sections[0].sets[0]];
    const { rerender } = renderHook(({ active }) => usePreload(active, sets, preload), { initialProps: { active: false } });
    expect(preload).not.toHaveBeenCalled();
    rerender({ active: true });
    expect(preload.mock.calls.map((c) => c[0][0])).toEqual(["/api/v1/stimuli/t-A.glb", "/api/v1/stimuli/j1-A.glb"]);
  });
});

describe("useSurveyLoad", () => {
  it("resumes a stored session even on a closed survey, and says when loading fails", async () => {
    const storage = new MemoryStorage();
    saveSession(storage, "s", session);
    const setView = vi.fn();
    const targets = { setSurvey: vi.fn(), setSession: vi.fn(), setView };
    const queue = new RetryQueue(storage, "s");
    const known = () => Promise.resolve({ participant_id: "p1", survey_id: "s", assignment: ASSIGNMENT,
      answered: { j1: ["A", "B"] }, completed: false, feedback: null });
    const closed = () => Promise.resolve(survey({ status: "closed" }));
    renderHook(() => useSurveyLoad("s", storage, queue, targets, closed, known));
    await waitFor(() => expect(setView).toHaveBeenCalledWith({ kind: "set", index: 1 }));
    expect(targets.setSession).toHaveBeenCalledWith(session);
    const failed = vi.fn();
    renderHook(() => useSurveyLoad("x", storage, queue, { ...targets, setView: failed }, () => Promise.reject(new Error("down"))));
    await waitFor(() => expect(failed).toHaveBeenCalledWith({ kind: "error", message: "down" }));
  });
});

describe("useFinishing", () => {
  it("asks for the completion code once nothing of the participant waits", async () => {
    const queue = new RetryQueue(new MemoryStorage(), "s");
    const onDone = vi.fn();
    const code = { completion_code: "C0DE", redirect_url: null };
    const complete = vi.fn(() => Promise.resolve(code));
    renderHook(() => useFinishing(true, session, queue, () => Promise.resolve(), onDone, complete));
    await waitFor(() => expect(onDone).toHaveBeenCalledWith(code));
    expect(complete).toHaveBeenCalledWith("p1", "t");
  });
});

describe("Banner", () => {
  it("says offline, waiting answers and a refusal", () => {
    render(<Banner otherTab={false} online={false} pending={2} rejected="bad ranking" finishing={false} />);
    expect(screen.getByText(texts.offline)).toBeTruthy();
    expect(screen.getByTestId("pending").textContent).toBe(texts.pendingAnswers(2));
    expect(screen.getByRole("alert").textContent).toBe(texts.rejectedAnswer("bad ranking"));
  });
});
