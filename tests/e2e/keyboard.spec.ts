// Keyboard reordering (Space, arrow, Space) with the animation playing on a CPU slowed 20-fold
// (Chrome DevTools Protocol Emulation.setCPUThrottlingRate): every move must land, with no pause
// between the keys, because each key changes the ranking itself rather than waiting for a frame.
import { expect, test } from "@playwright/test";
import { participantUrl, rankedOrder, totalSets, waitForSet } from "./helpers";
import { consentAndBegin } from "./participant";

test("keyboard moves land under 20x CPU throttling, each key press without waiting", async ({ page }) => {
  await page.goto(participantUrl(`keys-throttled-${Date.now()}`));
  await consentAndBegin(page);
  await waitForSet(page, 1, totalSets());
  for (const label of ["A", "B", "C", "D", "E", "F"]) await page.getByTestId(`pool-${label}`).click();
  await expect.poll(() => rankedOrder(page)).toEqual(["A", "B", "C", "D", "E", "F"]);

  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Emulation.setCPUThrottlingRate", { rate: 20 });
  try {
    let expected = ["A", "B", "C", "D", "E", "F"];
    const moves: [string, "ArrowDown" | "ArrowUp"][] = [
      ["A", "ArrowDown"],
      ["A", "ArrowDown"],
      ["F", "ArrowUp"],
      ["C", "ArrowUp"],
      ["E", "ArrowDown"],
    ];
    for (const [label, key] of moves) {
      await page.getByTestId(`ranked-${label}`).focus();
      await page.keyboard.press("Space");
      await page.keyboard.press(key);
      await page.keyboard.press("Space");
      const at = expected.indexOf(label);
      const to = Math.max(0, Math.min(expected.length - 1, at + (key === "ArrowUp" ? -1 : 1)));
      expected = [...expected];
      expected.splice(at, 1);
      expected.splice(to, 0, label);
      await expect.poll(() => rankedOrder(page), { timeout: 60_000 }).toEqual(expected);
    }
    // Picked up, moved twice, then Escape: the order is as before the pick-up, and it is marked while picked.
    await page.getByTestId("ranked-B").focus();
    await page.keyboard.press("Space");
    await expect(page.locator(".ranked-item.picked")).toHaveAttribute("data-label", "B");
    await page.keyboard.press("ArrowUp");
    await page.keyboard.press("ArrowUp");
    await page.keyboard.press("Escape");
    await expect.poll(() => rankedOrder(page), { timeout: 60_000 }).toEqual(expected);
    await expect(page.locator(".ranked-item.picked")).toHaveCount(0);
  } finally {
    await cdp.send("Emulation.setCPUThrottlingRate", { rate: 1 });
  }
});
