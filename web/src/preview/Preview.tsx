// The researcher's preview: any set of a survey with the method names visible, and an overlay
// that draws the ground truth in green under each variant in translucent red.
import { useEffect, useMemo, useState } from "react";
import { ProgressBar } from "../components/ProgressBar";
import { Viewer } from "../components/Viewer";
import { api, ApiError } from "../lib/api";
import type { PreviewData, PreviewSet } from "../lib/types";
import { loadSet } from "../viewer/loader";
import type { LaneSpec } from "../viewer/stage";
import type { GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";

function describe(params: Record<string, unknown>): string {
  const parts = Object.entries(params).map(([k, v]) => `${k}=${JSON.stringify(v)}`);
  return parts.length ? ` (${parts.join(", ")})` : "";
}

// The thesis's order of the variants; the bundle lists stimuli by opaque id, which says nothing.
const VARIANT_ORDER = ["ground_truth", "noisy", "bspline", "savgol", "des", "lstm"];

function variantRank(v: string): number {
  const i = VARIANT_ORDER.indexOf(v);
  return i < 0 ? VARIANT_ORDER.length : i;
}

/** Stimuli of a set in the variant order, with their GLTFs alongside. */
export function orderedStimuli(set: PreviewSet, gltfs: GLTF[]): { stim: PreviewSet["stimuli"][number]; gltf: GLTF }[] {
  return set.stimuli
    .map((stim, i) => ({ stim, gltf: gltfs[i] }))
    .sort((a, b) => variantRank(a.stim.variant) - variantRank(b.stim.variant) || a.stim.variant.localeCompare(b.stim.variant));
}

export function buildPreviewLanes(set: PreviewSet, gltfs: GLTF[], overlay: boolean): LaneSpec[] {
  const items = orderedStimuli(set, gltfs);
  const truth = items.find((x) => x.stim.is_ground_truth);
  return items.map(({ stim: s, gltf }): LaneSpec => {
    const own = { gltf, source: s.url };
    if (!overlay) return { label: s.variant, layers: [{ ...own, look: "default" }] };
    if (!truth) return { label: s.variant, layers: [{ ...own, look: "variant" }] };
    if (s.is_ground_truth) return { label: s.variant, layers: [{ ...own, look: "truth" }] };
    return {
      label: s.variant,
      layers: [{ gltf: truth.gltf, source: truth.stim.url, look: "truth" }, { ...own, look: "variant" }],
    };
  });
}

// Focusable so that a keyboard can scroll a long list of methods and parameters.
function MethodList({ set }: { set: PreviewSet | null }) {
  return (
    <aside className="side" tabIndex={0} aria-labelledby="methods-h">
      <h2 id="methods-h">Methods, left to right</h2>
      <ol className="methods">
        {(set ? orderedStimuli(set, []).map((x) => x.stim) : []).map((s) => (
          <li key={s.stimulus_id}>
            <strong>{s.variant}</strong>
            {s.method !== s.variant ? ` — ${s.method}` : ""}
            {describe(s.params)}
            {s.is_ground_truth ? " (ground truth)" : ""}
          </li>
        ))}
      </ol>
    </aside>
  );
}

interface HeaderProps {
  surveyId: string;
  data: PreviewData;
  setId: string;
  onSet: (id: string) => void;
  overlay: boolean;
  onOverlay: (on: boolean) => void;
}

function PreviewHeader({ surveyId, data, setId, onSet, overlay, onOverlay }: HeaderProps) {
  return (
    <header className="set-header">
      <h1>Preview: {surveyId}</h1>
      <div className="actions">
        <label>
          Set{" "}
          <select value={setId} onChange={(e) => onSet(e.target.value)} data-testid="preview-set">
            {data.sets.map((s) => (
              <option key={s.set_id} value={s.set_id}>
                {s.section_id} / {s.set_id} ({s.clip}, {s.priority})
              </option>
            ))}
          </select>
        </label>
        <label className="check">
          <input type="checkbox" checked={overlay} onChange={(e) => onOverlay(e.target.checked)} />
          Overlay: ground truth (green) under each variant (red)
        </label>
      </div>
    </header>
  );
}

export function Preview({ surveyId }: { surveyId: string }) {
  const [data, setData] = useState<PreviewData | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [setId, setSetId] = useState<string>("");
  const [overlay, setOverlay] = useState(false);
  const [gltfs, setGltfs] = useState<{ setId: string; gltfs: GLTF[] } | null>(null);
  const [loaded, setLoaded] = useState(0);

  useEffect(() => {
    api
      .preview(surveyId)
      .then((d) => {
        setData(d);
        setSetId(d.sets[0]?.set_id ?? "");
      })
      .catch((err: unknown) => {
        const needsLogin = err instanceof ApiError && (err.status === 401 || err.status === 403);
        setError(needsLogin ? "Please log in as a researcher first: /admin/login" : String(err));
      });
  }, [surveyId]);

  const set = data?.sets.find((s) => s.set_id === setId) ?? null;

  useEffect(() => {
    if (!set) return;
    let cancelled = false;
    loadSet(
      set.stimuli.map((s) => s.url),
      (f) => !cancelled && setLoaded(f),
    )
      .then((g) => !cancelled && setGltfs({ setId: set.set_id, gltfs: g }))
      .catch((err: unknown) => !cancelled && setError(String(err)));
    return () => {
      cancelled = true;
    };
  }, [set]);

  const lanes = useMemo(
    () => (set && gltfs?.setId === set.set_id ? buildPreviewLanes(set, gltfs.gltfs, overlay) : null),
    [set, gltfs, overlay],
  );

  if (error) return <main className="page narrow" role="alert">{error}</main>;
  if (!data) return <p className="page">Loading…</p>;
  return (
    <main className="page set-page preview">
      <PreviewHeader surveyId={surveyId} data={data} setId={setId} onSet={setSetId} overlay={overlay} onOverlay={setOverlay} />
      <div className="set-body">
        <div className="stage-wrap">
          <Viewer lanes={lanes} setKey={`${setId}:${overlay}`} />
          {!lanes ? (
            <div className="stage-overlay">
              <ProgressBar value={loaded} label={`Loading ${Math.round(loaded * 100)} %`} />
            </div>
          ) : null}
        </div>
        <MethodList set={set} />
      </div>
    </main>
  );
}
