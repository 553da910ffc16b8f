// Whole surveys in the real browser against the real server: by mouse (drag and drop) and by
// keyboard alone. The database, read back through the researcher's CSV export, must hold every
// ranking with the screen position of each stimulus exactly as the browser showed it. The survey
// (configs/whole.yaml) has every kind of page the demo has, with one set a section.
import { expect, test, type Page } from "@playwright/test";
import { mkdirSync } from "node:fs";
import { join } from "node:path";
import {
  expectSynchronised,
  exportCsv,
  manifest,
  orderFor,
  participantUrl,
  rankedOrder,
  stimulusId,
  totalSets,
  waitForFullLoop,
  waitForSet,
  type ShownSet,
  WHOLE,
} from "./helpers";
import { REPO } from "./harness.mjs";
import { pauseByKeyboard, rankByKeyboard, rankByMouse, tabTo } from "./participant";

interface Given {
  shown: ShownSet;
  ranking: string[];
}

async function expectCompletion(page: Page): Promise<void> {
  const m = manifest(WHOLE());
  await expect(page.getByTestId("completion-code")).toHaveText(m.completion.code, { timeout: 60_000 });
  if (m.completion.redirect_url) {
    await expect(page.getByRole("link", { name: "Return to Prolific" })).toHaveAttribute("href", m.completion.redirect_url);
  }
}

test("a mouse participant completes the survey and every ranking is stored with its positions", async ({ page }) => {
  const pid = `mouse-${Date.now()}`;
  await page.goto(participantUrl(pid, WHOLE()));
  const start = page.getByRole("button", { name: "Start" });
  await expect(start).toBeDisabled(); // consent is required
  await page.getByRole("checkbox").check();
  await start.click();
  await page.getByRole("button", { name: "Begin the study" }).click();

  const total = totalSets(WHOLE());
  const given: Given[] = [];
  const t0 = Date.now();
  for (let i = 0; i < total; i++) {
    const shown = await waitForSet(page, i + 1, total);
    await expectSynchronised(page);
    const next = page.getByRole("button", { name: "Next" });
    await expect(next).toBeDisabled();
    if (i === 0) {
      await page.setViewportSize({ width: 1280, height: 720 });
      await page.waitForTimeout(1500);
      mkdirSync(join(REPO, "build", "screenshots"), { recursive: true });
      await page.screenshot({ path: join(REPO, "build", "screenshots", "set-page.png") });
      await page.setViewportSize({ width: 960, height: 600 });
    }
    // Software GL makes every input event wait for a frame: watch one loop, then pause (as a
    // participant may) so the drags run without the renderer competing for the CPU.
    await waitForFullLoop(page);
    await page.getByRole("button", { name: "Pause" }).click();
    const ranking = await rankByMouse(page, orderFor(i));
    expect(await rankedOrder(page)).toEqual(ranking);
    await expect(next).toBeEnabled();
    await next.click();
    given.push({ shown, ranking });
    console.log(`set ${i + 1}/${total} done at ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  }

  await page.getByRole("radio", { name: "4" }).check();
  const textboxes = page.getByRole("textbox");
  await textboxes.first().fill("Looked at the feet.");
  await page.getByRole("button", { name: "Submit" }).click();
  await expectCompletion(page);

  const rows = (await exportCsv(page, WHOLE())).filter((r) => r.prolific_pid === pid);
  expect(rows).toHaveLength(total * 6);
  for (const { shown, ranking } of given) {
    const setRows = rows.filter((r) => r.set_id === shown.setId);
    expect(setRows, `rows of ${shown.setId}`).toHaveLength(6);
    for (const lane of shown.lanes) {
      const row = setRows.find((r) => r.label === lane.label);
      expect(row, `${shown.setId} label ${lane.label}`).toBeDefined();
      expect(row?.stimulus_id).toBe(stimulusId(lane.sources[0]));
      expect(Number(row?.rank)).toBe(ranking.indexOf(lane.label) + 1);
      expect(Number(row?.position)).toBe("ABCDEF".indexOf(lane.label) + 1);
      expect(Number(row?.loops_watched)).toBeGreaterThanOrEqual(1);
      // The frame rate the participant saw, measured by the stage while the set played.
      expect(Number(row?.playback_fps), `${shown.setId} playback_fps`).toBeGreaterThan(0);
      expect(Number(row?.playback_frames), `${shown.setId} playback_frames`).toBeGreaterThanOrEqual(1);
      expect(["false", "False", "0"]).toContain(row?.tab_hidden);
    }
  }
});

test("a keyboard-only participant completes the survey, practice set included", async ({ page }) => {
  const pid = `keys-${Date.now()}`;
  await page.goto(participantUrl(pid, WHOLE()));
  await tabTo(page, 'input[type="checkbox"]');
  await page.keyboard.press("Space");
  await tabTo(page, 'button:has-text("Start")');
  await page.keyboard.press("Enter");

  const hasTraining = manifest(WHOLE()).training !== null;
  if (hasTraining) {
    await tabTo(page, 'button:has-text("Try a practice set")');
    await page.keyboard.press("Enter");
    await page.waitForFunction(() => (window.__jitterlab?.lanes().length ?? 0) === 6, null, { timeout: 90_000 });
    await waitForFullLoop(page);
    await pauseByKeyboard(page);
    await rankByKeyboard(page, orderFor(5));
    await tabTo(page, 'button:has-text("Next")');
    await page.keyboard.press("Enter");
  } else {
    await tabTo(page, 'button:has-text("Begin the study")');
    await page.keyboard.press("Enter");
  }

  const total = totalSets(WHOLE());
  const answers: Record<string, string[]> = {};
  for (let i = 0; i < total; i++) {
    const shown = await waitForSet(page, i + 1, total);
    await waitForFullLoop(page);
    await pauseByKeyboard(page);
    const ranking = await rankByKeyboard(page, orderFor(i + 3));
    expect(await rankedOrder(page)).toEqual(ranking);
    await tabTo(page, 'button:has-text("Next")');
    await page.keyboard.press("Enter");
    answers[shown.setId] = ranking;
  }

  await tabTo(page, 'input[type="radio"]');
  await page.keyboard.press("ArrowRight"); // radios move with the arrow keys
  await tabTo(page, "textarea");
  await page.keyboard.type("Keyboard only.");
  await tabTo(page, 'button:has-text("Submit")');
  await page.keyboard.press("Enter");
  await expectCompletion(page);

  const rows = (await exportCsv(page, WHOLE())).filter((r) => r.prolific_pid === pid);
  expect(rows).toHaveLength(total * 6);
  for (const [setId, ranking] of Object.entries(answers)) {
    const byRank = rows
      .filter((r) => r.set_id === setId)
      .sort((a, b) => Number(a.rank) - Number(b.rank))
      .map((r) => r.label);
    expect(byRank, setId).toEqual(ranking);
  }
});
