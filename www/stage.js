// Starts the stage with the backend that draws best here: WebGPU where the browser has a GPU
// adapter for it, WebGL2 where it has none or only a software one (a PC without a graphics
// driver: WebGL2 draws about 1.5 times the frames on the same software renderer,
// docs/BENCHMARKS.md). ?backend=webgpu or ?backend=webgl2 forces either. One bundle has both
// (`stage`, with wasm SIMD); a browser without SIMD gets `stage_compat`, WebGL2 only (bundle.js).
import { wantsCompat, isMissing } from './bundle.js';

const params = new URLSearchParams(location.search);
const errorBox = document.getElementById('error');

function showError(message) {
  errorBox.hidden = false;
  errorBox.textContent = message;
  console.error('[kehastus]', message);
}

// A software adapter (SwiftShader, WARP, lavapipe): the browser says so where it can
// (`GPUAdapterInfo.isFallbackAdapter`, Chrome 136+; `GPUAdapter.isFallbackAdapter` before), and
// Chrome's SwiftShader names itself.
function isSoftware(adapter) {
  const info = adapter.info ?? {};
  return info.isFallbackAdapter === true || adapter.isFallbackAdapter === true
    || info.architecture === 'swiftshader';
}

// Which backend to start and why (the M overlay says it: `backend-why-*` in stage.ftl).
async function chooseBackend() {
  const asked = params.get('backend');
  if (asked === 'webgl2') return { backend: 'webgl2', why: 'backend-why-asked' };
  if (!navigator.gpu) return { backend: 'webgl2', why: 'backend-why-no-webgpu' };
  let adapter = null;
  try {
    adapter = await navigator.gpu.requestAdapter();
  } catch (_) {
    adapter = null;
  }
  if (adapter === null) return { backend: 'webgl2', why: 'backend-why-no-adapter' };
  if (asked === 'webgpu') return { backend: 'webgpu', why: 'backend-why-asked' };
  if (isSoftware(adapter)) return { backend: 'webgl2', why: 'backend-why-software' };
  return { backend: 'webgpu', why: 'backend-why-gpu' };
}
// What was chosen, for the overlay and for tests.
window.kehastusBackendChoice = null;

// Model textures are decoded by the browser (native, fast, no decoder in the wasm): PNG or JPEG
// bytes in, RGBA pixels out, shrunk to at most maxSide pixels a side. Colour is left as stored
// (sRGB); alpha is not premultiplied.
window.kehastusDecodeImage = async (bytes, mimeType, maxSide) => {
  const blob = new Blob([bytes], { type: mimeType });
  const probe = await createImageBitmap(blob);
  const scale = Math.min(1, maxSide / Math.max(probe.width, probe.height));
  const width = Math.max(1, Math.round(probe.width * scale));
  const height = Math.max(1, Math.round(probe.height * scale));
  probe.close();
  const bitmap = await createImageBitmap(blob, {
    resizeWidth: width, resizeHeight: height, resizeQuality: 'high',
    premultiplyAlpha: 'none', colorSpaceConversion: 'none', imageOrientation: 'none',
  });
  const canvas = new OffscreenCanvas(width, height);
  const context = canvas.getContext('2d');
  context.drawImage(bitmap, 0, 0);
  bitmap.close();
  return { width, height, data: context.getImageData(0, 0, width, height).data };
};

// The WebGL2 stage draws straight into the canvas's own framebuffer. wgpu's GL backend asks
// for COLOR_ATTACHMENT0 at every pass, which that framebuffer refuses (its one buffer is BACK)
// with a console warning per frame, hiding real ones: asked while the canvas's framebuffer is
// bound, this context asks for BACK instead. Other framebuffers are left as they are.
window.kehastusDrawIntoCanvas = (gl) => {
  const bindFramebuffer = gl.bindFramebuffer.bind(gl);
  const drawBuffers = gl.drawBuffers.bind(gl);
  let drawingIntoCanvas = true;
  gl.bindFramebuffer = (target, framebuffer) => {
    if (target !== gl.READ_FRAMEBUFFER) drawingIntoCanvas = framebuffer == null;
    bindFramebuffer(target, framebuffer);
  };
  gl.drawBuffers = (buffers) => drawBuffers(drawingIntoCanvas ? [gl.BACK] : buffers);
};

// The page's words (web/texts/*/stage.ftl), from the bundle once it is in.
let text = null;
const t = (key, args) => (text ? text(key, args ?? {}) : key);
// The link's state ("connected", "lost: why") in words; the why is the browser's.
const LINK_WORDS = {
  connecting: 'link-connecting', connected: 'link-connected', lost: 'link-lost',
  refused: 'link-refused',
};
const linkWords = (status) => {
  const [state, ...why] = status.split(': ');
  return [t(LINK_WORDS[state] ?? state), ...why].join(': ');
};

async function load(bundle) {
  const module = await import(`./pkg/${bundle}.js`);
  await module.default();
  text = module.text;
  module.translate_page();
  return module;
}

// A canvas keeps the first kind of context it gave out: a WebGL2 start after a failed WebGPU one
// draws into a fresh canvas in its place.
function freshCanvas() {
  const old = document.getElementById('stage');
  old.replaceWith(old.cloneNode(false));
}

async function main() {
  if (wantsCompat()) {
    const choice = { bundle: 'stage_compat', backend: 'webgl2', why: 'backend-why-no-simd' };
    window.kehastusBackendChoice = choice;
    let module;
    try {
      module = await load(choice.bundle);
    } catch (err) {
      // not words: before the bundle loads there are none; both languages, then.
      if (await isMissing(choice.bundle)) throw new Error('see brauser vajab ühilduvat lava (ilma wasm SIMD-ita): ehita see käsuga cargo xtask web / this browser needs the stage built without wasm SIMD: build it with cargo xtask web');
      throw err;
    }
    await module.start_stage('stage', 'labels', choice.backend);
    return;
  }
  const choice = { bundle: 'stage', ...(await chooseBackend()) };
  window.kehastusBackendChoice = choice;
  const module = await load(choice.bundle);
  try {
    await module.start_stage('stage', 'labels', choice.backend);
  } catch (err) {
    if (choice.backend !== 'webgpu') throw err;
    console.warn('[kehastus] WebGPU failed, falling back to WebGL2:', err);
    window.kehastusBackendChoice = { bundle: 'stage', backend: 'webgl2', why: 'backend-why-failed' };
    freshCanvas();
    await module.start_stage('stage', 'labels', 'webgl2');
  }
}

main().catch((err) => showError(text ? t('stage-cannot-start', { error: String(err) })
  // not words: before the bundle loads there are none; both languages, then.
  : `Lava ei käivitunud / The stage could not start: ${err}`));

// Fullscreen on F (for the projector) and on double click.
function toggleFullscreen() {
  if (document.fullscreenElement) document.exitFullscreen();
  else document.documentElement.requestFullscreen().catch(() => {});
}
window.addEventListener('dblclick', toggleFullscreen);
const fullscreenButton = document.getElementById('fullscreen');
fullscreenButton.addEventListener('click', toggleFullscreen);

// The seed's "M": an on-stage status overlay for whoever stands at the projector PC.
const statusBox = document.getElementById('status');
function showStatus() {
  const s = window.kehastusStage;
  statusBox.textContent = s
    ? t('stage-status', {
      backend: s.backend,
      why: t(window.kehastusBackendChoice?.why ?? 'backend-why-asked'),
      link: linkWords(s.status),
      drawn: s.drawnPerS.toFixed(0),
      received: s.receivedPerS.toFixed(0),
      on_stage: s.occupiedSlots,
      frame: s.lastSeq,
      reconnects: s.reconnects,
    })
    : t('stage-starting');
}
setInterval(() => { if (!statusBox.hidden) showStatus(); }, 500);

window.addEventListener('keydown', (e) => {
  if (e.key === 'f' || e.key === 'F') toggleFullscreen();
  if (e.key === 'm' || e.key === 'M') {
    statusBox.hidden = !statusBox.hidden;
    showStatus();
  }
});

// The button only shows while the mouse moves: nothing on the projection during the show.
let hideTimer = 0;
window.addEventListener('mousemove', () => {
  fullscreenButton.classList.add('visible');
  clearTimeout(hideTimer);
  hideTimer = setTimeout(() => fullscreenButton.classList.remove('visible'), 2500);
});
