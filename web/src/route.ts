// The two routes the server sends to this app (docs/contracts.md section 5).
export type Route =
  | { kind: "participant"; surveyId: string }
  | { kind: "preview"; surveyId: string }
  | { kind: "unknown" };

export function route(pathname: string): Route {
  const p = pathname.match(/^\/s\/([^/]+)\/?$/);
  if (p) return { kind: "participant", surveyId: decodeURIComponent(p[1]) };
  const a = pathname.match(/^\/admin\/surveys\/([^/]+)\/preview\/?$/);
  if (a) return { kind: "preview", surveyId: decodeURIComponent(a[1]) };
  return { kind: "unknown" };
}
