// Whether WebGL runs on a GPU: the stage turns multisampling off on a software renderer, where it
// costs a quarter of the frames.

let software: boolean | null = null;

/** True when WebGL runs on the CPU (SwiftShader, llvmpipe): judged once from a throwaway context. */
export function softwareRenderer(): boolean {
  if (software !== null) return software;
  const gl = document.createElement("canvas").getContext("webgl");
  const ext = gl?.getExtension("WEBGL_debug_renderer_info");
  const name = gl && ext ? String(gl.getParameter(ext.UNMASKED_RENDERER_WEBGL)) : "";
  gl?.getExtension("WEBGL_lose_context")?.loseContext();
  software = /swiftshader|llvmpipe|software/i.test(name);
  return software;
}
