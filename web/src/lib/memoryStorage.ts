// An in-memory stand-in for localStorage (the unit tests run under Node, which has none).
import type { KeyValueStorage } from "./queue";

export class MemoryStorage implements KeyValueStorage {
  readonly data = new Map<string, string>();
  getItem(key: string): string | null {
    return this.data.get(key) ?? null;
  }
  setItem(key: string, value: string): void {
    this.data.set(key, value);
  }
}
