import { describe, expect, it } from "vitest";
import { judge, MIN_HEIGHT_PX, MIN_WIDTH_PX } from "./screening";

describe("pre-consent browser check", () => {
  const ok = { webgl: true, width: 1280, height: 720, fps: 30, minFps: 20 };
  it("lets a capable desktop browser through", () => {
    expect(judge(ok)).toBeNull();
    expect(judge({ ...ok, fps: null, minFps: 0 })).toBeNull();
  });
  it("names the first reason that stops a participant", () => {
    expect(judge({ ...ok, webgl: false, width: 300 })).toBe("no_webgl");
    expect(judge({ ...ok, width: MIN_WIDTH_PX - 1 })).toBe("small_screen");
    expect(judge({ ...ok, height: MIN_HEIGHT_PX - 1, fps: 1 })).toBe("small_screen");
    expect(judge({ ...ok, fps: 19.9 })).toBe("low_fps");
  });
  it("never screens out on frame rate when the survey sets no minimum", () => {
    expect(judge({ ...ok, fps: 0.5, minFps: 0 })).toBeNull();
  });
});
