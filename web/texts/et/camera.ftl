# Kaameraleht (www/camera.html, www/camera.js) eesti keeles. Iga sõnum on ka failis
# ../en/camera.ftl.

page-title = Kehastus — kaamera
camera-choice = Kaamera
model-choice = Mudel
model-lite-choice = kerge (kiireim)
model-full-choice = täis
model-heavy-choice = raske (parim, aeglaseim)
model-lite = kerge
model-full = täis
model-heavy = raske
camera-unnamed = kaamera
camera-numbered = kaamera { $number }
phase-starting = käivitun…
phase-opening = avan kaamerat…
phase-loading = laadin BlazePose'i…
phase-finding = otsin esimeselt pildilt keha (esimene võtab kõige kauem)…
camera-figures = { $camera } · BlazePose { $model }, { $inference } · { $rate } pilti/s · { $sent } saadetud
link-connecting = sild: ühendan
link-connected = sild: ühendatud
link-lost = sild: ei vasta, proovin uuesti
link-refused = sild: ei lubanud
access-control = see kaamera toidab etendust
access-watch = seda kaamerat ei kasutata (operaatori võtit pole)
camera-refused = viimane tulemus lükati tagasi: { $why }
camera-needs-https = See brauser annab kaamera ainult https://-lehtedele ja aadressile http://localhost: ava kaameraleht silla enda arvutis (http://localhost:8420/camera?token=…).
camera-no-blazepose = BlazePose ei laadinud (node_modules/@mediapipe/pose): ehita lehed käsuga cargo xtask web.
camera-cannot-open = Kaamerat ei saanud avada: { $error }
camera-blazepose-failed = BlazePose ebaõnnestus: { $error }
camera-cannot-start = Kaameraleht ei käivitunud: { $error }
