// Load a stimulus .glb with three.js's own GLTFLoader and AnimationMixer (what the web app uses) and print, as
// one JSON object, what three makes of it at the given keyframes: the clip's duration, each joint's local
// quaternion and the root's position, and the skinned positions of a few vertices.
// Usage: node three_readback.mjs FILE.glb FRAME [FRAME ...]
import { readFile } from "node:fs/promises";
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";

const [file, ...frames] = process.argv.slice(2);
const data = await readFile(file);
const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, "", resolve, reject));

let mesh = null;
gltf.scene.traverse((o) => { if (o.isSkinnedMesh) mesh = o; });
const bones = mesh.skeleton.bones;
const clip = gltf.animations[0];
const times = clip.tracks[0].times;
const mixer = new THREE.AnimationMixer(gltf.scene);
mixer.clipAction(clip).play();

const vertexCount = mesh.geometry.attributes.position.count;
const probe = [0, Math.floor(vertexCount / 3), Math.floor((2 * vertexCount) / 3), vertexCount - 1];
const out = { duration: clip.duration, n_tracks: clip.tracks.length, bones: bones.map((b) => b.name),
              draw_meshes: 0, vertex_colors: Boolean(mesh.material.vertexColors), probe, frames: [] };
gltf.scene.traverse((o) => { if (o.isMesh) out.draw_meshes += 1; });
for (const f of frames.map(Number)) {
  mixer.setTime(times[f]);
  gltf.scene.updateMatrixWorld(true);
  mesh.skeleton.update();
  const v = new THREE.Vector3();
  out.frames.push({
    frame: f,
    quaternions: bones.map((b) => b.quaternion.toArray()),
    root: bones[0].position.toArray(),
    vertices: probe.map((i) => mesh.getVertexPosition(i, v).toArray()),  // skinned: three applies the bones
  });
}
console.log(JSON.stringify(out));
