// axe-core on every page a participant or a researcher meets: no violation of any rule axe runs
// by default (WCAG 2.x A and AA and best practices).
import AxeBuilder from "@axe-core/playwright";
import { expect, test, type Page } from "@playwright/test";
import { ADMIN } from "./harness.mjs";
import { assignedSets, BASE, participantUrl, rankThroughApi, SURVEY, totalSets, waitForSet } from "./helpers";
import { answerByClicks, consentAndBegin } from "./participant";

async function expectNoViolations(page: Page, where: string): Promise<void> {
  const result = await new AxeBuilder({ page }).analyze();
  const found = result.violations.map((v) => `${v.id} (${v.impact}): ${v.nodes.map((n) => n.target.join(" ")).join(" | ")}`);
  expect(found, `axe on ${where}`).toEqual([]);
}

test("every participant page passes axe", async ({ page }) => {
  await page.goto(participantUrl(`axe-${Date.now()}`));
  await expect(page.getByRole("button", { name: "Start" })).toBeVisible();
  await page.getByRole("checkbox").check();
  await expectNoViolations(page, "the welcome and consent page");
  await page.getByRole("button", { name: "Start" }).click();
  await expect(page.getByRole("button", { name: "Begin the study" })).toBeVisible();
  await expectNoViolations(page, "the instructions");
  const practice = page.getByRole("button", { name: "Try a practice set" });
  if (await practice.count()) {
    await practice.click();
    await page.waitForFunction(() => (window.__jitterlab?.lanes().length ?? 0) >= 2, null, { timeout: 90_000 });
    await expectNoViolations(page, "the practice set");
    await answerByClicks(page, ["A", "B", "C", "D", "E", "F"]);
  } else {
    await page.getByRole("button", { name: "Begin the study" }).click();
  }
  await page.waitForFunction(() => (window.__jitterlab?.lanes().length ?? 0) >= 2, null, { timeout: 90_000 });
  await expectNoViolations(page, "a set page");
  // A label picked up by keyboard (dnd-kit's keyboard sensor) is marked and still passes.
  await page.getByTestId("pool-A").click();
  await page.getByTestId("ranked-A").focus();
  await page.keyboard.press("Space");
  await expect(page.locator(".ranked-item.picked")).toHaveCount(1);
  await expectNoViolations(page, "a set page with a label picked up");
  await page.keyboard.press("Escape");
});

test("the section intro, feedback and completion pages pass axe", async ({ page }) => {
  // The sets before each page are ranked through the API and the page reloaded (the app resumes there):
  // survey.spec.ts ranks every set of a survey (configs/whole.yaml) in the app, by mouse and by keyboard.
  await page.goto(participantUrl(`axe-late-${Date.now()}`));
  await consentAndBegin(page);
  await waitForSet(page, 1, totalSets());
  const sections = await assignedSets(page);
  expect(sections.length, "a later section is announced").toBeGreaterThan(1);
  await rankThroughApi(page, sections[0]);
  await page.reload();
  await expect(page.getByRole("button", { name: "Continue to the next section" })).toBeVisible({ timeout: 60_000 });
  await expectNoViolations(page, "the section intro");
  await rankThroughApi(page, sections.slice(1).flat());
  await page.reload();
  await expect(page.getByRole("button", { name: "Submit" })).toBeVisible({ timeout: 60_000 });
  await expectNoViolations(page, "the feedback page");
  await page.getByRole("button", { name: "Submit" }).click();
  await expect(page.getByTestId("completion-code")).toBeVisible({ timeout: 60_000 });
  await expectNoViolations(page, "the completion page");
});

test("the screen-out page passes axe", async ({ page }) => {
  await page.goto(`${BASE()}/s/${SURVEY()}?PROLIFIC_PID=axe-declined`);
  await page.getByRole("button", { name: "I do not want to take part" }).click();
  await expect(page.getByTestId("screened-out")).toBeVisible();
  await expectNoViolations(page, "the screen-out page");
});

test("every researcher page passes axe", async ({ page }) => {
  await page.goto(`${BASE()}/admin/login`);
  await expectNoViolations(page, "the login page");
  await page.getByLabel("Username").fill(ADMIN.username);
  await page.getByLabel("Password").fill(ADMIN.password);
  await page.getByRole("button", { name: "Log in" }).click();
  await page.waitForURL((u) => !u.pathname.endsWith("/login"));
  await expectNoViolations(page, "the survey list");
  for (const path of [`/admin/surveys/${SURVEY()}`, `/admin/surveys/${SURVEY()}/report`]) {
    await page.goto(`${BASE()}${path}`);
    await expectNoViolations(page, path);
  }
  await page.goto(`${BASE()}/admin/surveys/${SURVEY()}/preview`);
  await page.waitForFunction(() => (window.__jitterlab?.lanes().length ?? 0) >= 2, null, { timeout: 90_000 });
  await expectNoViolations(page, "the preview");
});
