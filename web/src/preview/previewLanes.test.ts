import { describe, expect, it } from "vitest";
import type { GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";
import type { PreviewSet } from "../lib/types";
import { buildPreviewLanes } from "./Preview";

const variants = ["savgol", "lstm", "ground_truth", "des", "noisy", "bspline"];
const set: PreviewSet = {
  section_id: "jitter",
  set_id: "jitter-1",
  clip: "deepmimic/walk",
  priority: "mpjpe",
  stimuli: variants.map((v, i) => ({
    stimulus_id: `id${i}`,
    variant: v,
    method: v,
    params: {},
    url: `/api/v1/stimuli/id${i}.glb`,
    is_ground_truth: v === "ground_truth",
  })),
};
const gltfs = variants.map((v) => ({ name: v }) as unknown as GLTF);

describe("preview lanes", () => {
  it("shows the variants in the thesis's order with their names", () => {
    const lanes = buildPreviewLanes(set, gltfs, false);
    expect(lanes.map((l) => l.label)).toEqual(["ground_truth", "noisy", "bspline", "savgol", "des", "lstm"]);
    for (const lane of lanes) {
      expect(lane.layers).toHaveLength(1);
      expect((lane.layers[0].gltf as unknown as { name: string }).name).toBe(lane.label);
    }
  });

  it("overlays the ground truth (green) under every other variant (red)", () => {
    const lanes = buildPreviewLanes(set, gltfs, true);
    expect(lanes[0].layers.map((l) => l.look)).toEqual(["truth"]);
    for (const lane of lanes.slice(1)) {
      expect(lane.layers.map((l) => l.look)).toEqual(["truth", "variant"]);
      expect(lane.layers[0].source).toBe("/api/v1/stimuli/id2.glb");
      expect((lane.layers[1].gltf as unknown as { name: string }).name).toBe(lane.label);
    }
  });
});
