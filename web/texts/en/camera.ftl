# The camera page (www/camera.html, www/camera.js), in English. Every message is in
# ../et/camera.ftl too.

page-title = Kehastus — camera
camera-choice = Camera
model-choice = Model
model-lite-choice = lite (fastest)
model-full-choice = full
model-heavy-choice = heavy (best, slowest)
model-lite = lite
model-full = full
model-heavy = heavy
camera-unnamed = camera
camera-numbered = camera { $number }
phase-starting = starting…
phase-opening = opening the camera…
phase-loading = loading BlazePose…
phase-finding = finding the body in the first picture (the first takes longest)…
camera-figures = { $camera } · BlazePose { $model } on the { $inference } · { $rate } pictures/s · { $sent } sent
link-connecting = bridge: connecting
link-connected = bridge: connected
link-lost = bridge: unreachable, retrying
link-refused = bridge: refused
access-control = this camera feeds the show
access-watch = this camera is not used (no operator token)
camera-refused = last result refused: { $why }
camera-needs-https = This browser gives cameras only to https:// pages and to http://localhost: open the camera page on the bridge's own machine (http://localhost:8420/camera?token=…).
camera-no-blazepose = BlazePose did not load (node_modules/@mediapipe/pose): build the pages with cargo xtask web.
camera-cannot-open = The camera could not be opened: { $error }
camera-blazepose-failed = BlazePose failed: { $error }
camera-cannot-start = The camera page could not start: { $error }
