// An answer given while the network is cut is kept in local storage and delivered, once, when
// the connection returns.
import { expect, test } from "@playwright/test";
import { orderFor, participantUrl, serverAnswers, session, totalSets, waitForSet } from "./helpers";
import { answerByClicks, consentAndBegin } from "./participant";

test("a submission during a network cut is delivered after it returns", async ({ page, context }) => {
  const total = totalSets();
  await page.goto(participantUrl(`offline-${Date.now()}`));
  await consentAndBegin(page);
  const first = await waitForSet(page, 1, total);
  // Let the background preload of the next set finish before the cut.
  await page.waitForLoadState("networkidle");

  await context.setOffline(true);
  await answerByClicks(page, orderFor(2));
  await expect(page.getByText("You are offline")).toBeVisible();
  await expect(page.getByTestId("pending")).toHaveText("1 answer waiting to be sent.");
  // The participant goes on: the next set was preloaded, so it shows even offline.
  await waitForSet(page, 2, total);
  // With both banners up at 1280 x 720, the playback controls and Next stay on screen.
  await page.setViewportSize({ width: 1280, height: 720 });
  await expect(page.getByTestId("pending")).toBeVisible();
  for (const name of ["Restart", "Next"]) await expect(page.getByRole("button", { name })).toBeInViewport({ ratio: 1 });
  await page.setViewportSize({ width: 960, height: 600 });
  const { participantId } = await session(page);
  const queued = await page.evaluate(() => localStorage.getItem("jitterlab:queue:demo"));
  expect(queued).toContain(`${participantId}/rankings/${first.setId}`);
  await page.waitForTimeout(2000); // a few backoff rounds while offline
  expect(await serverAnswers(page)).toEqual({});

  await context.setOffline(false);
  await expect.poll(() => serverAnswers(page), { timeout: 30_000 }).toEqual({ [first.setId]: orderFor(2) });
  await expect(page.getByTestId("pending")).toHaveCount(0);
  expect(JSON.parse((await page.evaluate(() => localStorage.getItem("jitterlab:queue:demo"))) ?? "[]")).toEqual([]);
});
