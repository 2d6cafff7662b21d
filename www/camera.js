// The camera page's glue. The camera (getUserMedia) and BlazePose (@mediapipe/pose, a
// JavaScript-only package) are the browser's; the link to the bridge and the checks of each
// result are Rust (pkg/camera.js, `web::wasm::camera_page`). window.kehastusCameraPage says what
// happens, for tests and the curious.
import { wantsCompat, isMissing } from './bundle.js';

// The bundle with wasm SIMD, or the one without where the browser lacks it (bundle.js); its
// functions once main() has loaded it.
const BUNDLE = wantsCompat() ? 'camera_compat' : 'camera';
let start_camera;
let camera_pose;
let camera_status;
let text;
let translate_page;

// The page's words (web/texts/*/camera.ftl), in the device's language once the bundle is in.
let ready = false;
const t = (key, args) => (ready ? text(key, args ?? {}) : key);
// The link's state ("connected", "lost: why") in words; the why is the browser's.
const LINK_WORDS = {
  connecting: 'link-connecting', connected: 'link-connected', lost: 'link-lost',
  refused: 'link-refused',
};
const PHASE_WORDS = {
  starting: 'phase-starting', opening: 'phase-opening', loading: 'phase-loading',
  finding: 'phase-finding',
};
const MODEL_WORDS = { lite: 'model-lite', full: 'model-full', heavy: 'model-heavy' };
const ACCESS_WORDS = { control: 'access-control', watch: 'access-watch' };
const linkWords = (status) => {
  const [state, ...why] = status.split(': ');
  return [t(LINK_WORDS[state] ?? state), ...why].join(': ');
};

const MODELS = ['lite', 'full', 'heavy'];
const params = new URLSearchParams(location.search);
const video = document.getElementById('video');
const overlay = document.getElementById('overlay');
const context = overlay.getContext('2d');
const cameraLabel = document.getElementById('camera-label');
const cameraChoice = document.getElementById('camera-choice');
const modelChoice = document.getElementById('model-choice');
const figures = document.getElementById('figures');
const statusLine = document.getElementById('status');
const errorBox = document.getElementById('error');

// BlazePose runs its network on the GPU (WebGL) by default; where WebGL is software (SwiftShader,
// llvmpipe: a PC without graphics drivers) the CPU is several times faster. `?inference=cpu`
// or `gpu` chooses.
function softwareGl() {
  const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) return true;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const renderer = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
  return /swiftshader|llvmpipe|softpipe|software/i.test(renderer);
}

const state = {
  pictures: 0,
  withBody: 0,
  sent: 0,
  picturesPerSecond: 0,
  model: MODELS.includes(params.get('model')) ? params.get('model') : 'lite',
  inference: ['cpu', 'gpu'].includes(params.get('inference'))
    ? params.get('inference') : (softwareGl() ? 'cpu' : 'gpu'),
  camera: '',
  link: '',
  access: '',
  note: null,
  clockRoundTripMs: null,
  error: null,
  // What the page is doing, until pictures come: for the person at the camera, and for tests.
  phase: 'starting',
  // Which build of the bundle runs (bundle.js).
  bundle: BUNDLE,
};
window.kehastusCameraPage = state;
modelChoice.value = String(MODELS.indexOf(state.model));

function fail(message) {
  state.error = message;
  errorBox.hidden = false;
  errorBox.textContent = message;
  console.error('[kehastus]', message);
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

async function openCamera(deviceId) {
  for (const track of video.srcObject?.getTracks() ?? []) track.stop();
  const stream = await navigator.mediaDevices.getUserMedia({
    audio: false,
    video: deviceId ? { deviceId: { exact: deviceId } } : { width: 1280, height: 720 },
  });
  video.srcObject = stream;
  await video.play();
  state.camera = stream.getVideoTracks()[0]?.label || t('camera-unnamed');
}

async function listCameras() {
  const cameras = (await navigator.mediaDevices.enumerateDevices())
    .filter((device) => device.kind === 'videoinput');
  cameraChoice.replaceChildren(
    ...cameras.map((camera, i) => new Option(
      camera.label || t('camera-numbered', { number: i + 1 }), camera.deviceId)),
  );
  cameraLabel.hidden = cameras.length < 2;
}

// The picture with the skeleton BlazePose found drawn over it.
function draw(results) {
  const [width, height] = [video.videoWidth, video.videoHeight];
  if (overlay.width !== width || overlay.height !== height) {
    overlay.width = width;
    overlay.height = height;
  }
  context.drawImage(results.image, 0, 0, width, height);
  const marks = results.poseLandmarks;
  if (!marks) return;
  context.lineWidth = Math.max(2, width / 300);
  context.strokeStyle = '#3ddc84';
  context.fillStyle = '#ffffff';
  for (const [a, b] of window.POSE_CONNECTIONS ?? []) {
    const [p, q] = [marks[a], marks[b]];
    if (p.visibility < 0.5 || q.visibility < 0.5) continue;
    context.beginPath();
    context.moveTo(p.x * width, p.y * height);
    context.lineTo(q.x * width, q.y * height);
    context.stroke();
  }
  for (const mark of marks) {
    if (mark.visibility < 0.5) continue;
    context.beginPath();
    context.arc(mark.x * width, mark.y * height, context.lineWidth * 1.5, 0, 2 * Math.PI);
    context.fill();
  }
}

const recent = [];
// When the picture BlazePose is looking at was taken (just before it was handed over).
let takenMs = 0;
function onResults(results) {
  const now = performance.now();
  state.pictures += 1;
  recent.push(now);
  while (recent.length && now - recent[0] > 3000) recent.shift();
  state.picturesPerSecond = recent.length > 1
    ? (recent.length - 1) / ((now - recent[0]) / 1000) : 0;
  const marks = results.poseLandmarks;
  const world = results.poseWorldLandmarks;
  const found = marks?.length === 33 && world?.length === 33;
  if (found) state.withBody += 1;
  const clamp = (v) => Math.min(1, Math.max(0, v ?? 0));
  const sent = camera_pose(
    takenMs,
    video.videoWidth / video.videoHeight,
    new Float32Array(found ? marks.flatMap((m) => [m.x, m.y]) : []),
    new Float32Array(found ? world.flatMap((m) => [m.x, m.y, m.z]) : []),
    new Float32Array(found ? marks.map((m) => clamp(m.visibility)) : []),
  );
  if (sent) state.sent += 1;
  state.phase = 'running';
  draw(results);
}

function showStatus() {
  const status = camera_status(state.picturesPerSecond, state.model);
  if (!status) return;
  Object.assign(state, {
    link: status.link, access: status.access, note: status.note,
    clockRoundTripMs: status.clockRoundTripMs,
  });
  figures.textContent = state.phase !== 'running' ? t(PHASE_WORDS[state.phase])
    : t('camera-figures', {
      camera: state.camera,
      model: t(MODEL_WORDS[state.model]),
      inference: state.inference.toUpperCase(),
      rate: state.picturesPerSecond.toFixed(1),
      sent: state.sent,
    });
  statusLine.textContent = [
    linkWords(status.link),
    status.access && t(ACCESS_WORDS[status.access]),
    status.note,
    status.refusal && t('camera-refused', { why: status.refusal }),
  ].filter(Boolean).join(' · ');
}

async function load() {
  let module;
  try {
    module = await import(`./pkg/${BUNDLE}.js`);
  } catch (err) {
    // not words: before the bundle loads there are none; both languages, then.
    if (await isMissing(BUNDLE)) throw new Error('see brauser vajab ühilduvat kaameralehte (ilma wasm SIMD-ita): ehita see käsuga cargo xtask web / this browser needs the camera page built without wasm SIMD: build it with cargo xtask web');
    throw err;
  }
  await module.default();
  ({ start_camera, camera_pose, camera_status, text, translate_page } = module);
}

async function main() {
  await load();
  ready = true;
  translate_page();
  start_camera();
  // Often: the link's answers (the bridge's clock among them) are read here.
  setInterval(showStatus, 50);
  if (!navigator.mediaDevices?.getUserMedia) {
    fail(t('camera-needs-https'));
    return;
  }
  if (!window.Pose) {
    fail(t('camera-no-blazepose'));
    return;
  }
  state.phase = 'opening';
  await openCamera();
  await listCameras();
  cameraChoice.addEventListener('change', () => openCamera(cameraChoice.value).catch(
    (err) => fail(t('camera-cannot-open', { error: String(err) }))));
  const pose = new window.Pose({ locateFile: (file) => `node_modules/@mediapipe/pose/${file}` });
  const options = (model) => ({
    modelComplexity: MODELS.indexOf(model),
    smoothLandmarks: true,
    enableSegmentation: false,
    selfieMode: false,
    minDetectionConfidence: 0.5,
    minTrackingConfidence: 0.5,
    // Not in the package's typings, but in its graph options (InferenceCalculator).
    useCpuInference: state.inference === 'cpu',
  });
  pose.setOptions(options(state.model));
  pose.onResults(onResults);
  modelChoice.addEventListener('change', () => {
    state.model = MODELS[Number(modelChoice.value)];
    pose.setOptions(options(state.model));
  });
  state.phase = 'loading';
  await pose.initialize();
  state.phase = 'finding';
  for (;;) {
    if (video.readyState >= 2 && video.videoWidth > 0) {
      try {
        takenMs = performance.now();
        await pose.send({ image: video });
      } catch (err) {
        fail(t('camera-blazepose-failed', { error: String(err) }));
        await sleep(1000);
      }
      // `send` settles without ever giving the page's other tasks a turn (timers, the link to
      // the bridge, input): yield once per picture, or the page freezes while it detects.
      await sleep(0);
    } else {
      await sleep(100);
    }
  }
}

main().catch((err) => fail(ready ? t('camera-cannot-start', { error: String(err) })
  // not words: before the bundle loads there are none; both languages, then.
  : `Kaameraleht ei käivitunud / The camera page could not start: ${err}`));
