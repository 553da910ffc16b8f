// Reloading mid-survey resumes at the same set with the same screen order, and a second tab of
// the same survey follows the first instead of starting or duplicating anything.
import { expect, test } from "@playwright/test";
import {
  exportCsv,
  orderFor,
  participantUrl,
  rankedOrder,
  serverAnswers,
  session,
  totalSets,
  waitForFullLoop,
  waitForSet,
} from "./helpers";
import { answerByClicks, consentAndBegin } from "./participant";

test("a reload mid-survey resumes at the same set, same positions, answers kept", async ({ page, context }) => {
  const total = totalSets();
  await page.goto(participantUrl(`reload-${Date.now()}`));
  await consentAndBegin(page);
  const first = await waitForSet(page, 1, total);
  await answerByClicks(page, orderFor(0));
  const second = await waitForSet(page, 2, total);
  const before = await session(page);
  await expect.poll(() => serverAnswers(page)).toEqual({ [first.setId]: orderFor(0) });

  await page.reload();
  const again = await waitForSet(page, 2, total);
  expect(again).toEqual(second); // same set id, same stimulus at every label
  expect(await session(page)).toEqual(expect.objectContaining(before));

  // A second tab joins the same participant at the same set...
  const tab2 = await context.newPage();
  await tab2.goto(participantUrl("ignored-second-tab"));
  const inTab2 = await waitForSet(tab2, 2, total);
  expect(inTab2.setId).toBe(second.setId);
  expect((await session(tab2)).participantId).toBe(before.participantId);

  // ...and moves on when the first tab answers, without answering anything itself.
  await answerByClicks(page, orderFor(1));
  const third = await waitForSet(page, 3, total);
  const followed = await waitForSet(tab2, 3, total);
  expect(followed.setId).toBe(third.setId);
  await expect.poll(() => serverAnswers(page)).toEqual({
    [first.setId]: orderFor(0),
    [second.setId]: orderFor(1),
  });
});

test("a partial ranking survives a reload and is shared with a second tab, which says it is one", async ({ page, context }) => {
  const total = totalSets();
  await page.goto(participantUrl(`partial-${Date.now()}`));
  await consentAndBegin(page);
  const shown = await waitForSet(page, 1, total);
  await page.getByRole("button", { name: "Pause" }).click();
  for (const label of ["C", "A", "F"]) await page.getByTestId(`pool-${label}`).click();
  await expect.poll(() => rankedOrder(page)).toEqual(["C", "A", "F"]);

  await page.reload();
  const again = await waitForSet(page, 1, total);
  expect(again.setId).toBe(shown.setId);
  await expect.poll(() => rankedOrder(page)).toEqual(["C", "A", "F"]);
  await expect(page.getByTestId("pool-B")).toBeVisible();

  const tab2 = await context.newPage();
  await tab2.goto(participantUrl("ignored-second-tab"));
  await waitForSet(tab2, 1, total);
  await expect.poll(() => rankedOrder(tab2)).toEqual(["C", "A", "F"]);
  // Both tabs know about each other.
  await expect(tab2.getByTestId("other-tab")).toBeVisible();
  await expect(page.getByTestId("other-tab")).toBeVisible();
  // A label placed in one tab shows in the other.
  await tab2.getByRole("button", { name: "Pause" }).click();
  await tab2.getByTestId("pool-B").click();
  await expect.poll(() => rankedOrder(page)).toEqual(["C", "A", "F", "B"]);
  // Nothing was sent: the set is not answered yet.
  expect(await serverAnswers(page)).toEqual({});
});

test("loops watched survive a reload with the partial ranking, and reach the CSV", async ({ page }) => {
  const total = totalSets();
  const pid = `loops-${Date.now()}`;
  await page.goto(participantUrl(pid));
  await consentAndBegin(page);
  const shown = await waitForSet(page, 1, total);
  await waitForFullLoop(page);
  await page.getByRole("button", { name: "Pause" }).click();
  for (const label of ["B", "D"]) await page.getByTestId(`pool-${label}`).click();
  const before = await page.evaluate(() => window.__jitterlab?.loops() ?? 0);
  expect(before).toBeGreaterThanOrEqual(1);
  await expect(page.getByTestId("loops")).toHaveText(before === 1 ? "Watched once" : `Watched ${before} times`);

  await page.reload();
  expect((await waitForSet(page, 1, total)).setId).toBe(shown.setId);
  await page.getByRole("button", { name: "Pause" }).click();
  await expect.poll(() => rankedOrder(page)).toEqual(["B", "D"]);
  // This page's clock starts again; the count shown is what was watched before plus what played since.
  const since = await page.evaluate(() => window.__jitterlab?.loops() ?? 0);
  const watched = before + since;
  await expect(page.getByTestId("loops")).toHaveText(watched === 1 ? "Watched once" : `Watched ${watched} times`);
  // Already watched: Next needs the ranking only, not another loop.
  for (const label of ["A", "C", "E", "F"]) await page.getByTestId(`pool-${label}`).click();
  await expect(page.getByRole("button", { name: "Next" })).toBeEnabled();
  await page.getByRole("button", { name: "Next" }).click();
  await waitForSet(page, 2, total);
  await expect.poll(async () => Object.keys(await serverAnswers(page))).toEqual([shown.setId]);

  const rows = (await exportCsv(page)).filter((r) => r.prolific_pid === pid && r.set_id === shown.setId);
  expect(rows).toHaveLength(6);
  for (const row of rows) expect(Number(row.loops_watched)).toBe(watched);
});
