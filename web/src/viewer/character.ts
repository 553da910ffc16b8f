// One character: a clone of a stimulus's skinned scene with its own mixer, posed from the
// shared clock's time (never from its own clock).
import * as THREE from "three";
import type { GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";
import * as SkeletonUtils from "three/examples/jsm/utils/SkeletonUtils.js";
import { chainCompile, gouraudMaterial, type VertexLights } from "./gouraud";

/**
 * Each vertex of a stimulus follows exactly one joint (weights 1, 0, 0, 0: processing/stimuli/gltf.py),
 * so the vertex shader needs one bone matrix, not four: three fetches fewer per vertex and frame, a
 * measurable share of a software renderer's skinning time (bench/viewer_fps.mjs, "skinning").
 */
const RIGID_SKINNING: [string, string][] = [
  ["#include <skinbase_vertex>", "#ifdef USE_SKINNING\n\tmat4 boneMatX = getBoneMatrix( skinIndex.x );\n#endif"],
  [
    "#include <skinnormal_vertex>",
    "#ifdef USE_SKINNING\n\tmat4 skinMatrix = bindMatrixInverse * boneMatX * bindMatrix;\n" +
      "\tobjectNormal = vec4( skinMatrix * vec4( objectNormal, 0.0 ) ).xyz;\n#endif",
  ],
  [
    "#include <skinning_vertex>",
    "#ifdef USE_SKINNING\n\ttransformed = ( bindMatrixInverse * ( boneMatX * ( bindMatrix * vec4( transformed, 1.0 ) ) ) ).xyz;\n#endif",
  ],
];

/** True when every vertex of `mesh` is weighted to its first joint only. */
function rigidlySkinned(mesh: THREE.Mesh): boolean {
  const w = mesh.geometry.getAttribute("skinWeight");
  if (!w) return false;
  for (let i = 0; i < w.count; i++) {
    if (w.getX(i) < 0.9999 || w.getY(i) > 0 || w.getZ(i) > 0 || w.getW(i) > 0) return false;
  }
  return true;
}

function applyRigidSkinning(material: THREE.Material): void {
  chainCompile(material, "rigid-skinning", (shader) => {
    for (const [from, to] of RIGID_SKINNING) shader.vertexShader = shader.vertexShader.replace(from, to);
  });
}

/** "truth" and "variant" are the preview's overlay: ground truth in green under a translucent red. */
export type Look = "default" | "truth" | "variant";

export class Character {
  readonly root: THREE.Object3D;
  readonly mixer: THREE.AnimationMixer;
  readonly action: THREE.AnimationAction;
  readonly duration: number;
  private readonly rootBone: THREE.Object3D;
  private readonly ownMaterials: THREE.Material[] = [];
  private readonly profileMaterials: { blended?: THREE.Material; unlit?: THREE.Material; perpixel?: THREE.Material } = {};
  /** The file's material's colour parameters (the profile's materials are made from them). */
  private readonly surface: { color: THREE.Color; vertexColors: boolean } = { color: new THREE.Color(0xffffff), vertexColors: false };

  constructor(
    gltf: GLTF,
    look: Look,
    source: string,
    private readonly lights: VertexLights,
  ) {
    const clip = gltf.animations[0];
    if (!clip) throw new Error(`${source}: the file holds no animation clip`);
    this.root = SkeletonUtils.clone(gltf.scene);
    this.duration = clip.duration;
    let bone: THREE.Object3D | null = null;
    this.root.traverse((o) => {
      if ((o as THREE.Bone).isBone && !bone) bone = o;
      const mesh = o as THREE.Mesh;
      if (!mesh.isMesh) return;
      mesh.castShadow = look !== "variant";
      mesh.receiveShadow = false;
      // Skinned meshes move far from their bind-pose bounds; culling them would make them vanish.
      mesh.frustumCulled = false;
      mesh.material = look === "default" ? this.plainMaterial(mesh.material) : this.overlayMaterial(look);
      if ((mesh as THREE.SkinnedMesh).isSkinnedMesh && rigidlySkinned(mesh)) {
        for (const m of Array.isArray(mesh.material) ? mesh.material : [mesh.material]) applyRigidSkinning(m);
        // The shadow pass too: its depth material skins every vertex again.
        const depth = new THREE.MeshDepthMaterial();
        applyRigidSkinning(depth);
        mesh.customDepthMaterial = depth;
        this.ownMaterials.push(depth);
      }
    });
    if (!bone) throw new Error(`${source}: the file holds no skeleton`);
    this.rootBone = bone;
    this.mixer = new THREE.AnimationMixer(this.root);
    this.action = this.mixer.clipAction(clip);
    this.action.play();
  }

  /**
   * The file's matte vertex-coloured material as Lambert shading lit per vertex (gouraud.ts): no
   * image-based lighting, no specular term and no per-pixel lighting, so a software renderer spends
   * far less per character pixel (measured in bench/viewer_fps.mjs).
   */
  private plainMaterial(from: THREE.Material | THREE.Material[]): THREE.Material {
    const src = (Array.isArray(from) ? from[0] : from) as THREE.MeshStandardMaterial;
    this.surface.color = src.color?.clone() ?? new THREE.Color(0xffffff);
    this.surface.vertexColors = src.vertexColors;
    const m = gouraudMaterial(this.lights, { ...this.surface });
    this.ownMaterials.push(m);
    return m;
  }

  private overlayMaterial(look: "truth" | "variant"): THREE.Material {
    const m =
      look === "truth"
        ? new THREE.MeshLambertMaterial({ color: "#2e9d46" })
        : new THREE.MeshLambertMaterial({
            color: "#d93a2b",
            transparent: true,
            opacity: 0.55,
            depthWrite: false,
          });
    if (look === "variant") this.root.renderOrder = 1;
    this.ownMaterials.push(m);
    return m;
  }

  /**
   * The benchmark's profile only: draw as made ("normal"), unlit, without skinning (the rest pose
   * carried rigidly by the root bone, so it covers about as many pixels), with three's stock
   * four-influence skinning ("blended"), or lit per pixel by three's Lambert material ("perpixel").
   */
  setProfile(mode: "normal" | "unlit" | "unskinned" | "blended" | "perpixel"): void {
    this.root.traverse((o) => {
      const mesh = o as THREE.SkinnedMesh;
      if (!mesh.isSkinnedMesh && !mesh.userData.profileSkinned) return;
      const saved = mesh.userData as {
        profileMaterial?: THREE.Material | THREE.Material[];
        profileDepth?: THREE.Material;
        profileSkinned?: boolean;
      };
      if (!saved.profileSkinned) [saved.profileMaterial, saved.profileDepth] = [mesh.material, mesh.customDepthMaterial];
      saved.profileSkinned = true;
      mesh.customDepthMaterial = mode === "blended" ? undefined : saved.profileDepth;
      const made = saved.profileMaterial ?? mesh.material;
      const profiles = {
        // three's own four-influence skinning (what rigid skinning saves)
        blended: () => this.profileMaterial("blended", false, () => gouraudMaterial(this.lights, { ...this.surface })),
        unlit: () => this.profileMaterial("unlit", true, () => new THREE.MeshBasicMaterial({ ...this.surface })),
        // three's Lambert material, lit per pixel (what lighting per vertex saves)
        perpixel: () => this.profileMaterial("perpixel", true, () => new THREE.MeshLambertMaterial({ ...this.surface })),
      };
      mesh.material = mode === "normal" || mode === "unskinned" ? made : profiles[mode]();
      Object.assign(mesh, { isSkinnedMesh: mode !== "unskinned" });
      mesh.matrixAutoUpdate = mode !== "unskinned";
      if (mode === "unskinned") {
        // Stored positions are grid units that the inverse bind matrices scale to metres: apply one.
        this.root.updateMatrixWorld(true);
        const parent = mesh.parent?.matrixWorld ?? new THREE.Matrix4();
        mesh.matrix.copy(parent).invert().multiply(this.rootBone.matrixWorld).multiply(mesh.skeleton.boneInverses[0]);
        mesh.matrixWorldNeedsUpdate = true;
      } else {
        mesh.updateMatrix();
      }
    });
  }

  /** A profile's material, made once: `make` builds it, `rigid` adds the one-bone skinning. */
  private profileMaterial(name: keyof Character["profileMaterials"], rigid: boolean, make: () => THREE.Material): THREE.Material {
    let m = this.profileMaterials[name];
    if (!m) {
      m = make();
      if (rigid) applyRigidSkinning(m);
      this.ownMaterials.push(m);
      this.profileMaterials[name] = m;
    }
    return m;
  }

  /** Pose the character at clip time `t` seconds. */
  setTime(t: number): void {
    this.action.time = Math.min(t, this.duration);
    this.mixer.update(0);
  }

  /** World position of the root bone (pelvis), for labels and camera framing. */
  rootPosition(target: THREE.Vector3): THREE.Vector3 {
    return this.rootBone.getWorldPosition(target);
  }

  dispose(): void {
    this.mixer.stopAllAction();
    this.mixer.uncacheRoot(this.root);
    for (const m of this.ownMaterials) m.dispose();
  }
}

/** A text label drawn on the floor-facing sprite under a character. */
export function makeLabel(text: string): THREE.Sprite {
  const h = 128;
  const w = Math.max(h, 40 + text.length * 56);
  const canvas = document.createElement("canvas");
  canvas.width = w;
  canvas.height = h;
  const g = canvas.getContext("2d");
  if (!g) throw new Error("2D canvas is not available");
  g.fillStyle = "#1d2430";
  g.beginPath();
  g.roundRect(4, 4, w - 8, h - 8, 28);
  g.fill();
  g.fillStyle = "#ffffff";
  g.font = "bold 84px system-ui, sans-serif";
  g.textAlign = "center";
  g.textBaseline = "middle";
  g.fillText(text, w / 2, h / 2 + 4);
  const tex = new THREE.CanvasTexture(canvas);
  tex.colorSpace = THREE.SRGBColorSpace;
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false }));
  const height = 0.28;
  sprite.scale.set((height * w) / h, height, 1);
  sprite.userData = { width: (height * w) / h, height };
  sprite.renderOrder = 2;
  sprite.name = `label-${text}`;
  return sprite;
}
