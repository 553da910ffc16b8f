// Running a study from the dashboard (issue 26): pausing shows newcomers the closed-survey page while someone
// already in goes on; a withdrawal is deleted after a confirmation page. Short: no set is played.
import { expect, test } from "@playwright/test";
import { BASE, logIn, participantUrl, SURVEY } from "./helpers";

const dashboard = () => `${BASE()}/admin/surveys/${SURVEY()}`;

test("a paused survey shows newcomers the closed page; who is in goes on", async ({ page, browser }) => {
  // Someone started before the pause: their page resumes (the welcome's consent is behind them).
  const inside = await browser.newPage();
  await inside.goto(participantUrl(`inside-${Date.now()}`));
  await inside.getByRole("checkbox").check();
  await inside.getByRole("button", { name: "Start" }).click();
  await expect(inside.getByRole("button", { name: "Begin the study" })).toBeVisible();
  await logIn(page);
  await page.goto(dashboard());
  await page.getByTestId("state-pause").click();
  await expect(page.getByTestId("survey-status")).toContainText("paused");
  try {
    const newcomer = await browser.newPage();
    await newcomer.goto(participantUrl(`late-${Date.now()}`));
    await expect(newcomer.getByTestId("survey-closed")).toHaveAttribute("data-status", "paused");
    await expect(newcomer.getByRole("alert")).toContainText("paused");
    await inside.reload();
    await expect(inside.getByTestId("survey-closed")).toHaveCount(0);
    await expect(inside.getByRole("button", { name: "Begin the study" })).toBeVisible();
  } finally {
    await page.getByTestId("state-open").click(); // the other specs share this survey
    await expect(page.getByTestId("survey-status")).toContainText("open");
  }
});

test("a withdrawal is deleted from the dashboard after a confirmation", async ({ page }) => {
  const pid = `withdraw-${Date.now()}`;
  const started = await page.request.post(`${BASE()}/api/v1/surveys/${SURVEY()}/participants`, {
    data: { prolific_pid: pid, session_id: `${pid}-session` },
  });
  expect(started.status()).toBe(201);
  await logIn(page);
  await page.goto(dashboard());
  const before = Number(await page.getByTestId("deletions").textContent());
  await page.getByLabel(/Prolific id of a participant who withdrew/).fill(pid);
  await page.getByTestId("withdraw").click();
  await expect(page.getByRole("alert")).toContainText("This deletes 1 participant");
  await page.getByTestId("confirm-delete").click();
  await expect(page.getByTestId("deleted")).toHaveText("Deleted 1 participant.");
  await expect(page.getByTestId("deletions")).toHaveText(String(before + 1));
  const csv = await page.request.get(`${BASE()}/admin/surveys/${SURVEY()}/participants.csv`);
  expect(await csv.text()).not.toContain(pid);
});
