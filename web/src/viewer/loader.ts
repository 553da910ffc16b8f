// Fetching and parsing a set's .glb files. Downloads are cached by URL so the next set's
// background preload is reused when the set starts.
import { GLTFLoader, type GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";

const MAX_CACHED = 24;
const cache = new Map<string, Promise<GLTF>>();
const progress = new Map<string, { loaded: number; total: number }>();

async function download(url: string): Promise<ArrayBuffer> {
  const res = await fetch(url, { credentials: "same-origin" });
  if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
  const total = Number(res.headers.get("Content-Length")) || 0;
  progress.set(url, { loaded: 0, total });
  if (!res.body) {
    const buf = await res.arrayBuffer();
    progress.set(url, { loaded: buf.byteLength, total: buf.byteLength });
    return buf;
  }
  const reader = res.body.getReader();
  const chunks: Uint8Array[] = [];
  let loaded = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    chunks.push(value);
    loaded += value.byteLength;
    progress.set(url, { loaded, total: Math.max(total, loaded) });
  }
  const out = new Uint8Array(loaded);
  let at = 0;
  for (const c of chunks) {
    out.set(c, at);
    at += c.byteLength;
  }
  progress.set(url, { loaded, total: loaded });
  return out.buffer;
}

export function loadGltf(url: string): Promise<GLTF> {
  const hit = cache.get(url);
  if (hit) return hit;
  const p = download(url).then((buf) => new GLTFLoader().parseAsync(buf, ""));
  // A failed download must be retried on the next request rather than cached.
  p.catch(() => cache.delete(url));
  cache.set(url, p);
  while (cache.size > MAX_CACHED) cache.delete(cache.keys().next().value as string);
  return p;
}

/** Fraction of the bytes of `urls` downloaded so far, 0..1. */
export function loadedFraction(urls: readonly string[]): number {
  let loaded = 0;
  let total = 0;
  let unknown = 0;
  for (const u of urls) {
    const p = progress.get(u);
    if (!p || p.total === 0) unknown += 1;
    else {
      loaded += p.loaded;
      total += p.total;
    }
  }
  const known = urls.length - unknown;
  if (known === 0) return 0;
  return (loaded / total) * (known / urls.length);
}

/** Load every file of a set; `onProgress` receives the fraction done while it downloads. */
export async function loadSet(urls: readonly string[], onProgress: (f: number) => void): Promise<GLTF[]> {
  const timer = setInterval(() => onProgress(loadedFraction(urls)), 100);
  try {
    const out = await Promise.all(urls.map(loadGltf));
    onProgress(1);
    return out;
  } finally {
    clearInterval(timer);
  }
}

/** Start downloading a set in the background; a failure here is retried when the set starts. */
export function preloadSet(urls: readonly string[]): void {
  for (const u of urls) loadGltf(u).catch(() => undefined);
}
