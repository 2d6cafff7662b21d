# Lavaleht (www/stage.html, www/stage.js) eesti keeles: pealkiri ja „M“-kate sellele, kes seisab
# projektori arvuti juures. Iga sõnum on ka failis ../en/stage.ftl.

page-title = Kehastus — lava
fullscreen = Täisekraan (F)
stage-starting = käivitun…
stage-cannot-start = Lava ei käivitunud: { $error }
stage-status = { $backend } · { $link } · joonistab { $drawn }/s · saab { $received }/s · laval { $on_stage } · kaader { $frame } · taasühendusi { $reconnects }
link-connecting = ühendan sillaga
link-connected = ühendatud
link-lost = sild ei vasta, proovin uuesti
link-refused = sild ei lubanud
