# The bridge's sentences for a person: why a command was refused, what a source is called.
# Each page says them in its operator's language; logs, the HTTP API and OSC say this English.
# Every message is in shared/texts/et/bridge.ftl too, with the same variables (a test checks).

## What feeds the stage

bridge-source-demo = demo performers
bridge-source-take = take { $file }
bridge-source-file = recording { $path }
bridge-source-kinect2 = Kinect v2
bridge-source-azure = Azure Kinect / Femto #{ $device } ({ $processing })
bridge-source-cameras = camera pages
bridge-source-nodes = sensors (fused)
bridge-source-calm-demo = calm demo

## What the bridge found of a sensor

bridge-sensor-not-looked-for = not looked for yet
bridge-sensor-in-use = in use by the show
bridge-kinect2-windows-only = the Kinect for Windows SDK 2.0 runs only on Windows
bridge-kinect2-not-installed = the Kinect for Windows SDK 2.0 is not installed
bridge-kinect2-installed = the SDK is installed (choose it to open the sensor)
bridge-kinect2-plugged-in = a Kinect v2 is plugged in
bridge-kinect2-not-answering = the SDK is installed, but no Kinect v2 answers (plugged in, powered, USB 3?)
bridge-azure-not-installed = the Azure Kinect Sensor SDK (or Orbbec's K4A wrapper) is not installed
bridge-body-tracking-unusable = the Body Tracking SDK cannot be used: { $why }
bridge-azure-no-device = the SDKs are installed, but no Azure Kinect or Femto is plugged in
bridge-sensors-found = { $count ->
    [one] 1 sensor found
   *[other] { $count } sensors found
}

## Sensor nodes

bridge-node-lost = sensor node "{ $name }" lost { $seconds } s ago
bridge-node-moved = sensor node "{ $name }" disagrees with the others by { $cm } cm: it may have moved, recalibrate

## What uses a library file

bridge-use-slot = slot { $number }
bridge-use-cue = cue { $number } { $name }
bridge-use-output = output { $name }
bridge-use-source = the source
bridge-use-recording = the recording under way
bridge-use-fusing = fusing again

## Refused: who may

bridge-not-allowed = this client cannot change the show: { $why }
bridge-without-token = it connected without the operator token
bridge-locked = the setup is locked for the show: unlock it on the dashboard (rehearsal mode) to change it
bridge-version-changes-setup = going to version { $id } would change the setup, which is locked for the show: unlock it on the dashboard first
bridge-shutting-down = the bridge is shutting down

## Refused: a value out of range (a check's own English words are in $why)

bridge-invalid = { $why }
bridge-bad-model-name = { $why }
bridge-no-slot = there is no slot { $number }: slots are 1 to { $count }
bridge-slot-invalid = slot { $number }: { $why }
bridge-output-invalid = output { $output }: { $why }
bridge-output-refused = output { $output }: { $why }
bridge-cannot-remove-output = { $why }
bridge-projection-locked = the projection of output { $name } is locked: unlock it first (on its Projection tab)
bridge-swap-itself = slot { $number } cannot swap with itself

## Refused: models, takes, sets

bridge-no-model = there is no model "{ $name }" in the library
bridge-model-unusable = { $name } cannot be used: { $why }
bridge-no-set = there is no set "{ $name }" in the sets library
bridge-set-unusable = the set { $name } cannot be used: { $why }
bridge-no-take = there is no take "{ $file }" in the takes folder
bridge-take-unusable = { $file } cannot be replayed: { $why }
bridge-take-being-recorded = { $file } is being recorded: it can be replayed once the recording stops
bridge-file-outside-takes = a recording outside the takes folder can be chosen only on the bridge's command line; upload it to the takes instead
bridge-no-file = { $library ->
    [takes] there is no take "{ $name }" in the takes library
    [sets] there is no set "{ $name }" in the sets library
   *[models] there is no model "{ $name }" in the models library
}
bridge-file-in-use = { $doing ->
    [renamed] { $name } cannot be renamed: { $uses } uses it; choose another there first
   *[deleted] { $name } cannot be deleted: { $uses } uses it; choose another there first
}
bridge-rename-extension = a rename keeps the kind of file: { $to } must end in .{ $extension } as { $from } does
bridge-name-taken = { $library ->
    [takes] there is a take named { $name } already
    [sets] there is a set named { $name } already
   *[models] there is a model named { $name } already
}
bridge-not-deleted = { $name } could not be deleted: { $why }
bridge-not-renamed = { $name } could not be renamed: { $why }

## Refused: recording and replay

bridge-already-recording = already recording to { $file }
bridge-not-recording = nothing is being recorded
bridge-cannot-record = cannot record to { $path }: { $why }
bridge-live-source = { $source } is live: only a replay can be played, paused or moved

## Refused: cameras and sensor nodes

bridge-cameras-not-source = the cameras do not feed the stage: use the cameras first
bridge-cameras-measuring = the cameras are being measured already
bridge-nodes-not-source = the sensor nodes do not feed the stage: choose Sensors (fused) first
bridge-walk-under-way = a calibration walk is under way already
bridge-take-without-nodes = { $file } kept no sensor node's stream: only a take recorded from Sensors (fused) with the nodes' streams kept can be fused again
bridge-fusing-under-way = a take is being fused again already

## Refused: cues

bridge-no-cues = there are no cues: store one first
bridge-last-cue = cue { $number } is the last one
bridge-first-cue = there is no cue before this one
bridge-no-cue = there is no cue { $number }: cues are 1 to { $count }
bridge-no-cue-named = there is no cue named "{ $name }"
bridge-cues-full = a show holds at most { $count } cues: replace or delete one
bridge-cue-number = cue { $number } cannot be stored: store as 1 to { $count }
bridge-cue-cannot-run = cue { $number } cannot run: { $why }
bridge-cue-slot = slot { $number } of the cue: { $why }

## Refused: undo and the show's versions

bridge-nothing-to-undo = there is nothing to undo
bridge-nothing-to-redo = there is nothing to redo
bridge-version-gone = version { $id } is no longer kept
bridge-version-damaged = version { $id } is damaged: { $why }
bridge-version-unreadable = version { $id } cannot be read: { $why }
bridge-cannot-go-back = cannot go back to version { $id }: { $why }

## Done, but

bridge-not-saved = done, but NOT SAVED: { $why }. A restart now would lose it; the bridge keeps trying to save
bridge-failed = { $why }
