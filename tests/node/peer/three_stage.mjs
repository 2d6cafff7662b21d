// The stage a user would otherwise build: three.js and pixiv's three-vrm drawing one VRM per
// slot from Kehastus's stream, the way three-vrm's own examples pose a VRM. The bench
// (tests/benches/stage_frame_time.rs) opens it beside the Kehastus stage on the same bridge
// and compares frame times.
//
//   three_stage.html?bridge=127.0.0.1:8420&model=/avatars/x.vrm
//
// It reads the JSON stream as a preview, sets each slot's normalized humanoid bones from the
// frame's world rotations (identity: the T-pose facing +z; a VRM 0.x model faces -z, so the
// stream is turned half a turn for it, as three-vrm-animation does), stands the model at the
// performer's hips and renders every animation frame. Its own work per frame (posing, three-vrm's
// update, three's render) is measured like the Kehastus stage's and put in window.threeStage.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';

const params = new URLSearchParams(location.search);
const bridge = params.get('bridge');
const modelUrl = params.get('model');
const SLOTS = 6;
// The stream's bone order (docs/PROTOCOL.md) and each bone's parent among them.
const BONES = ['hips', 'spine', 'chest', 'neck', 'head', 'leftShoulder', 'leftUpperArm',
  'leftLowerArm', 'leftHand', 'rightShoulder', 'rightUpperArm', 'rightLowerArm', 'rightHand',
  'leftUpperLeg', 'leftLowerLeg', 'leftFoot', 'rightUpperLeg', 'rightLowerLeg', 'rightFoot'];
const PARENT = [-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 0, 16, 17];

const state = { framesDrawn: 0, frameMsP50: 0, frameMsP95: 0, drawnPerS: 0, avatars: 0, occupiedSlots: 0, status: 'loading', error: '' };
window.threeStage = state;

const renderer = new THREE.WebGLRenderer({ antialias: false });
renderer.setPixelRatio(1);
renderer.setSize(innerWidth, innerHeight, false);
document.body.append(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x0d101d);
// The Kehastus stage's default framing (FramingPreset::Front).
const camera = new THREE.PerspectiveCamera(48, innerWidth / innerHeight, 0.05, 100);
camera.position.set(0, 1.7, 3.2);
camera.lookAt(0, 0.95, -2.6);
scene.add(new THREE.HemisphereLight(0xffffff, 0x303040, 1.2));
const key = new THREE.DirectionalLight(0xffffff, 1.6);
key.position.set(1.5, 3, 2);
scene.add(key);

const loader = new GLTFLoader();
loader.register((parser) => new VRMLoaderPlugin(parser));
const avatars = [];
try {
  for (let i = 0; i < SLOTS; i += 1) {
    const gltf = await loader.loadAsync(modelUrl);
    const vrm = gltf.userData.vrm;
    if (!vrm) throw new Error(`${modelUrl} is not a VRM`);
    const isVrm0 = vrm.meta?.metaVersion === '0';
    // A VRM 0.x model faces -z: turned to face the audience; its pose turned with it.
    if (isVrm0) vrm.scene.rotation.y = Math.PI;
    vrm.scene.updateMatrixWorld(true);
    const hips = vrm.humanoid.getNormalizedBoneNode('hips');
    const restHips = hips.getWorldPosition(new THREE.Vector3());
    const nodes = BONES.map((name) => vrm.humanoid.getNormalizedBoneNode(name));
    vrm.scene.visible = false;
    scene.add(vrm.scene);
    avatars.push({ vrm, isVrm0, restHipsY: restHips.y, nodes });
  }
} catch (err) {
  state.status = 'error';
  state.error = String(err);
  throw err;
}

let latest = null;
const socket = new WebSocket(`ws://${bridge}/ws?format=json`);
socket.onopen = () => {
  socket.send(JSON.stringify({ magic: 'KHST', version: 23, msg: { Hello: {
    protocol_version: 23, role: 'Preview', name: 'three.js peer', token: null } } }));
  state.status = 'connected';
};
socket.onmessage = (event) => {
  const message = JSON.parse(event.data);
  if (message.msg && message.msg.Frame) latest = message.msg.Frame;
};
socket.onclose = () => { state.status = 'lost'; };

const world = BONES.map(() => new THREE.Quaternion());
const inverseParent = new THREE.Quaternion();
function pose(avatar, slot) {
  const { vrm, isVrm0, restHipsY, nodes } = avatar;
  const rotations = slot.pose.bone_rotations;
  for (let b = 0; b < BONES.length; b += 1) {
    const [x, y, z, w] = rotations[b];
    // Normalized bones rest at identity in the model's space: a bone's local rotation is its
    // parent's world rotation undone, then its own.
    if (isVrm0) world[b].set(-x, y, -z, w); else world[b].set(x, y, z, w);
    const node = nodes[b];
    if (!node) continue;
    if (PARENT[b] < 0) {
      node.quaternion.copy(world[b]);
    } else {
      inverseParent.copy(world[PARENT[b]]).invert();
      node.quaternion.multiplyQuaternions(inverseParent, world[b]);
    }
  }
  const [hx, hy, hz] = slot.pose.hips_position_m;
  vrm.scene.position.set(hx, hy - restHipsY, hz);
  vrm.scene.visible = true;
}

const times = [];
let drawn = 0;
let windowStart = performance.now();
let last = performance.now();
function frame(now) {
  requestAnimationFrame(frame);
  const started = performance.now();
  const dt = Math.min((now - last) / 1000, 0.1);
  last = now;
  let shown = 0;
  let occupied = 0;
  for (let i = 0; i < SLOTS; i += 1) {
    const slot = latest && latest.slots[i];
    const avatar = avatars[i];
    if (slot && slot.pose) {
      occupied += 1;
      pose(avatar, slot);
      shown += 1;
    } else {
      avatar.vrm.scene.visible = false;
    }
    avatar.vrm.update(dt);
  }
  renderer.render(scene, camera);
  times.push(performance.now() - started);
  if (times.length > 120) times.shift();
  drawn += 1;
  state.framesDrawn += 1;
  if (now - windowStart >= 1000) {
    const sorted = [...times].sort((a, b) => a - b);
    state.frameMsP50 = sorted[Math.floor(sorted.length / 2)];
    state.frameMsP95 = sorted[Math.floor(sorted.length * 0.95)];
    state.drawnPerS = (drawn * 1000) / (now - windowStart);
    state.avatars = shown;
    state.occupiedSlots = occupied;
    drawn = 0;
    windowStart = now;
  }
}
requestAnimationFrame(frame);
