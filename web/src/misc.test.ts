import { describe, expect, it } from "vitest";
import { prolificIds, speedMultiplier } from "./lib/params";
import { route } from "./route";
import { SharedClock } from "./viewer/clock";

describe("participant link", () => {
  it("records Prolific's ids and nothing else", () => {
    expect(prolificIds("?PROLIFIC_PID=abc&STUDY_ID=s1&SESSION_ID=x9&other=1")).toEqual({
      prolific_pid: "abc",
      study_id: "s1",
      session_id: "x9",
    });
    expect(prolificIds("")).toEqual({});
  });

  it("accepts the test speed-up only within its documented range", () => {
    expect(speedMultiplier("")).toBe(1);
    expect(speedMultiplier("?jl_speed=4")).toBe(4);
    expect(speedMultiplier("?jl_speed=100")).toBe(1);
    expect(speedMultiplier("?jl_speed=abc")).toBe(1);
  });

  it("routes the participant link and the preview", () => {
    expect(route("/s/demo")).toEqual({ kind: "participant", surveyId: "demo" });
    expect(route("/admin/surveys/demo/preview")).toEqual({ kind: "preview", surveyId: "demo" });
    expect(route("/elsewhere")).toEqual({ kind: "unknown" });
  });
});

describe("shared clock", () => {
  it("counts a loop only after a full clip has played since the last restart", () => {
    const c = new SharedClock(2);
    expect(c.advance(1.5)).toBe(false);
    c.restart();
    expect(c.advance(1.5)).toBe(false);
    expect(c.loops).toBe(0);
    expect(c.advance(0.6)).toBe(true);
    expect(c.loops).toBe(1);
    expect(c.time).toBeCloseTo(0.1);
  });

  it("does not move while paused and scales by speed", () => {
    const c = new SharedClock(4);
    c.playing = false;
    c.advance(3);
    expect(c.time).toBe(0);
    c.playing = true;
    c.speed = 0.5;
    c.advance(2);
    expect(c.time).toBeCloseTo(1);
    expect(() => new SharedClock(0)).toThrow(/duration/);
    expect(() => c.advance(-1)).toThrow(/dt/);
  });
});
