// @vitest-environment happy-dom
// The pages around the sets: the closed-survey page, the screening before consent, the SetPage props.
import { cleanup, render, renderHook, screen, waitFor } from "@testing-library/react";
import { afterEach, describe, expect, it, vi } from "vitest";

afterEach(cleanup);
import { flattenAssignment } from "../lib/flow";
import { texts } from "../texts";
import { Closed } from "./Closed";
import { setPageProps } from "./participant/setProps";
import { ASSIGNMENT, survey } from "./participant/testing";
import type { Flow } from "./participant/useParticipantFlow";
import { useScreening } from "./useScreening";

describe("Closed", () => {
  it("says why nobody new can start", () => {
    render(<Closed survey={survey()} status="full" />);
    expect(screen.getByTestId("survey-closed").textContent).toBe(texts.surveyClosed("full"));
  });
});

describe("useScreening", () => {
  it("reports a screen-out once, and a decline", async () => {
    const report = vi.fn(() => Promise.resolve({ stored: true }));
    const check = () => Promise.resolve({ reason: "small_screen" as const, screen: { width: 300, height: 200 } });
    const { result } = renderHook(() => useScreening(survey(), { check, report }));
    await waitFor(() => expect(result.current.check?.reason).toBe("small_screen"));
    result.current.decline();
    expect(report).toHaveBeenCalledTimes(1);
    expect(report).toHaveBeenCalledWith("s", { reason: "small_screen", screen: { width: 300, height: 200 } });
  });
});

describe("setPageProps", () => {
  const flow = (view: Flow["view"], speed = 1) =>
    ({ view, survey: survey(), session: null, steps: flattenAssignment(ASSIGNMENT), surveyId: "s", speed }) as Flow;
  it("gives the practice set before the first set, at the allowed speed", () => {
    const p = setPageProps(flow({ kind: "training" }, 4), new Set(), () => undefined);
    expect([p?.set.set_id, p?.nextSet?.set_id, p?.speedMultiplier, p?.criterion]).toEqual(["t", "j1", 4, "Rank by jitter"]);
  });
  it("opens a new section with its intro once", () => {
    const markSeen = vi.fn();
    const p = setPageProps(flow({ kind: "set", index: 2 }), new Set(), markSeen);
    expect([p?.set.set_id, p?.intro?.title, p?.progressLabel]).toEqual(["n1", "Naturalness", texts.progress(3, 3)]);
    p?.intro?.onDone();
    expect(markSeen).toHaveBeenCalledWith("natural");
    expect(setPageProps(flow({ kind: "set", index: 2 }), new Set(["natural"]), markSeen)?.intro).toBeNull();
    expect(setPageProps(flow({ kind: "feedback" }), new Set(), markSeen)).toBeNull();
  });
});
