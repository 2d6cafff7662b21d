// How three.js plays a glTF animation: GLTFLoader reads the file, an AnimationMixer plays the
// named clip, and at each time given this prints the world position of every node (by its index
// in the file), as a user's three.js page would show it.
//
//   node gltf_animation.mjs FILE.glb "ANIMATION" < times.json > positions.json
//
// times.json: a list of seconds. positions.json: per time, {"node index": [x, y, z]}.
import { readFileSync } from 'node:fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

const [path, name] = process.argv.slice(2);
const times = JSON.parse(readFileSync(0, 'utf8'));
const bytes = readFileSync(path);
const loader = new GLTFLoader();
// three's loaders decode textures with the DOM, which Node has not; the skeleton needs none.
loader.register(() => ({ name: 'kehastus_no_textures', loadTexture: async () => new THREE.Texture() }));
const gltf = await loader.parseAsync(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength), '');
const clip = gltf.animations.find((a) => a.name === name);
if (!clip) throw new Error(`no animation ${name} in ${path}: ${gltf.animations.map((a) => a.name)}`);
const mixer = new THREE.AnimationMixer(gltf.scene);
// Once, held at its end: looping would show the first frame again at the clip's last time.
const action = mixer.clipAction(clip);
action.setLoop(THREE.LoopOnce, 1);
action.clampWhenFinished = true;
action.play();
const nodes = [];
gltf.scene.traverse((object) => {
  const index = gltf.parser.associations.get(object)?.nodes;
  if (index !== undefined) nodes.push([index, object]);
});
const out = [];
for (const t of times) {
  mixer.setTime(t);
  gltf.scene.updateMatrixWorld(true);
  const frame = {};
  for (const [index, object] of nodes) {
    const p = object.getWorldPosition(new THREE.Vector3());
    frame[index] = [p.x, p.y, p.z];
  }
  out.push(frame);
}
process.stdout.write(JSON.stringify(out));
