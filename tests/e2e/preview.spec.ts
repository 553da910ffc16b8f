// The researcher's preview: behind the login, any set with the method names, and the overlay of
// the ground truth (green) under each variant (translucent red), all on the one shared clock.
import { expect, test } from "@playwright/test";
import { join } from "node:path";
import { ADMIN, REPO } from "./harness.mjs";
import { BASE, expectSynchronised, SURVEY } from "./helpers";

test("the preview shows method names and overlays the ground truth under each variant", async ({ page }) => {
  const anonymous = await page.request.get(`${BASE()}/admin/api/surveys/${SURVEY()}/preview`, { maxRedirects: 0 });
  expect(anonymous.status()).toBeGreaterThanOrEqual(300); // refused or sent to the login page

  await page.goto(`${BASE()}/admin/login`);
  await page.getByLabel("Username").fill(ADMIN.username);
  await page.getByLabel("Password").fill(ADMIN.password);
  await page.getByRole("button", { name: "Log in" }).click();
  await page.waitForURL((u) => !u.pathname.endsWith("/login"));

  await page.goto(`${BASE()}/admin/surveys/${SURVEY()}/preview`);
  await page.waitForFunction(() => (window.__jitterlab?.lanes().length ?? 0) === 6, null, { timeout: 90_000 });
  const lanes = await page.evaluate(() => window.__jitterlab?.lanes() ?? []);
  expect(lanes.map((l) => l.label)).toEqual(expect.arrayContaining(["ground_truth", "noisy", "savgol", "des", "bspline"]));
  expect(lanes[0].label).toBe("ground_truth");
  await expect(page.locator(".methods li").first()).toContainText("ground_truth");
  await expect(page.locator(".methods")).toContainText("window_length");

  // Pick another set, then switch the overlay on: every variant lane carries the ground truth too.
  const select = page.getByTestId("preview-set");
  const options = await select.locator("option").evaluateAll((o) => o.map((x) => (x as HTMLOptionElement).value));
  expect(options.length).toBeGreaterThan(1);
  await select.selectOption(options[1]);
  await page.getByLabel(/Overlay/).check();
  await page.waitForFunction(
    () => (window.__jitterlab?.lanes() ?? []).filter((l) => l.sources.length === 2).length === 5,
    null,
    { timeout: 90_000 },
  );
  const overlaid = await page.evaluate(() => window.__jitterlab?.lanes() ?? []);
  const truth = overlaid.find((l) => l.label === "ground_truth")?.sources[0];
  for (const lane of overlaid.filter((l) => l.label !== "ground_truth")) {
    expect(lane.sources[0]).toBe(truth); // green ground truth first, the red variant over it
    expect(lane.sources[1]).not.toBe(truth);
  }
  await expectSynchronised(page);
  const times = await page.evaluate(() => window.__jitterlab?.times() ?? []);
  expect(times).toHaveLength(11);
});

test.afterEach(async ({ page }, info) => {
  if (info.status === "passed") await page.screenshot({ path: join(REPO, "build", "screenshots", "preview-overlay.png") });
});
