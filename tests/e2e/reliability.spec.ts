// Faults seen from the participant's browser (real Chromium, real server): the server refusing answers
// with 503 (what it sends when its database is full or read-only: tests/reliability/test_storage_faults.py),
// the network cut for two sets, and the tab closed with an answer still queued. In every case each answer
// must reach the server exactly once: counted from the server's own "stored": true acknowledgements.
import { expect, test, type BrowserContext } from "@playwright/test";
import { BASE, orderFor, participantUrl, session, totalSets, waitForSet } from "./helpers";
import { answerByClicks, consentAndBegin } from "./participant";

const RANKINGS = /\/api\/v1\/participants\/[^/]+\/rankings\/([^/?]+)$/;

interface Stores {
  /** set id -> the server's `stored` flag of every successful ranking PUT for it */
  flags: Map<string, boolean[]>;
  /** set ids in the order the server's acknowledgements arrived */
  order: string[];
}

/**
 * Watch the ranking PUTs from now on; the function returned gives their record once every response body
 * seen so far has been read (a body read is another round trip, which can end after the test's checks).
 */
function watchStores(context: BrowserContext): () => Promise<Stores> {
  const seen: { id: string; stored: Promise<boolean> }[] = [];
  context.on("response", (r) => {
    const m = r.url().match(RANKINGS);
    if (!m || r.request().method() !== "PUT" || r.status() !== 200) return;
    seen.push({ id: m[1], stored: r.json().then((body: { stored: boolean }) => body.stored) });
  });
  return async () => {
    const stores: Stores = { flags: new Map(), order: [] };
    for (const { id, stored } of seen) {
      const flag = await stored;
      stores.flags.set(id, [...(stores.flags.get(id) ?? []), flag]);
      if (flag) stores.order.push(id);
    }
    return stores;
  };
}

/** Each set was stored by exactly one request, in the order given. */
async function storedOnce(record: () => Promise<Stores>, setIds: string[]): Promise<void> {
  const stores = await record();
  for (const id of setIds) expect(stores.flags.get(id)?.filter(Boolean), `set ${id} stored`).toHaveLength(1);
  expect(stores.order).toEqual(setIds);
}

async function answered(context: BrowserContext, s: { participantId: string; token: string }) {
  const r = await context.request.get(`${BASE()}/api/v1/participants/${s.participantId}`, {
    headers: { Authorization: `Bearer ${s.token}` },
  });
  expect(r.status()).toBe(200);
  return ((await r.json()) as { answered: Record<string, string[]> }).answered;
}

test("answers refused with 503 are kept and delivered exactly once", async ({ page, context }) => {
  const total = totalSets();
  const record = watchStores(context);
  await page.goto(participantUrl(`refused-${Date.now()}`));
  await consentAndBegin(page);
  const first = await waitForSet(page, 1, total);
  await page.waitForLoadState("networkidle");
  let refusals = 0;
  await page.route(RANKINGS, async (route) => {
    if (refusals >= 3) return route.fallback();
    refusals++;
    await route.fulfill({
      status: 503,
      contentType: "application/json",
      headers: { "Retry-After": "1" },
      body: JSON.stringify({
        error: { status: 503, code: "database_unavailable", message: "the database cannot store answers right now" },
      }),
    });
  });
  await answerByClicks(page, orderFor(3));
  await expect(page.getByTestId("pending")).toHaveText("1 answer waiting to be sent.");
  const s = await session(page);
  await expect.poll(() => refusals, { timeout: 30_000 }).toBe(3);
  await expect.poll(() => answered(context, s), { timeout: 60_000 }).toEqual({ [first.setId]: orderFor(3) });
  await expect(page.getByTestId("pending")).toHaveCount(0);
  await storedOnce(record, [first.setId]);
});

test("two sets answered offline arrive once each, in order, when the network returns", async ({ page, context }) => {
  const total = totalSets();
  const record = watchStores(context);
  await page.goto(participantUrl(`offline2-${Date.now()}`));
  await consentAndBegin(page);
  const first = await waitForSet(page, 1, total);
  await page.waitForLoadState("networkidle");
  await context.setOffline(true); // mid-set: the characters are playing, nothing answered yet
  await answerByClicks(page, orderFor(4));
  const second = await waitForSet(page, 2, total); // preloaded before the cut
  await answerByClicks(page, orderFor(5));
  await expect(page.getByTestId("pending")).toHaveText("2 answers waiting to be sent.");
  const s = await session(page);
  await page.waitForTimeout(1500); // some backoff rounds against the dead network
  expect(await answered(context, s)).toEqual({}); // (the test's own requests bypass the cut)
  await context.setOffline(false);
  await expect
    .poll(() => answered(context, s), { timeout: 60_000 })
    .toEqual({ [first.setId]: orderFor(4), [second.setId]: orderFor(5) });
  await expect(page.getByTestId("pending")).toHaveCount(0);
  await storedOnce(record, [first.setId, second.setId]);
});

test("an answer queued when the tab closes is delivered once when it is reopened", async ({ context }) => {
  const total = totalSets();
  const record = watchStores(context);
  const page = await context.newPage();
  await page.goto(participantUrl(`closed-${Date.now()}`));
  await consentAndBegin(page);
  const first = await waitForSet(page, 1, total);
  await page.waitForLoadState("networkidle");
  await context.setOffline(true);
  await answerByClicks(page, orderFor(1));
  await expect(page.getByTestId("pending")).toHaveText("1 answer waiting to be sent.");
  const s = await session(page);
  await page.close();
  await context.setOffline(false);
  expect(await answered(context, s)).toEqual({}); // nobody was left to send it

  const reopened = await context.newPage();
  await reopened.goto(participantUrl("reopened-tab"));
  await expect.poll(() => answered(context, s), { timeout: 60_000 }).toEqual({ [first.setId]: orderFor(1) });
  await waitForSet(reopened, 2, total); // resumed after the answered set, as the same participant
  expect((await session(reopened)).participantId).toBe(s.participantId);
  await reopened.reload(); // a reload after delivery sends nothing again
  await waitForSet(reopened, 2, total);
  await storedOnce(record, [first.setId]);
});
