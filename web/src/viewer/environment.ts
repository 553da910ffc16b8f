// The world the characters stand in: a gridded floor that shows contact and foot sliding, soft
// shadows and even, neutral light (the thesis's participants found a white void tiring).
import * as THREE from "three";

const GROUND_SIZE_M = 400;

function gridTexture(): THREE.CanvasTexture {
  const size = 256;
  const canvas = document.createElement("canvas");
  canvas.width = canvas.height = size;
  const g = canvas.getContext("2d");
  if (!g) throw new Error("2D canvas is not available");
  g.fillStyle = "#c9ccd1";
  g.fillRect(0, 0, size, size);
  // Fine lines every 25 cm, a stronger line every metre: enough to judge sliding and speed.
  g.strokeStyle = "#b3b7bd";
  g.lineWidth = 2;
  for (let i = 1; i < 4; i++) {
    const p = (i * size) / 4;
    g.beginPath();
    g.moveTo(p, 0);
    g.lineTo(p, size);
    g.moveTo(0, p);
    g.lineTo(size, p);
    g.stroke();
  }
  g.strokeStyle = "#8f949b";
  g.lineWidth = 4;
  g.strokeRect(0, 0, size, size);
  const tex = new THREE.CanvasTexture(canvas);
  tex.wrapS = tex.wrapT = THREE.RepeatWrapping;
  tex.repeat.set(GROUND_SIZE_M, GROUND_SIZE_M);
  tex.anisotropy = 4;
  tex.colorSpace = THREE.SRGBColorSpace;
  return tex;
}

export interface Environment {
  hemi: THREE.HemisphereLight;
  sun: THREE.DirectionalLight;
  ground: THREE.Mesh;
  dispose(): void;
}

export function buildEnvironment(scene: THREE.Scene): Environment {
  const background = new THREE.Color("#e4e7eb");
  scene.background = background;
  scene.fog = new THREE.Fog(background, 18, 45);

  // No environment map: prefiltering one (PMREMGenerator.fromScene) took 4-5 s of the cold start
  // under software GL before any download began, and matte Lambert characters do not need it.
  // A sky/ground hemisphere gives the same even, neutral fill.
  const hemi = new THREE.HemisphereLight("#ffffff", "#8a8f96", 2.0);
  scene.add(hemi);

  const sun = new THREE.DirectionalLight("#ffffff", 2.2);
  sun.position.set(3, 8, 5);
  sun.castShadow = true;
  // 512 texels over the few metres the characters use (fitShadow) is about 2 cm: enough for contact
  // shadows, and a quarter of the shadow pass's fill, which two rows pay twice a frame.
  sun.shadow.mapSize.set(512, 512);
  sun.shadow.radius = 4;
  sun.shadow.bias = -0.0005;
  sun.shadow.normalBias = 0.02;
  scene.add(sun, sun.target);

  const groundTex = gridTexture();
  // A matte floor needs no image-based lighting; Lambert shading is cheaper on every pixel it fills.
  const groundMat = new THREE.MeshLambertMaterial({ map: groundTex });
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(GROUND_SIZE_M, GROUND_SIZE_M), groundMat);
  ground.rotation.x = -Math.PI / 2;
  ground.receiveShadow = true;
  ground.name = "ground";
  scene.add(ground);

  return {
    hemi,
    sun,
    ground,
    dispose() {
      groundTex.dispose();
      groundMat.dispose();
      ground.geometry.dispose();
    },
  };
}

/** Fit the sun's shadow camera to a box so the shadow map's texels are spent where people stand. */
export function fitShadow(sun: THREE.DirectionalLight, box: THREE.Box3): void {
  const center = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3());
  const half = Math.max(size.x, size.z) / 2 + 1;
  sun.target.position.set(center.x, 0, center.z);
  sun.position.set(center.x + 3, 8, center.z + 5);
  const cam = sun.shadow.camera;
  cam.left = -half;
  cam.right = half;
  cam.top = half;
  cam.bottom = -half;
  cam.near = 0.5;
  cam.far = 30;
  cam.updateProjectionMatrix();
}
