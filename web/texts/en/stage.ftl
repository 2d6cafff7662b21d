# The stage page (www/stage.html, www/stage.js), in English: its title and the "M" overlay for
# whoever stands at the projector PC. Every message is in ../et/stage.ftl too.

page-title = Kehastus — stage
fullscreen = Fullscreen (F)
stage-starting = starting…
stage-cannot-start = The stage could not start: { $error }
stage-status = { $backend } ({ $why }) · { $link } · drawn { $drawn }/s · received { $received }/s · { $on_stage } on stage · frame { $frame } · reconnects { $reconnects }
backend-why-gpu = the GPU
backend-why-software = WebGPU here is software only, WebGL2 draws more
backend-why-no-webgpu = this browser has no WebGPU
backend-why-no-adapter = WebGPU has no adapter here
backend-why-failed = WebGPU failed to start
backend-why-asked = as the address asks
backend-why-no-simd = this browser has no wasm SIMD: the compatibility build
link-connecting = connecting to the bridge
link-connected = connected
link-lost = bridge unreachable, retrying
link-refused = refused by the bridge
