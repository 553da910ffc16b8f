// One character: a clone of a stimulus's skinned scene with its own mixer, posed from the
// shared clock's time (never from its own clock).
import * as THREE from "three";
import type { GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";
import * as SkeletonUtils from "three/examples/jsm/utils/SkeletonUtils.js";

/** "truth" and "variant" are the preview's overlay: ground truth in green under a translucent red. */
export type Look = "default" | "truth" | "variant";

export class Character {
  readonly root: THREE.Object3D;
  readonly mixer: THREE.AnimationMixer;
  readonly action: THREE.AnimationAction;
  readonly duration: number;
  private readonly rootBone: THREE.Object3D;
  private readonly ownMaterials: THREE.Material[] = [];

  constructor(gltf: GLTF, look: Look, source: string) {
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
    });
    if (!bone) throw new Error(`${source}: the file holds no skeleton`);
    this.rootBone = bone;
    this.mixer = new THREE.AnimationMixer(this.root);
    this.action = this.mixer.clipAction(clip);
    this.action.play();
  }

  /**
   * The file's matte vertex-coloured material as Lambert shading: no image-based lighting and no
   * specular term, so a software renderer spends far less per character pixel (measured in
   * bench/viewer_fps.mjs).
   */
  private plainMaterial(from: THREE.Material | THREE.Material[]): THREE.Material {
    const src = (Array.isArray(from) ? from[0] : from) as THREE.MeshStandardMaterial;
    const m = new THREE.MeshLambertMaterial({ color: src.color ?? 0xffffff, vertexColors: src.vertexColors });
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
