// Before consent: a browser that cannot show the study as meant is told so in plain words, and the
// server records why the person stopped (POST .../screenouts, answered 201).
import { chromium, expect, test, type Page } from "@playwright/test";
import { BASE, DATABASE_URL, SURVEY } from "./helpers";
import { buildAndPublish, CHROMIUM, CHROMIUM_ARGS } from "./harness.mjs";

async function expectScreenout(page: Page, url: string, reason: string, words: RegExp): Promise<void> {
  const posted = page.waitForResponse((r) => r.url().endsWith("/screenouts") && r.request().method() === "POST");
  await page.goto(url);
  const note = page.getByTestId("screened-out");
  await expect(note).toHaveAttribute("data-reason", reason, { timeout: 60_000 });
  await expect(note).toHaveText(words);
  await expect(page.getByRole("button", { name: "Start" })).toHaveCount(0);
  const r = await posted;
  expect(r.status()).toBe(201);
  expect(r.request().postDataJSON()).toMatchObject({ reason, prolific_pid: "screen-test" });
}

test("a phone-sized window is told the screen is too small, and the server records it", async ({ page }) => {
  await page.setViewportSize({ width: 390, height: 740 });
  await expectScreenout(page, `${BASE()}/s/${SURVEY()}?PROLIFIC_PID=screen-test`, "small_screen", /too small/);
});

test("a machine below the study's min_fps is told playback is not smooth enough", async ({ page }) => {
  const db = DATABASE_URL();
  const survey = buildAndPublish("tests/e2e/configs/slow.yaml", db);
  await expectScreenout(page, `${BASE()}/s/${survey}?PROLIFIC_PID=screen-test`, "low_fps", /cannot play the animations smoothly/);
});

test("a browser without WebGL is told the study needs 3D graphics", async () => {
  const browser = await chromium.launch({ executablePath: CHROMIUM, args: [...CHROMIUM_ARGS, "--disable-webgl", "--disable-3d-apis"] });
  try {
    const page = await browser.newPage({ viewport: { width: 960, height: 600 } });
    await expectScreenout(page, `${BASE()}/s/${SURVEY()}?PROLIFIC_PID=screen-test`, "no_webgl", /needs 3D graphics/);
  } finally {
    await browser.close();
  }
});

test("declining is recorded and thanked", async ({ page }) => {
  await page.goto(`${BASE()}/s/${SURVEY()}?PROLIFIC_PID=screen-test`);
  const posted = page.waitForResponse((r) => r.url().endsWith("/screenouts"));
  await page.getByRole("button", { name: "I do not want to take part" }).click();
  await expect(page.getByTestId("screened-out")).toHaveAttribute("data-reason", "declined");
  expect((await posted).status()).toBe(201);
});
