// Keeps tabs of the same survey consistent: a tab that records an answer tells the others, which
// then move forward to the same place instead of offering the set again.

export type TabMessage =
  | { type: "progress"; participantId: string }
  | { type: "completed"; participantId: string }
  /** A tab opened ("hello") and the tabs that were already open answering it ("here"). */
  | { type: "hello" }
  | { type: "here" };

export class TabSync {
  private readonly channel: BroadcastChannel | null;

  constructor(surveyId: string, onMessage: (m: TabMessage) => void) {
    this.channel = typeof BroadcastChannel === "undefined" ? null : new BroadcastChannel(`jitterlab:${surveyId}`);
    if (this.channel) this.channel.onmessage = (e: MessageEvent<TabMessage>) => onMessage(e.data);
  }

  post(m: TabMessage): void {
    this.channel?.postMessage(m);
  }

  close(): void {
    this.channel?.close();
  }
}
