// The reference a VRM user would compare Kehastus with: three-vrm (pixiv's implementation of
// the VRM spec) poses a VRM file from Kehastus's humanoid stream, and this prints where every
// humanoid bone's own node ends up.
//
//   node three_vrm_pose.mjs MODEL.vrm < poses.json > rotations.json
//
// poses.json: a list of frames, each {"bone name": [x, y, z, w]}: the bone's world rotation from
// the T-pose in the stream's axes (x the performer's left, y up, z toward the audience), as
// Kehastus broadcasts it. rotations.json: the same frames, each {"bone name": [x, y, z, w]}: the
// world rotation of the bone's node in the file's own space after three-vrm posed it.
import { readFileSync } from 'node:fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';


const [modelPath] = process.argv.slice(2);
const bytes = readFileSync(modelPath);
const poses = JSON.parse(readFileSync(0, 'utf8'));

const loader = new GLTFLoader();
// three's loaders decode textures with the DOM, which Node has not; the skeleton needs none.
loader.register(() => ({ name: 'kehastus_no_textures', loadTexture: async () => new THREE.Texture() }));
loader.register((parser) => new VRMLoaderPlugin(parser));
const arrayBuffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await loader.parseAsync(arrayBuffer, '');
const vrm = gltf.userData.vrm;
if (!vrm) throw new Error(`${modelPath} is not a VRM`);
const scene = vrm.scene;
scene.updateMatrixWorld(true);

// VRM 1.0 models face +z with their left at +x, as the stream's axes; VRM 0.x ones face -z:
// the stream's rotations turned half a turn about y (what three-vrm-animation does for them).
const isVrm0 = vrm.meta?.metaVersion === '0';
const toModel = ([x, y, z, w]) =>
  isVrm0 ? new THREE.Quaternion(-x, y, -z, w) : new THREE.Quaternion(x, y, z, w);

// Parents before children, so each parent's world rotation is final when a child is set.
const depth = (node) => {
  let d = 0;
  for (let n = node; n.parent; n = n.parent) d += 1;
  return d;
};

const out = [];
for (const frame of poses) {
  for (const name of Object.keys(vrm.humanoid.humanBones)) {
    const node = vrm.humanoid.getNormalizedBoneNode(name);
    if (node) node.quaternion.identity();
  }
  const bones = Object.keys(frame)
    .map((name) => [name, vrm.humanoid.getNormalizedBoneNode(name)])
    .filter(([, node]) => node)
    .sort(([, a], [, b]) => depth(a) - depth(b));
  for (const [name, node] of bones) {
    node.parent.updateWorldMatrix(true, false);
    const parentWorld = node.parent.getWorldQuaternion(new THREE.Quaternion());
    node.quaternion.copy(parentWorld.invert().multiply(toModel(frame[name])));
    node.updateWorldMatrix(false, false);
  }
  vrm.humanoid.update();
  scene.updateMatrixWorld(true);
  const posed = {};
  for (const name of Object.keys(frame)) {
    const raw = vrm.humanoid.getRawBoneNode(name);
    if (!raw) continue;
    const q = raw.getWorldQuaternion(new THREE.Quaternion());
    posed[name] = [q.x, q.y, q.z, q.w];
  }
  out.push(posed);
}
process.stdout.write(JSON.stringify(out));
