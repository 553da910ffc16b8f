import { describe, expect, it } from "vitest";
import { FrameCounter, PlaybackMeter } from "./meters";

describe("PlaybackMeter", () => {
  it("reports frames over watched seconds, leaving out paused frames, hidden frames and long gaps", () => {
    const m = new PlaybackMeter();
    m.reset(false);
    for (let i = 0; i < 60; i++) m.count(1 / 30, true, true); // two seconds at 30 fps
    for (let i = 0; i < 10; i++) m.count(1 / 30, false, true); // paused
    for (let i = 0; i < 10; i++) m.count(1 / 30, true, false); // tab in the background
    m.count(5, true, true); // the tab came back after 5 s: not a slow frame
    expect(m.read()).toEqual({ fps: 30, hidden: false, frames: 60 });
  });

  it("keeps a hidden tab flagged for the set, and forgets it on the next set", () => {
    const m = new PlaybackMeter();
    m.reset(false);
    m.count(0.05, true, true);
    m.markHidden();
    m.count(0.05, true, true);
    expect(m.read()).toEqual({ fps: 20, hidden: true, frames: 2 });
    m.reset(false);
    expect(m.read()).toEqual({ fps: 0, hidden: false, frames: 0 });
    m.reset(true);
    expect(m.read().hidden).toBe(true);
  });
});

describe("FrameCounter", () => {
  it("sums frames, loop time and render counts, and starts over after each take", () => {
    const c = new FrameCounter();
    c.addFrame(100, 104);
    c.addRender(3, 1000);
    c.addRender(2, 500);
    c.addFrame(120, 121);
    expect(c.take()).toEqual({ frames: 2, calls: 5, triangles: 1500, tickMs: 5, firstAt: 104, lastAt: 121 });
    expect(c.take()).toEqual({ frames: 0, calls: 0, triangles: 0, tickMs: 0, firstAt: 0, lastAt: 0 });
  });
});
