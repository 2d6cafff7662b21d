// Loads the stage bundle this browser can run: WebGPU where an adapter is available, WebGL2
// otherwise (or when the page is opened with ?backend=webgl2). The WebGL2 bundle is about
// 1.6 MB larger, so the projector only downloads it when it needs it.
const params = new URLSearchParams(location.search);
const errorBox = document.getElementById('error');

function showError(message) {
  errorBox.hidden = false;
  errorBox.textContent = message;
  console.error('[kehastus]', message);
}

async function webGpuUsable() {
  if (params.get('backend') === 'webgl2' || !navigator.gpu) return false;
  try {
    return (await navigator.gpu.requestAdapter()) !== null;
  } catch (_) {
    return false;
  }
}

async function boot(bundle) {
  const module = await import(`./pkg/${bundle}.js`);
  await module.default();
  await module.start_stage('stage', 'labels');
}

async function main() {
  const first = (await webGpuUsable()) ? 'stage_webgpu' : 'stage_webgl';
  try {
    await boot(first);
  } catch (err) {
    if (first !== 'stage_webgpu') throw err;
    console.warn('[kehastus] WebGPU failed, falling back to WebGL2:', err);
    await boot('stage_webgl');
  }
}

main().catch((err) => showError(`The stage could not start: ${err}`));

// Fullscreen on F (for the projector) and on double click.
function toggleFullscreen() {
  if (document.fullscreenElement) document.exitFullscreen();
  else document.documentElement.requestFullscreen().catch(() => {});
}
window.addEventListener('keydown', (e) => { if (e.key === 'f' || e.key === 'F') toggleFullscreen(); });
window.addEventListener('dblclick', toggleFullscreen);
