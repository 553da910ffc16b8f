// Steps a participant takes, shared by the specs. The app is opened with jl_speed=8 (the
// documented test-only playback speed-up) so "one full loop" takes a moment under software GL.
import { expect, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { ADMIN, bundlePath } from "./harness.mjs";
import { consentAndBegin } from "./participant";

/** What global-setup.ts set for this worker's own server (Playwright numbers its workers from 0). */
function perWorker(name: string): string {
  const key = `${name}_${process.env.TEST_PARALLEL_INDEX ?? "0"}`;
  const value = process.env[key];
  if (!value) throw new Error(`${key} is not set: run the suite through playwright.config.ts`);
  return value;
}

export const BASE = () => perWorker("JL_E2E_BASE_URL");
/** This worker's database, for specs that publish surveys of their own. */
export const DATABASE_URL = () => perWorker("JL_E2E_DATABASE_URL");
export const SURVEY = () => process.env.JL_E2E_SURVEY ?? "demo";

/** A survey published on every worker's server: its id and its bundle's folder. */
export interface E2ESurvey {
  id: string;
  bundle: string;
}

/** The demo survey, which most specs take part in. */
export const DEMO = (): E2ESurvey => ({ id: SURVEY(), bundle: bundlePath() });

/** The whole-survey tests' survey (configs/whole.yaml): every kind of page of the demo, one set a section. */
export function WHOLE(): E2ESurvey {
  const id = process.env.JL_E2E_WHOLE_SURVEY;
  const bundle = process.env.JL_E2E_WHOLE_BUNDLE;
  if (!id || !bundle) throw new Error("JL_E2E_WHOLE_SURVEY is not set: run the suite through playwright.config.ts");
  return { id, bundle };
}

export interface Manifest {
  completion: { code: string; redirect_url: string | null };
  sections: { sets: { set_id: string }[] }[];
  training: unknown;
  feedback: { id: string; kind: string }[];
}

export function manifest(survey: E2ESurvey = DEMO()): Manifest {
  return JSON.parse(readFileSync(join(survey.bundle, "manifest.json"), "utf8")) as Manifest;
}

export function totalSets(survey: E2ESurvey = DEMO()): number {
  return manifest(survey).sections.reduce((n, s) => n + s.sets.length, 0);
}

export function participantUrl(prolificPid: string, survey: E2ESurvey = DEMO()): string {
  return `${BASE()}/s/${survey.id}?PROLIFIC_PID=${prolificPid}&STUDY_ID=e2e-study&SESSION_ID=${prolificPid}-session&jl_speed=8`;
}

export interface ShownSet {
  setId: string;
  lanes: { label: string; sources: string[] }[];
}

/** Wait until a set's six characters are on screen and return what is shown where. */
export async function waitForSet(page: Page, n: number, total: number): Promise<ShownSet> {
  const progress = page.getByRole("progressbar", { name: `Set ${n} of ${total}` });
  const intro = page.getByRole("button", { name: "Continue to the next section" });
  // Where the criterion changes, a page says so first: the participant reads it and continues.
  await expect(progress.or(intro)).toBeVisible({ timeout: 60_000 });
  if (await intro.isVisible()) {
    await expect(page.getByRole("heading", { level: 1 })).toContainText("New section");
    await intro.press("Enter");
  }
  await expect(progress).toBeVisible({ timeout: 60_000 });
  const setId = await page.locator(".set-page").getAttribute("data-set-id");
  if (!setId) throw new Error("the set page has no data-set-id");
  await page.waitForFunction(() => (window.__jitterlab?.lanes().length ?? 0) === 6, null, { timeout: 90_000 });
  const lanes = await page.evaluate(() => window.__jitterlab?.lanes() ?? []);
  return { setId, lanes };
}

/** A new participant `name` at 1280 x 720 on the first set, its six characters drawn and playback paused. */
export async function pausedOnFirstSet(page: Page, name: string): Promise<void> {
  await page.setViewportSize({ width: 1280, height: 720 });
  await page.goto(participantUrl(`${name}-${Date.now()}`));
  await consentAndBegin(page);
  await waitForSet(page, 1, totalSets());
  await page.waitForFunction(() => window.__jitterlab?.firstSyncedFrameAt() != null);
  await page.getByRole("button", { name: "Pause" }).click();
}

/** Over several rendered frames, all six characters show one and the same animation time. */
export async function expectSynchronised(page: Page): Promise<void> {
  const samples = await page.evaluate(
    () =>
      new Promise<number[][]>((resolve) => {
        const out: number[][] = [];
        const step = () => {
          out.push(window.__jitterlab?.times() ?? []);
          if (out.length < 4) requestAnimationFrame(step);
          else resolve(out);
        };
        requestAnimationFrame(step);
      }),
  );
  for (const times of samples) {
    expect(times.length).toBeGreaterThanOrEqual(6);
    expect(new Set(times).size, `six times differ: ${times.join(", ")}`).toBe(1);
  }
  expect(new Set(samples.map((t) => t[0])).size, "the animation does not advance").toBeGreaterThan(1);
}

export async function waitForFullLoop(page: Page): Promise<void> {
  await page.waitForFunction(() => (window.__jitterlab?.loops() ?? 0) >= 1, null, { timeout: 60_000 });
}

export async function rankedOrder(page: Page): Promise<string[]> {
  return page.locator(".ranked-item").evaluateAll((els) => els.map((e) => e.getAttribute("data-label") ?? ""));
}

/** A deterministic, set-dependent ranking, so different sets get different answers. */
export function orderFor(i: number): string[] {
  const labels = ["A", "B", "C", "D", "E", "F"];
  const rotated = labels.slice(i % 6).concat(labels.slice(0, i % 6));
  return i % 2 ? rotated.reverse() : rotated;
}

export async function session(page: Page): Promise<{ participantId: string; token: string }> {
  const raw = await page.evaluate((k) => localStorage.getItem(k), `jitterlab:session:${SURVEY()}`);
  if (!raw) throw new Error("no session in localStorage");
  return JSON.parse(raw) as { participantId: string; token: string };
}

export async function serverAnswers(page: Page): Promise<Record<string, string[]>> {
  const s = await session(page);
  const r = await page.request.get(`${BASE()}/api/v1/participants/${s.participantId}`, {
    headers: { Authorization: `Bearer ${s.token}` },
  });
  expect(r.status()).toBe(200);
  return ((await r.json()) as { answered: Record<string, string[]> }).answered;
}

/** The participant's sets as assigned (section by section, in the order shown), from the server. */
export async function assignedSets(page: Page): Promise<string[][]> {
  const s = await session(page);
  const r = await page.request.get(`${BASE()}/api/v1/participants/${s.participantId}`, {
    headers: { Authorization: `Bearer ${s.token}` },
  });
  expect(r.status()).toBe(200);
  const { assignment } = (await r.json()) as { assignment: { sections: { sets: { set_id: string }[] }[] } };
  return assignment.sections.map((section) => section.sets.map((set) => set.set_id));
}

/** Rank `setIds` through the API as the app sends a ranking (for specs about the pages after them). */
export async function rankThroughApi(page: Page, setIds: string[]): Promise<void> {
  const s = await session(page);
  for (const [i, setId] of setIds.entries()) {
    const r = await page.request.put(`${BASE()}/api/v1/participants/${s.participantId}/rankings/${setId}`, {
      headers: { Authorization: `Bearer ${s.token}` },
      data: { ranking: orderFor(i) },
    });
    expect(r.status(), `ranking of ${setId}`).toBe(200);
  }
}

/** Log in as the suite's researcher. */
export async function logIn(page: Page): Promise<void> {
  await page.goto(`${BASE()}/admin/login`);
  await page.getByLabel("Username").fill(ADMIN.username);
  await page.getByLabel("Password").fill(ADMIN.password);
  await page.getByRole("button", { name: "Log in" }).click();
  await page.waitForURL((u) => !u.pathname.endsWith("/login"));
}

/** Log in as the suite's researcher and fetch the tidy CSV export. */
export async function exportCsv(page: Page, survey: E2ESurvey = DEMO()): Promise<Record<string, string>[]> {
  await logIn(page);
  const r = await page.request.get(`${BASE()}/admin/surveys/${survey.id}/export.csv`);
  expect(r.status()).toBe(200);
  return parseCsv(await r.text());
}

export function parseCsv(text: string): Record<string, string>[] {
  const rows: string[][] = [];
  let row: string[] = [];
  let field = "";
  let quoted = false;
  for (let i = 0; i < text.length; i++) {
    const ch = text[i];
    if (quoted) {
      if (ch === '"' && text[i + 1] === '"') {
        field += '"';
        i++;
      } else if (ch === '"') quoted = false;
      else field += ch;
    } else if (ch === '"') quoted = true;
    else if (ch === ",") {
      row.push(field);
      field = "";
    } else if (ch === "\n" || ch === "\r") {
      if (ch === "\r" && text[i + 1] === "\n") i++;
      row.push(field);
      rows.push(row);
      row = [];
      field = "";
    } else field += ch;
  }
  if (field || row.length) rows.push([...row, field]);
  const [header, ...body] = rows;
  return body.filter((r) => r.length === header.length).map((r) => Object.fromEntries(header.map((h, i) => [h, r[i]])));
}

/** The stimulus id in a .glb URL (/api/v1/stimuli/<id>.glb). */
export function stimulusId(url: string): string {
  const m = url.match(/\/([0-9a-f]+)\.glb(\?[^/]*)?$/);
  if (!m) throw new Error(`not a stimulus URL: ${url}`);
  return m[1];
}
