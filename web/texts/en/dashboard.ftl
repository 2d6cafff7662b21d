# The operator dashboard, in English. Every message here is in ../et/dashboard.ftl too, with the
# same variables (a test checks). Words a stage technician uses: see docs/GLOSSARY.md.

## Tabs

tab-slots = Slots
tab-cues = Cues
tab-look = Look
tab-stage-map = Stage map
tab-filters = Filters
tab-calibration = Calibration
tab-clients = Clients
tab-source = Source & REC

## The top bar

link-connecting = Connecting to the bridge…
link-lost = Bridge unreachable ({ $reason }); retrying…
link-refused = Refused by the bridge: { $reason }
view-only-default = this dashboard can watch but not change anything
view-only = View only: { $note }
not-saved = NOT SAVED: { $reason }. The show runs, but a restart would lose the last changes; the bridge keeps trying.
recording-stopped = RECORDING STOPPED: { $reason }.
blackout = Blackout
blackout-back = Bring them back
blackout-on = BLACKOUT: no performer on any output
blackout-hint = Every avatar off every output, with a 1 s fade; tap again to bring them back
mode-locked = SHOW: setup locked
mode-hold-to-unlock = Hold to unlock
mode-lock = Lock for the show
mode-lock-hint = Locks calibration, filters, source, outputs, looks, cues and libraries
locked-note = Locked for the show: GO, Back, blackout, hide and show work; hold “Hold to unlock” at the top to change the setup.
language-hint = Speak { $language } on this tablet (it remembers it)

## Slot cards

slot-title = Slot { $number }
card-tracking = Tracking
card-held = Held
card-fading-out = Fading out
card-not-tracking = Not Tracking
card-hidden = Hidden
card-tracking-hint = the performer is seen and the avatar follows them
card-held-hint = the sensor lost the performer for a moment: the avatar holds its pose
card-fading-out-hint = the performer is gone: the avatar is fading out
card-not-tracking-hint = nobody is on this slot
card-hidden-hint = the avatar is hidden from the stage (Show avatar brings it back)
slot-tracking-id = the sensor's tracking id { $id }
performer-short = P{ $number }
performer-new = a new performer
performer-none = no performer
state-empty = empty
state-entering = entering
state-tracked = tracked
state-occluded = hidden from the sensor
state-leaving = leaving
model-default = Default mannequin
model-missing = { $name } (missing)
model-broken = { $name } (broken)
slot-model = Model
slot-hide = Hide avatar
slot-show = Show avatar
slot-skeleton = Skeleton
slot-pin = Keep this performer
slot-pin-hint = Keep the performer now on this slot on it, whatever the tracker would do
slot-unpin = Let go
slot-unpin-performer = Let go of P{ $number }
slot-pinned-hint = kept on this slot: the sensor's tracking id { $id }
slot-swap = Swap
slot-swap-with = with…

## Cues

cues-none = No cues yet: set the stage up, then store it below as cue 1.
cue-row = { $number }  { $name }  ({ $fade_s } s)
cue-row-on-stage = { $row }  ON STAGE
cue-go = GO { $number }
cue-hold-to-replace = Hold to replace cue { $number }
cue-hold-to-delete = Hold to delete cue { $number }
cues-nothing-run = Nothing run yet
cues-on-stage = On stage: { $number } { $name }
cues-go-next = GO: { $number } { $name }
cues-go = GO
cues-go-end = GO: end of the list
cues-back = Back
cues-store-title = Store the look on stage
cue-default-name = Cue { $number }
cues-name = Name
cues-fade = Fade
seconds = { $value } s
cues-name-invalid = A cue's name is 1 to { $max } letters, on one line.
cues-store-as = Store as cue { $number }

## Libraries

libraries-title = Libraries
library-title = { $title } ({ $count })
library-models = Models
library-takes = Takes
library-sets = Sets
library-no-models = No models yet: upload one above.
library-no-takes = No takes yet: record one or upload one above.
library-no-sets = No sets yet: upload one above.
library-not-used = not used
library-used-by = used by { $uses }
library-new-name = New name
library-save-name = Save the name
cancel = Cancel
library-rename = Rename { $name }
library-hold-to-delete = Hold to delete { $name }

## Look

background-black = Black
background-night = Night
background-dusk = Dusk
background-day = Day
background-white = White
tint-none = None
tint-warm = Warm
tint-cool = Cool
tint-red = Red
tint-green = Green
tint-shade = Shade
light-stage = Stage
light-soft = Soft
light-dramatic = Dramatic
outputs-title = Outputs
outputs-new = New output
outputs-new-hint = e.g. side
outputs-add = Add output
outputs-name-invalid = An output's name is 1 to { $max } small letters, digits, - or _.
outputs-address = A projector shows it at /?output={ $name } (main: the plain address).
outputs-remove = Remove output { $name }
output-no-stage = no stage
output-stages = { $count ->
    [one] 1 stage, { $slowest }/s
   *[other] { $count } stages, slowest { $slowest }/s
}
look-framing = Framing
framing-front = Front
framing-wide = Wide
framing-high = High
framing-flat = Flat
look-mirror = Mirror (rear projection)
look-grid = Floor grid
look-shadows = Shadows
look-picture = Picture
look-fill = Fill
look-edge-to-edge = Edge to edge
look-safe-area = Safe { $percent } %
look-background = Background
look-light = Light
look-slots-shown = Slots shown
look-set = Set
look-no-set = No set
look-triangles = { $count } triangles
look-upload-set = Upload a set…
look-set-not-in-library = it is not in the sets library
look-set-cannot-show = The set { $name } cannot be shown ({ $problem }); the stage is drawn without it.
look-each-slot = Each slot's look
look-size = size { $scale }×
look-smaller = Smaller { $number }
look-larger = Larger { $number }
look-child = Child
look-adult = Adult
look-tint = Tint
look-number-over-head = Number over head
look-reset = Reset

## Sensor nodes

in-use = in use
on = on
frames-per-s = { $rate } frames/s
nodes-choice = Sensors (fused)
nodes-choice-hint = Every sensor PC running `kehastus node` for this show, placed by a walk and fused into one body per performer
nodes-listening = Listening for the sensor nodes…
nodes-keep-streams = Keep each sensor's stream with a take
nodes-keep-streams-hint = A take recorded from Sensors (fused) also keeps what every node sent, so the rehearsal can be fused again after a better calibration walk
nodes-keep-streams-off = off: a take keeps the fused performers only
nodes-none = No sensor node heard yet. On each sensor PC run `kehastus node --name NAME --key KEY` (docs/SHOW-PC.md).
nodes-lost-ago = lost { $seconds } s ago
nodes-bodies-clock = { $bodies } bodies · clock { $offset_ms } ms
nodes-reference = the stage is measured from it
nodes-placed = placed, ±{ $residual_mm } mm
nodes-not-placed = not placed: walk to place it
nodes-agrees = agrees within { $cm } cm
nodes-refused = { $count } messages refused (not this show's key, or broken)
nodes-refused-why = { $count } messages refused (not this show's key, or broken): { $why }
nodes-key = Node key for a new sensor PC
nodes-placed-against = Placed against node “{ $name }”.
kind-webcam = webcam
kind-replay = replay
walk-how = Calibrate: one performer walks for 20 s across where the sensors see, the others off stage.
walk-start = Calibrate: walk 20 s
walk-walking = walking: one person only…
walk-done = Walk done, against “{ $name }”:
walk-placed = { $name }: placed, ±{ $residual_mm } mm over { $extent_m } m
walk-not-placed = { $name }: not placed: { $why }
walk-failed = not calibrated: { $why }

## Outputs beside the stage

vmc-send = Send VMC: each slot's performer to one receiver (VSeeFace, Warudo, VNyan)
vmc-rate = VMC bundles a second, at most
vmc-slot-to = Slot { $number } to
osc-send = Send OSC: every performer's joints to one receiver (TouchDesigner, Isadora, Vuo)
osc-to = To
osc-rate = OSC frames a second, at most
osc-profile-ni-mate = NI mate (Vuo, Isadora)
osc-profile-flat = flat (TouchDesigner)
address-hint = address:{ $port }
address-wrong = an IP address and port, e.g. { $example }
output-off = { $name }: off
output-packets = { $name }: { $rate } packets/s
output-errors = { " · " }{ $count } errors
output-last-error = { " " }(the last: { $error })
osc-in-title = Cues in (OSC: QLab, TouchOSC…)
osc-in-take = Take cues (/kehastus/slot/1/model, /kehastus/record/start…) from the machines below
osc-in-port = UDP port
osc-in-port-wrong = a port from 1 to 65535
osc-in-senders = Allowed senders
osc-in-senders-wrong = IP addresses separated by commas

## Filters and tracking

filter-live = Live: jitter { $raw_mm } mm raw, { $filtered_mm } mm filtered · lag { $lag_ms } ms
filter-live-none = Live: no tracked performer to measure
filter-title = Position filter
filter-none = None
filter-average = Moving average
filter-holt = Holt (Kinect SDK)
filter-one-euro = Adaptive (One Euro)
filter-none-note = Raw positions: no lag, all the sensor's jitter.
filter-frames-averaged = frames averaged
filter-smoothing = smoothing
filter-correction = correction
filter-prediction = prediction (frames)
filter-jitter-radius = jitter radius (m)
filter-max-deviation = max deviation (m)
filter-steadiness = steadiness when still (Hz): lower is steadier
filter-speed = follow fast moves: higher is less lag
filter-guessed = extra smoothing of guessed joints
filter-outlier = ignore jumps over (m, 0 = off)
track-title = Tracking
track-hold = Hold and recognise
track-seed = 2018 rule (hide at once)
track-grace = hold a lost performer (s)
track-reid = recognise within (m)
track-fade-in = fade in (s)
track-fade-out = fade out (s)

## Calibration

calibration-measured-down = Measured from the floor: sensor { $height_m } m high, tilted { $tilt_deg }° down, roll { $roll_deg }°
calibration-measured-up = Measured from the floor: sensor { $height_m } m high, tilted { $tilt_deg }° up, roll { $roll_deg }°
calibration-no-floor = The sensor reports no floor: the fixed height below is used.
calibration-use-floor = Height and tilt from the floor the sensor sees
calibration-height = Sensor height (m)
calibration-yaw = Turn (°)
calibration-offset-x = Offset x (left/right) (m)
calibration-offset-y = Offset y (up) (m)
calibration-offset-z = Offset z (toward the audience) (m)
calibration-mirror = Mirror (performers see themselves)
calibration-hold-to-reset = Hold to reset calibration

## Source & REC

waiting-for-show = Waiting for the show…
waiting-for-status = Waiting for the bridge's status…
source-title = Feed the stage from
source-download = Download a performer: BVH (Blender, MotionBuilder), or GLB on the slot's model
source-starting = { $name }: starting…
source-running = { $name }: running · { $rate } frames/s · newest frame { $age_ms } ms old
source-retrying = { $name }: not working, trying again (attempt { $attempt }): { $reason }
source-ended = { $name }: played to its end
source-restarts = It failed and was opened again { $count } times.
uptime = Bridge up for { $duration }
replay-at = { $position } of { $length }
replay-at-paused = { $position } of { $length } · paused
replay-play = Play
replay-pause = Pause
replay-to-start = Back to the start
replay-position = position
replay-loop = Loop
source-demo = Demo performers
source-calm-demo = Calm demo
source-calm-demo-hint = Six performers who stay on their slots: for rehearsing the dashboard
source-takes = Recordings in the takes folder
source-no-takes = None yet: record one below, or upload a take or a Kinect recording.
source-replay = Replay { $name }
source-take-recording = recording now: replay it once it is stopped
source-take-length = { $duration } · { $frames } frames
fuse-again = Fuse again
fuse-again-hint = Fuses what { $nodes } sent again, with the places the last walk found, into a new take
fuse-again-fusing = fusing…
fuse-again-done = fused again: { $take }, { $frames } frames
fuse-again-failed = not fused again: { $why }
fuse-again-kept = { $count } sensors' streams kept
camera-rate = { $name } ({ $rate } pictures/s)
cameras-none = none connected
cameras = Cameras: { $detail }
cameras-mount = How the cameras are mounted
cameras-height = camera height (m)
cameras-tilt = tilt down (°)
cameras-fov = field of view, vertical (°)
cameras-use = Use the cameras
cameras-any-slot = any slot
camera-rate-age = { $name }: { $rate } pictures/s, { $age_ms } ms old on arrival
camera-rate-alone = { $name }: { $rate } pictures/s
camera-not-connected = { $name }: not connected
measure-how = Or measure the tilt and field of view: a person stands still on a floor mark in the middle of the picture, facing the camera.
measure-person-height = person's height (m)
measure-distance = mark's distance from the camera (m)
measure-start = Measure: stand still 3 s
measure-measuring = measuring: stand still…
measure-done = measured: tilt { $tilt_deg }° down, field of view { $fov_deg }°
measure-failed = not measured: { $why }
sensor-not-looked-for = not looked for yet
sensor-use-kinect2 = Use the Kinect v2
sensor-processing = processing
sensor-device = sensor
sensor-use-this = Use this sensor

## Clients

clients-none-yet = No client list yet: it comes once a second from the bridge.
clients-count-only = { $count } clients connected: the list is for dashboards with the operator token.
client-figures = drawn { $drawn }/s · received { $received }/s · latency { $latency } · skipped { $skipped }
clients-unlisted = … and { $count } more (previews and other clients)
door = Connections: { $open } of { $limit } open · { $refused } refused · { $commands_refused } commands refused
role-stage = stage
role-dashboard = dashboard
role-preview = preview
role-camera = camera
role-other = other
access-control = controls
access-watch = watches only
clients-client = Client
clients-role = Role
clients-access = Can
clients-drawn = Drawn/s
clients-received = Received/s
clients-latency = Latency
clients-skipped = Skipped
clients-latency-hint = A stage's: from the bridge taking the sensor's frame to the refresh that shows it, and the stage's timing (predict or delay). Others': how old the newest frame was when drawn.

## Recording and uploads

rec-recording = REC  Recording { $file } ({ $duration })
rec-stop = Stop recording
rec-not-recording = Not recording. Takes go to the bridge's takes folder.
rec-start = Start recording
upload-models = Model library: { $count } models (.glb, .gltf, .vrm; at most 64 MB each)
upload-model = Upload a model…
upload-recordings = Recordings to replay: takes, Kinectron or Azure Kinect JSON, KinectReader CSV, NTU RGB+D .skeleton (at most 512 MB each)
upload-recording = Upload a recording…

## The status bar

bar-link = Link { $rate }/s
bar-connecting = Connecting…
bar-no-link = NO LINK to the bridge
bar-no-frame = { $name }: no frame for { $seconds } s
bar-source = { $name } { $rate }/s
bar-starting = { $name }: starting
bar-failed = { $name } FAILED: { $reason }
bar-ended = { $name }: ended
bar-rec-stopped = REC STOPPED
bar-no-cue = no cue yet
bar-cue-end = end
bar-cue = Cue { $now } · next { $next }
bar-blackout = BLACKOUT
bar-no-screen = { $name }: no screen
bar-stage-empty = STAGE EMPTY: the source failed

## Toasts

refused-not-a-model = { $name } is not a 3D model or scene the bridge can use (glTF, GLB or VRM).
refused-not-a-recording = { $name } is not a recording the bridge can replay (a take, Kinectron or Azure Kinect JSON, KinectReader CSV, NTU RGB+D .skeleton).
refused-not-for-library = { $name } is not a file this library takes.
refused-too-large = The file is too large for this library.
details = Details
ok = OK

## Undo and history

undo = Undo
undo-takes-back = takes back: { $what }
redo = Redo
history = History
history-title = The show's last changes, newest first
history-now = { $age } · { $what } (now)
history-back-here = Go back here
history-forward-here = Go forward here
age-now = just now
age-seconds = { $count } s ago
age-minutes = { $count } min ago
age-hours = { $count } h ago
age-days = { $count ->
    [one] 1 day ago
   *[other] { $count } days ago
}
hold-hint = Hold for { $seconds } s: a tap does nothing

## Stage map

map-camera = { $name } camera
map-sensor = sensor
map-nobody = Nobody on stage.
map-seen-by-none = seen by no sensor
map-seen-by = seen by { $sensors }
map-from-sensor = { $range_m } m from the sensor, { $angle_deg }° off its axis
map-slot = Slot { $number }: { $whereabouts }
map-slot-leaving = Slot { $number }: { $whereabouts } — about to leave the tracked area
map-legend-nodes = White: each sensor node where the walk placed it. Blue: what it sees, deeper where views overlap. Yellow ring: about to leave.
map-legend-nodes-unplaced = White: each sensor node where the walk placed it. Blue: what it sees, deeper where views overlap. Yellow ring: about to leave. Not on the map until a walk places them: { $nodes }.
map-legend-sensor = White: the sensor. Blue: what it sees (70°, 0.5–4.5 m). Yellow ring: about to leave.

## The page's uploads and downloads (www/operator.html)

page-title = Kehastus — operator
upload-uploading = Uploading { $name } ({ $size_mb } MB)…
upload-replace-ask = { $uses }.

    Replace { $name }?
upload-not-replaced = { $name } was not replaced
upload-in-models = { $name } is in the model library
upload-in-takes = { $name } is in the takes folder
upload-in-sets = { $name } is in the sets library
upload-failed = { $name } did not reach the bridge: is the network up? ({ $error })
download-exporting = Exporting { $path }…
download-done = { $name } is downloaded
download-failed = The export of { $path } failed: { $error }

## What a change was (Undo, History)

change-first = the show before the first change
change-slot-model = slot { $slot }: { $model }
change-slot-default-model = slot { $slot }: the default avatar
change-slot-shown = slot { $slot } shown
change-slot-hidden = slot { $slot } hidden
change-slot-skeleton-on = slot { $slot }: skeleton on
change-slot-skeleton-off = slot { $slot }: skeleton off
change-slot-look = slot { $slot }: size, place or colour
change-filter = smoothing
change-track = slot assignment
change-calibration = sensor placement
change-source = source: { $source }
cameras-source = the cameras
change-vmc = VMC output
change-osc-out = OSC output
change-osc-in = OSC cues in
change-output = output { $name }
change-output-removed = output { $name } removed
change-cue-stored = cue { $number } stored
change-cue-deleted = cue { $number } deleted
change-keep-streams-on = keep each sensor's stream: on
change-keep-streams-off = keep each sensor's stream: off
change-cameras-measured = cameras measured
change-nodes-walked = sensor nodes placed by the walk
change-on-stage = cue { $number } on stage
change-as-on-stage = the show as it was on stage

## The Projection tab: each output onto its projector.
tab-projection = Projection
projection-pattern = Test pattern
projection-pattern-off = Off
projection-pattern-grid = Grid
projection-pattern-circles = Circles
projection-pattern-ramps = Ramps
projection-pattern-blend = Blend check
projection-locked = Locked
projection-locked-note = Locked for the show: unlock it to move the picture.
projection-raster = The projector's picture: drag the corners (and the grid and mask points) where the picture must land.
projection-corner-top-left = Top-left corner
projection-corner-top-right = Top-right corner
projection-corner-bottom-right = Bottom-right corner
projection-corner-bottom-left = Bottom-left corner
projection-grid-point = Grid point { $number }
projection-mask-point = Mask { $mask } point { $number }
projection-none-chosen = Tap a point to choose it, then nudge it here one pixel at a time.
projection-nudge = Nudge by one pixel:
projection-left = Move left
projection-right = Move right
projection-up = Move up
projection-down = Move down
projection-reset-corners = Corners back to the edges
projection-grid = Grid warp:
projection-grid-off = Off
projection-grid-size = { $columns } × { $rows }
projection-add-mask = Add a mask
projection-remove-mask = Remove the last mask
projection-mask-feather = Soft mask edge
projection-edges = Soft edges, where two projectors overlap (how far in from each side):
projection-edge-top = Top
projection-edge-right = Right
projection-edge-bottom = Bottom
projection-edge-left = Left
projection-edge-curve = Blend curve
projection-edge-gamma = Projector gamma
projection-trim = Brightness and colour, to match two projectors:
projection-brightness = Brightness
projection-red = Red
projection-green = Green
projection-blue = Blue
projection-black-lift = Black level lift
projection-export = Copy these settings (JSON)
projection-import = Paste settings (JSON)
projection-import-use = Use these settings
projection-import-problem = These settings cannot be used: { $why }
