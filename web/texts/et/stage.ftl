# Lavaleht (www/stage.html, www/stage.js) eesti keeles: pealkiri ja „M“-kate sellele, kes seisab
# projektori arvuti juures. Iga sõnum on ka failis ../en/stage.ftl.

page-title = Kehastus — lava
fullscreen = Täisekraan (F)
stage-starting = käivitun…
stage-cannot-start = Lava ei käivitunud: { $error }
stage-status = { $backend } ({ $why }) · { $link } · joonistab { $drawn }/s · saab { $received }/s · laval { $on_stage } · kaader { $frame } · taasühendusi { $reconnects }
backend-why-gpu = graafikakaart
backend-why-software = WebGPU on siin ainult tarkvaraline, WebGL2 joonistab rohkem
backend-why-no-webgpu = selles brauseris pole WebGPU-d
backend-why-no-adapter = WebGPU-l pole siin adapterit
backend-why-failed = WebGPU ei käivitunud
backend-why-asked = nagu aadress palub
backend-why-no-simd = selles brauseris pole wasm SIMD-i: ühilduv versioon
link-connecting = ühendan sillaga
link-connected = ühendatud
link-lost = sild ei vasta, proovin uuesti
link-refused = sild ei lubanud
