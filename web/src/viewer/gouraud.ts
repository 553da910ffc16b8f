// Lambert shading evaluated once per vertex (Gouraud) instead of once per pixel. Under software GL
// the characters' per-pixel lighting was the largest share of what they cost a frame
// (bench/viewer_fps.mjs, "lighting per pixel"); a few thousand vertices per character cost far less
// than the tens of thousands of pixels they cover. The terms are three's own Lambert model for the
// scene's lights (a hemisphere and one directional sun, irradiance times the diffuse colour over
// pi), so only the interpolation differs: tests/e2e/shading.spec.ts bounds the pixel difference.
// Characters receive no shadows, so nothing per pixel is lost.
import * as THREE from "three";

/** The scene's lights as a vertex shader needs them: world-space directions, colours times intensity. */
export interface VertexLights {
  skyColor: THREE.Color;
  groundColor: THREE.Color;
  /** Unit vector toward the sky. */
  hemisphereUp: THREE.Vector3;
  sunColor: THREE.Color;
  /** Unit vector from the scene toward the sun. */
  sunDirection: THREE.Vector3;
}

/** The lights of `hemi` and `sun` as they are now (both are fixed for a stage's lifetime). */
export function vertexLights(hemi: THREE.HemisphereLight, sun: THREE.DirectionalLight): VertexLights {
  return {
    skyColor: hemi.color.clone().multiplyScalar(hemi.intensity),
    groundColor: hemi.groundColor.clone().multiplyScalar(hemi.intensity),
    hemisphereUp: hemi.position.clone().normalize(),
    sunColor: sun.color.clone().multiplyScalar(sun.intensity),
    sunDirection: sun.position.clone().sub(sun.target.position).normalize(),
  };
}

const VERTEX_PARS = `
uniform vec3 gouraudSky;
uniform vec3 gouraudGround;
uniform vec3 gouraudUp;
uniform vec3 gouraudSun;
uniform vec3 gouraudSunDirection;
varying vec3 vGouraud;
`;

// After three's normal chunks (skinned meshes compute objectNormal there); without skinning the
// basic material computes no normal, so it is read here.
const VERTEX_LIGHT = `
#if !defined( USE_ENVMAP ) && !defined( USE_SKINNING )
	vec3 objectNormal = vec3( normal );
#endif
	vec3 gouraudNormal = inverseTransformDirection( normalize( normalMatrix * objectNormal ), viewMatrix );
	vec3 gouraudIrradiance = mix( gouraudGround, gouraudSky, 0.5 * dot( gouraudNormal, gouraudUp ) + 0.5 )
		+ saturate( dot( gouraudNormal, gouraudSunDirection ) ) * gouraudSun;
	vGouraud = RECIPROCAL_PI * gouraudIrradiance;
`;

/**
 * A matte material lit per vertex: MeshBasicMaterial (so no per-pixel lighting) whose colour is
 * multiplied by the Lambert irradiance of `lights` at each vertex. Fog, tone mapping and colour
 * space are the basic material's, the same chunks the Lambert material uses.
 */
export function gouraudMaterial(lights: VertexLights, params: THREE.MeshBasicMaterialParameters): THREE.MeshBasicMaterial {
  const m = new THREE.MeshBasicMaterial(params);
  const uniforms = {
    gouraudSky: { value: lights.skyColor },
    gouraudGround: { value: lights.groundColor },
    gouraudUp: { value: lights.hemisphereUp },
    gouraudSun: { value: lights.sunColor },
    gouraudSunDirection: { value: lights.sunDirection },
  };
  m.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    shader.vertexShader = shader.vertexShader
      .replace("#include <common>", `#include <common>\n${VERTEX_PARS}`)
      .replace("#include <begin_vertex>", `${VERTEX_LIGHT}\n#include <begin_vertex>`);
    shader.fragmentShader = shader.fragmentShader
      .replace("#include <common>", "#include <common>\nvarying vec3 vGouraud;")
      .replace("#include <aomap_fragment>", "reflectedLight.indirectDiffuse *= vGouraud;\n#include <aomap_fragment>");
  };
  m.customProgramCacheKey = () => "gouraud";
  return m;
}

/** Wrap `material`'s onBeforeCompile so `edit` runs after it (rigid skinning on top of the lighting). */
export function chainCompile(material: THREE.Material, key: string, edit: (shader: THREE.WebGLProgramParametersWithUniforms) => void): void {
  const before = material.onBeforeCompile.bind(material);
  const priorKey = material.customProgramCacheKey();
  material.onBeforeCompile = (shader, renderer) => {
    before(shader, renderer);
    edit(shader);
  };
  material.customProgramCacheKey = () => `${priorKey}+${key}`;
}
