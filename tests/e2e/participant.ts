// Mouse and keyboard ways through each page.
import { expect, type Page } from "@playwright/test";

async function center(page: Page, selector: string): Promise<{ x: number; y: number }> {
  const box = await page.locator(selector).first().boundingBox();
  if (!box) throw new Error(`${selector} is not visible`);
  return { x: box.x + box.width / 2, y: box.y + box.height / 2 };
}

/** Drag with real pointer events, in steps, as dnd-kit's pointer sensor needs to see movement. */
export async function drag(page: Page, from: string, to: string): Promise<void> {
  const a = await center(page, from);
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move(a.x + 8, a.y + 8, { steps: 3 });
  const b = await center(page, to);
  await page.mouse.move(b.x, b.y, { steps: 8 });
  await page.mouse.move(b.x, b.y + 1, { steps: 2 });
  await page.mouse.up();
  // dnd-kit swallows clicks for 50 ms after a drop (so the drop is not also a click); a person
  // never clicks that fast, the test must not either.
  await page.waitForTimeout(300);
}

/** Drag each label from the pool into the ranking, in order, then swap the first to third place. */
export async function rankByMouse(page: Page, order: string[]): Promise<string[]> {
  for (const label of order) {
    await drag(page, `[data-testid="pool-${label}"]`, ".ranked-list li.slot");
  }
  await expect.poll(() => page.locator(".ranked-item").count()).toBe(6);
  await drag(page, `[data-testid="ranked-${order[0]}"]`, `[data-testid="ranked-${order[2]}"]`);
  return [order[1], order[2], order[0], ...order.slice(3)];
}

/** Press Tab (or Shift+Tab, whichever way the target lies) until `selector` has focus. */
export async function tabTo(page: Page, selector: string, maxTabs = 60): Promise<void> {
  for (let i = 0; i < maxTabs; i++) {
    const where = await page
      .locator(selector)
      .first()
      .evaluate((el) => {
        const active = document.activeElement;
        if (el === active) return "here";
        if (!active || active === document.body) return "after";
        return active.compareDocumentPosition(el) & Node.DOCUMENT_POSITION_PRECEDING ? "before" : "after";
      })
      .catch(() => "after");
    if (where === "here") return;
    await page.keyboard.press(where === "before" ? "Shift+Tab" : "Tab");
  }
  throw new Error(`Tab never reached ${selector}`);
}

/** Place every label with Enter, then move the first one down a rank with dnd-kit's keyboard sensor. */
export async function rankByKeyboard(page: Page, order: string[]): Promise<string[]> {
  for (const label of order) {
    await tabTo(page, `[data-testid="pool-${label}"]`);
    await page.keyboard.press("Enter");
  }
  await expect.poll(() => page.locator(".ranked-item").count()).toBe(6);
  await tabTo(page, `[data-testid="ranked-${order[0]}"]`);
  await page.keyboard.press("Space");
  await page.waitForTimeout(200);
  await page.keyboard.press("ArrowDown");
  await page.waitForTimeout(300);
  await page.keyboard.press("Space");
  return [order[1], order[0], ...order.slice(2)];
}

export async function pauseByKeyboard(page: Page): Promise<void> {
  await tabTo(page, '.viewer-controls button:has-text("Pause")');
  await page.keyboard.press("Enter");
  await expect(page.locator(".viewer-controls button").first()).toHaveText("Play");
}

/** The quickest way through a set: watch one loop, pause, click the labels in order, Next. */
export async function answerByClicks(page: Page, order: string[]): Promise<void> {
  await page.waitForFunction(() => (window.__jitterlab?.loops() ?? 0) >= 1, null, { timeout: 60_000 });
  await page.getByRole("button", { name: "Pause" }).click();
  for (const label of order) await page.getByTestId(`pool-${label}`).click();
  await expect(page.locator(".ranked-item")).toHaveCount(6);
  await page.getByRole("button", { name: "Next" }).click();
}

export async function consentAndBegin(page: Page): Promise<void> {
  await page.getByRole("checkbox").check();
  await page.getByRole("button", { name: "Start" }).click();
  await page.getByRole("button", { name: "Begin the study" }).click();
}
