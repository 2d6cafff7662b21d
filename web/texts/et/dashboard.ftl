# Operaatori juhtpaneel eesti keeles. Iga sõnum on ka failis ../en/dashboard.ftl, samade
# muutujatega (test kontrollib). Lavatehniku sõnad: vt docs/GLOSSARY.md.

## Vahelehed

tab-slots = Kohad
tab-cues = Märgid
tab-look = Pilt
tab-stage-map = Lavakaart
tab-filters = Filtrid
tab-calibration = Kalibreerimine
tab-clients = Ühendused
tab-source = Allikas ja REC

## Ülemine riba

link-connecting = Ühendan sillaga…
link-lost = Sild ei vasta ({ $reason }); proovin uuesti…
link-refused = Sild ei lubanud: { $reason }
view-only-default = see paneel näeb kõike, kuid ei saa midagi muuta
view-only = Ainult vaatamiseks: { $note }
not-saved = SALVESTAMATA: { $reason }. Etendus jookseb, aga taaskäivitus kaotaks viimased muudatused; sild proovib edasi.
recording-stopped = SALVESTUS PEATUS: { $reason }.
blackout = Pimendus
blackout-back = Too tagasi
blackout-on = PIMENDUS: ühtegi esinejat pole üheski väljundis
blackout-hint = Kõik avatarid kõigist väljunditest ära, 1 s hajutusega; puuduta uuesti, et need tagasi tuua
mode-locked = ETENDUS: seadistus lukus
mode-hold-to-unlock = Hoia avamiseks
mode-lock = Lukusta
mode-lock-hint = Lukustab kalibreerimise, filtrid, allika, väljundid, pildid, märgid ja kogud
locked-note = Etenduseks lukus: GO, Tagasi, pimendus, peitmine ja näitamine töötavad; seadistuse muutmiseks hoia üleval nuppu „Hoia avamiseks“.
language-hint = Räägi sellel tahvlil keelt { $language } (tahvel jätab selle meelde)

## Kohakaardid

slot-title = Koht { $number }
card-tracking = Jälgin
card-held = Hoitud
card-fading-out = Hajub
card-not-tracking = Ei jälgi
card-hidden = Peidetud
card-tracking-hint = esinejat nähakse ja avatar järgib teda
card-held-hint = andur kaotas esineja hetkeks: avatar hoiab oma poosi
card-fading-out-hint = esineja on läinud: avatar hajub
card-not-tracking-hint = sellel kohal pole kedagi
card-hidden-hint = avatar on lavalt peidetud (Näita avatari toob selle tagasi)
slot-tracking-id = anduri jälgimistunnus { $id }
performer-short = E{ $number }
performer-new = uus esineja
performer-none = esinejat pole
state-empty = tühi
state-entering = tuleb
state-tracked = jälgitav
state-occluded = andurile varjatud
state-leaving = lahkub
model-default = Vaikemannekeen
model-missing = { $name } (puudub)
model-broken = { $name } (vigane)
slot-model = Mudel
slot-hide = Peida avatar
slot-show = Näita avatari
slot-skeleton = Skelett
slot-pin = Hoia see esineja
slot-pin-hint = Hoia praegu sellel kohal olev esineja siin, mida jälgija ka ei teeks
slot-unpin = Lase lahti
slot-unpin-performer = Lase lahti E{ $number }
slot-pinned-hint = hoitud sellel kohal: anduri jälgimistunnus { $id }
slot-swap = Vaheta
slot-swap-with = kohaga…

## Märgid

cues-none = Märke veel pole: sea lava üles ja salvesta see allpool märgiks 1.
cue-row = { $number }  { $name }  ({ $fade_s } s)
cue-row-on-stage = { $row }  LAVAL
cue-go = GO { $number }
cue-hold-to-replace = Hoia, et asendada märk { $number }
cue-hold-to-delete = Hoia, et kustutada märk { $number }
cues-nothing-run = Midagi pole veel käivitatud
cues-on-stage = Laval: { $number } { $name }
cues-go-next = GO: { $number } { $name }
cues-go = GO
cues-go-end = GO: nimekirja lõpp
cues-back = Tagasi
cues-store-title = Salvesta laval olev pilt
cue-default-name = Märk { $number }
cues-name = Nimi
cues-fade = Hajutus
seconds = { $value } s
cues-name-invalid = Märgi nimi on 1 kuni { $max } tähte, ühel real.
cues-store-as = Salvesta märgiks { $number }

## Kogud

libraries-title = Kogud
library-title = { $title } ({ $count })
library-models = Mudelid
library-takes = Salvestised
library-sets = Dekoratsioonid
library-no-models = Mudeleid veel pole: laadi üks üles ülalt.
library-no-takes = Salvestisi veel pole: salvesta või laadi üks üles ülalt.
library-no-sets = Dekoratsioone veel pole: laadi üks üles ülalt.
library-not-used = pole kasutusel
library-used-by = kasutab { $uses }
library-new-name = Uus nimi
library-save-name = Salvesta nimi
cancel = Loobu
library-rename = Nimeta ümber { $name }
library-hold-to-delete = Hoia, et kustutada { $name }

## Pilt

background-black = Must
background-night = Öö
background-dusk = Hämarik
background-day = Päev
background-white = Valge
tint-none = Puudub
tint-warm = Soe
tint-cool = Külm
tint-red = Punane
tint-green = Roheline
tint-shade = Vari
light-stage = Lava
light-soft = Pehme
light-dramatic = Dramaatiline
outputs-title = Väljundid
outputs-new = Uus väljund
outputs-new-hint = nt kuliss
outputs-add = Lisa väljund
outputs-name-invalid = Väljundi nimi on 1 kuni { $max } väiketähte, numbrit, - või _.
outputs-address = Projektor näitab seda aadressil /?output={ $name } (main: tavaline aadress).
outputs-remove = Eemalda väljund { $name }
output-no-stage = lava pole
output-stages = { $count ->
    [one] 1 lava, { $slowest }/s
   *[other] { $count } lava, aeglaseim { $slowest }/s
}
look-framing = Kaader
framing-front = Eest
framing-wide = Lai
framing-high = Ülalt
framing-flat = Tasapinnaline
look-mirror = Peegel (tagaprojektsioon)
look-grid = Põranda ruudustik
look-shadows = Varjud
look-picture = Pilt
look-fill = Täida
look-edge-to-edge = Servast servani
look-safe-area = Turvaala { $percent } %
look-background = Taust
look-light = Valgus
look-slots-shown = Näidatud kohad
look-set = Dekoratsioon
look-no-set = Dekoratsioonita
look-triangles = { $count } kolmnurka
look-upload-set = Laadi dekoratsioon üles…
look-set-not-in-library = seda pole dekoratsioonide kogus
look-set-cannot-show = Dekoratsiooni { $name } ei saa näidata ({ $problem }); lava joonistatakse ilma selleta.
look-each-slot = Iga koha välimus
look-size = suurus { $scale }×
look-smaller = Väiksemaks { $number }
look-larger = Suuremaks { $number }
look-child = Laps
look-adult = Täiskasvanu
look-tint = Toon
look-number-over-head = Number pea kohal
look-reset = Lähtesta

## Andurisõlmed

in-use = kasutusel
on = sees
frames-per-s = { $rate } kaadrit/s
nodes-choice = Andurid (liidetud)
nodes-choice-hint = Iga anduri-arvuti, kus selle etenduse jaoks jookseb `kehastus node`, paigutatud kõnni järgi ja liidetud üheks kehaks iga esineja kohta
nodes-listening = Kuulan andurisõlmi…
nodes-keep-streams = Hoia iga anduri voog salvestisega
nodes-keep-streams-hint = Andurite (liidetud) salvestis hoiab ka kõike, mida iga sõlm saatis, et proovi saaks pärast paremat kalibreerimiskõndi uuesti liita
nodes-keep-streams-off = väljas: salvestis hoiab ainult liidetud esinejaid
nodes-none = Ühtegi andurisõlme pole veel kuulda. Käivita igal anduri-arvutil `kehastus node --name NIMI --key VÕTI` (docs/SHOW-PC.md).
nodes-lost-ago = kadunud { $seconds } s tagasi
nodes-bodies-clock = { $bodies } keha · kell { $offset_ms } ms
nodes-reference = lava mõõdetakse selle järgi
nodes-placed = paigas, ±{ $residual_mm } mm
nodes-not-placed = paigutamata: kõnni, et see paigutada
nodes-agrees = ühtib { $cm } cm piires
nodes-refused = { $count } sõnumit tagasi lükatud (pole selle etenduse võti või vigane)
nodes-refused-why = { $count } sõnumit tagasi lükatud (pole selle etenduse võti või vigane): { $why }
nodes-key = Sõlmevõti uuele anduri-arvutile
nodes-placed-against = Paigutatud sõlme „{ $name }“ järgi.
kind-webcam = veebikaamera
kind-replay = taasesitus
walk-how = Kalibreeri: üks esineja kõnnib 20 s üle ala, mida andurid näevad, teised on lavalt väljas.
walk-start = Kalibreeri: kõnd 20 s
walk-walking = kõnnib: ainult üks inimene…
walk-done = Kõnd tehtud, sõlme „{ $name }“ järgi:
walk-placed = { $name }: paigas, ±{ $residual_mm } mm { $extent_m } m ulatuses
walk-not-placed = { $name }: paigutamata: { $why }
walk-failed = kalibreerimata: { $why }

## Väljundid lava kõrval

vmc-send = Saada VMC: iga koha esineja ühele vastuvõtjale (VSeeFace, Warudo, VNyan)
vmc-rate = VMC-pakke sekundis, kõige rohkem
vmc-slot-to = Koht { $number } aadressile
osc-send = Saada OSC: kõigi esinejate liigesed ühele vastuvõtjale (TouchDesigner, Isadora, Vuo)
osc-to = Aadressile
osc-rate = OSC-kaadreid sekundis, kõige rohkem
osc-profile-ni-mate = NI mate (Vuo, Isadora)
osc-profile-flat = lame (TouchDesigner)
address-hint = aadress:{ $port }
address-wrong = IP-aadress ja port, nt { $example }
output-off = { $name }: väljas
output-packets = { $name }: { $rate } paketti/s
output-errors = { " · " }{ $count } viga
output-last-error = { " " }(viimane: { $error })
osc-in-title = Märgid sisse (OSC: QLab, TouchOSC…)
osc-in-take = Võta märke (/kehastus/slot/1/model, /kehastus/record/start…) allolevatelt masinatelt
osc-in-port = UDP-port
osc-in-port-wrong = port 1 kuni 65535
osc-in-senders = Lubatud saatjad
osc-in-senders-wrong = IP-aadressid komadega eraldatult

## Filtrid ja jälgimine

filter-live = Praegu: värin { $raw_mm } mm toorelt, { $filtered_mm } mm filtreeritult · viivitus { $lag_ms } ms
filter-live-none = Praegu: pole jälgitavat esinejat, keda mõõta
filter-title = Asukohafilter
filter-none = Puudub
filter-average = Libisev keskmine
filter-holt = Holt (Kinecti SDK)
filter-one-euro = Kohanduv (One Euro)
filter-none-note = Toored asukohad: viivitust pole, kogu anduri värin.
filter-frames-averaged = keskmistatud kaadreid
filter-smoothing = silumine
filter-correction = korrektsioon
filter-prediction = ennustus (kaadrit)
filter-jitter-radius = värina raadius (m)
filter-max-deviation = suurim kõrvalekalle (m)
filter-steadiness = rahu paigal olles (Hz): väiksem on rahulikum
filter-speed = kiirete liigutuste järgimine: suurem on väiksema viivitusega
filter-guessed = arvatud liigeste lisasilumine
filter-outlier = eira hüppeid üle (m, 0 = väljas)
track-title = Jälgimine
track-hold = Hoia ja tunne ära
track-seed = 2018. aasta reegel (peida kohe)
track-grace = hoia kadunud esinejat (s)
track-reid = tunne ära raadiuses (m)
track-fade-in = sisse hajutus (s)
track-fade-out = välja hajutus (s)

## Kalibreerimine

calibration-measured-down = Mõõdetud põrandast: andur { $height_m } m kõrgel, { $tilt_deg }° alla kallutatud, külgkalle { $roll_deg }°
calibration-measured-up = Mõõdetud põrandast: andur { $height_m } m kõrgel, { $tilt_deg }° üles kallutatud, külgkalle { $roll_deg }°
calibration-no-floor = Andur ei näe põrandat: kasutan allolevat kindlat kõrgust.
calibration-use-floor = Kõrgus ja kalle põrandast, mida andur näeb
calibration-height = Anduri kõrgus (m)
calibration-yaw = Pööre (°)
calibration-offset-x = Nihe x (vasak/parem) (m)
calibration-offset-y = Nihe y (üles) (m)
calibration-offset-z = Nihe z (publiku poole) (m)
calibration-mirror = Peegel (esinejad näevad ennast)
calibration-hold-to-reset = Hoia, et kalibreerimine lähtestada

## Allikas ja REC

waiting-for-show = Ootan etendust…
waiting-for-status = Ootan silla olekut…
source-title = Lava allikas
source-download = Laadi esineja alla: BVH (Blender, MotionBuilder) või GLB koha mudelil
source-starting = { $name }: käivitub…
source-running = { $name }: töötab · { $rate } kaadrit/s · uusim kaader { $age_ms } ms vana
source-retrying = { $name }: ei tööta, proovin uuesti (katse { $attempt }): { $reason }
source-ended = { $name }: mängiti lõpuni
source-restarts = See jooksis kokku ja avati uuesti { $count } korda.
uptime = Sild töötanud { $duration }
replay-at = { $position } / { $length }
replay-at-paused = { $position } / { $length } · pausil
replay-play = Mängi
replay-pause = Paus
replay-to-start = Tagasi algusesse
replay-position = asukoht
replay-loop = Korda
source-demo = Näidisesinejad
source-calm-demo = Rahulik näidis
source-calm-demo-hint = Kuus esinejat, kes jäävad oma kohtadele: juhtpaneeli harjutamiseks
source-takes = Salvestised salvestiste kaustas
source-no-takes = Veel pole: salvesta üks allpool või laadi üles salvestis või Kinecti salvestus.
source-replay = Esita { $name }
source-take-recording = salvestan praegu: esita see, kui salvestus on peatatud
source-take-length = { $duration } · { $frames } kaadrit
fuse-again = Liida uuesti
fuse-again-hint = Liidab uuesti, mida { $nodes } saatis, viimase kõnni leitud asukohtadega, uueks salvestiseks
fuse-again-fusing = liidan…
fuse-again-done = uuesti liidetud: { $take }, { $frames } kaadrit
fuse-again-failed = uuesti ei liidetud: { $why }
fuse-again-kept = { $count } anduri voogu hoitud
camera-rate = { $name } ({ $rate } pilti/s)
cameras-none = ühtegi pole ühendatud
cameras = Kaamerad: { $detail }
cameras-mount = Kuidas kaamerad on paigaldatud
cameras-height = kaamera kõrgus (m)
cameras-tilt = kalle alla (°)
cameras-fov = vaateväli, vertikaalne (°)
cameras-use = Kasuta kaameraid
cameras-any-slot = ükskõik milline koht
camera-rate-age = { $name }: { $rate } pilti/s, saabudes { $age_ms } ms vana
camera-rate-alone = { $name }: { $rate } pilti/s
camera-not-connected = { $name }: pole ühendatud
measure-how = Või mõõda kalle ja vaateväli: inimene seisab paigal põrandamärgil pildi keskel, näoga kaamera poole.
measure-person-height = inimese pikkus (m)
measure-distance = märgi kaugus kaamerast (m)
measure-start = Mõõda: seisa 3 s paigal
measure-measuring = mõõdan: seisa paigal…
measure-done = mõõdetud: kalle { $tilt_deg }° alla, vaateväli { $fov_deg }°
measure-failed = ei mõõdetud: { $why }
sensor-not-looked-for = pole veel otsitud
sensor-use-kinect2 = Kasuta Kinect v2
sensor-processing = töötlus
sensor-device = andur
sensor-use-this = Kasuta seda andurit

## Ühendused

clients-none-yet = Ühenduste nimekirja veel pole: sild saadab selle kord sekundis.
clients-count-only = { $count } ühendust: nimekiri on operaatori võtmega paneelidele.
client-figures = joonistab { $drawn }/s · saab { $received }/s · viivitus { $latency } · vahele jäetud { $skipped }
clients-unlisted = … ja veel { $count } (eelvaated ja muud)
door = Ühendused: { $open } / { $limit } avatud · { $refused } tagasi lükatud · { $commands_refused } käsku tagasi lükatud
role-stage = lava
role-dashboard = juhtpaneel
role-preview = eelvaade
role-camera = kaamera
role-other = muu
access-control = juhib
access-watch = ainult vaatab
clients-client = Ühendus
clients-role = Roll
clients-access = Võib
clients-drawn = Joonistab/s
clients-received = Saab/s
clients-latency = Viivitus
clients-skipped = Vahele jäetud
clients-latency-hint = Laval: ajast, mil sild anduri kaadri võttis, ekraani värskenduseni, mis seda näitab, ja lava ajastus (ennustus või viivitus). Teistel: kui vana oli uusim kaader joonistamisel.

## Salvestus ja üleslaadimine

rec-recording = REC  Salvestan { $file } ({ $duration })
rec-stop = Peata salvestus
rec-not-recording = Ei salvesta. Salvestised lähevad silla salvestiste kausta.
rec-start = Alusta salvestust
upload-models = Mudelite kogu: { $count } mudelit (.glb, .gltf, .vrm; igaüks kuni 64 MB)
upload-model = Laadi mudel üles…
upload-recordings = Esitatavad salvestused: salvestised, Kinectroni või Azure Kinecti JSON, KinectReaderi CSV, NTU RGB+D .skeleton (igaüks kuni 512 MB)
upload-recording = Laadi salvestus üles…

## Olekuriba

bar-link = Ühendus { $rate }/s
bar-connecting = Ühendan…
bar-no-link = SILLAGA ÜHENDUST POLE
bar-no-frame = { $name }: kaadrit pole { $seconds } s
bar-source = { $name } { $rate }/s
bar-starting = { $name }: käivitub
bar-failed = { $name } RIKKIS: { $reason }
bar-ended = { $name }: lõppes
bar-rec-stopped = REC PEATUS
bar-no-cue = märki veel pole
bar-cue-end = lõpp
bar-cue = Märk { $now } · järgmine { $next }
bar-blackout = PIMENDUS
bar-no-screen = { $name }: ekraani pole
bar-stage-empty = LAVA TÜHI: allikas rikkis

## Teated

refused-not-a-model = { $name } pole 3D-mudel ega stseen, mida sild kasutada saab (glTF, GLB või VRM).
refused-not-a-recording = { $name } pole salvestus, mida sild esitada saab (salvestis, Kinectroni või Azure Kinecti JSON, KinectReaderi CSV, NTU RGB+D .skeleton).
refused-not-for-library = { $name } pole fail, mida see kogu võtab.
refused-too-large = Fail on selle kogu jaoks liiga suur.
details = Üksikasjad
ok = OK

## Tagasivõtmine ja ajalugu

undo = Võta tagasi
undo-takes-back = võtab tagasi: { $what }
redo = Uuesti
history = Ajalugu
history-title = Etenduse viimased muudatused, uusim eespool
history-now = { $age } · { $what } (praegu)
history-back-here = Mine siia tagasi
history-forward-here = Mine siia edasi
age-now = just praegu
age-seconds = { $count } s tagasi
age-minutes = { $count } min tagasi
age-hours = { $count } h tagasi
age-days = { $count ->
    [one] 1 päev tagasi
   *[other] { $count } päeva tagasi
}
hold-hint = Hoia { $seconds } s: puudutus ei tee midagi

## Lavakaart

map-camera = { $name } kaamera
map-sensor = andur
map-nobody = Laval pole kedagi.
map-seen-by-none = ükski andur ei näe
map-seen-by = näeb { $sensors }
map-from-sensor = { $range_m } m andurist, { $angle_deg }° selle teljest kõrval
map-slot = Koht { $number }: { $whereabouts }
map-slot-leaving = Koht { $number }: { $whereabouts } — lahkumas jälgitavalt alalt
map-legend-nodes = Valge: iga andurisõlm, kuhu kõnd selle paigutas. Sinine: mida see näeb, tumedam seal, kus vaated kattuvad. Kollane rõngas: lahkumas.
map-legend-nodes-unplaced = Valge: iga andurisõlm, kuhu kõnd selle paigutas. Sinine: mida see näeb, tumedam seal, kus vaated kattuvad. Kollane rõngas: lahkumas. Kaardil pole neid enne, kui kõnd need paigutab: { $nodes }.
map-legend-sensor = Valge: andur. Sinine: mida see näeb (70°, 0,5–4,5 m). Kollane rõngas: lahkumas.

## Lehe üles- ja allalaadimised (www/operator.html)

page-title = Kehastus — juhtpaneel
upload-uploading = Laadin üles { $name } ({ $size_mb } MB)…
upload-replace-ask = { $uses }.

    Kas asendada { $name }?
upload-not-replaced = { $name } jäi asendamata
upload-in-models = { $name } on mudelite kogus
upload-in-takes = { $name } on salvestiste kaustas
upload-in-sets = { $name } on dekoratsioonide kogus
upload-failed = { $name } ei jõudnud sillani: kas võrk töötab? ({ $error })
download-exporting = Ekspordin { $path }…
download-done = { $name } on alla laaditud
download-failed = { $path } eksport ebaõnnestus: { $error }

## Mis muudatus oli (tagasivõtmine, ajalugu)

change-first = etendus enne esimest muudatust
change-slot-model = koht { $slot }: { $model }
change-slot-default-model = koht { $slot }: vaikeavatar
change-slot-shown = koht { $slot } näidatud
change-slot-hidden = koht { $slot } peidetud
change-slot-skeleton-on = koht { $slot }: skelett sees
change-slot-skeleton-off = koht { $slot }: skelett väljas
change-slot-look = koht { $slot }: suurus, asukoht või värv
change-filter = silumine
change-track = kohtade jagamine
change-calibration = anduri paigutus
change-source = allikas: { $source }
cameras-source = kaamerad
change-vmc = VMC-väljund
change-osc-out = OSC-väljund
change-osc-in = OSC-märgid sisse
change-output = väljund { $name }
change-output-removed = väljund { $name } eemaldatud
change-cue-stored = märk { $number } salvestatud
change-cue-deleted = märk { $number } kustutatud
change-keep-streams-on = hoia iga anduri voog: sees
change-keep-streams-off = hoia iga anduri voog: väljas
change-cameras-measured = kaamerad mõõdetud
change-nodes-walked = andurisõlmed kõnniga paigutatud
change-on-stage = märk { $number } laval
change-as-on-stage = etendus, nagu see laval oli

## The Projection tab: each output onto its projector.
tab-projection = Projektsioon
projection-pattern = Testmuster
projection-pattern-off = Väljas
projection-pattern-grid = Ruudustik
projection-pattern-circles = Ringid
projection-pattern-ramps = Üleminekud
projection-pattern-blend = Sulanduse kontroll
projection-locked = Lukus
projection-locked-note = Etenduseks lukus: pildi liigutamiseks ava lukk.
projection-raster = Projektori pilt: lohista nurgad (ja võrgu- ning maskipunktid) sinna, kuhu pilt peab jõudma.
projection-corner-top-left = Ülemine vasak nurk
projection-corner-top-right = Ülemine parem nurk
projection-corner-bottom-right = Alumine parem nurk
projection-corner-bottom-left = Alumine vasak nurk
projection-grid-point = Võrgupunkt { $number }
projection-mask-point = Mask { $mask }, punkt { $number }
projection-none-chosen = Puuduta punkti, et see valida, ja liiguta seda siin piksli kaupa.
projection-nudge = Liiguta ühe piksli võrra:
projection-left = Vasakule
projection-right = Paremale
projection-up = Üles
projection-down = Alla
projection-reset-corners = Nurgad tagasi servadesse
projection-grid = Võrgumoonutus:
projection-grid-off = Väljas
projection-grid-size = { $columns } × { $rows }
projection-add-mask = Lisa mask
projection-remove-mask = Eemalda viimane mask
projection-mask-feather = Maski pehme serv
projection-edges = Pehmed servad, kus kaks projektorit kattuvad (kui kaugele igast servast):
projection-edge-top = Üleval
projection-edge-right = Paremal
projection-edge-bottom = All
projection-edge-left = Vasakul
projection-edge-curve = Sulanduse kõver
projection-edge-gamma = Projektori gamma
projection-trim = Heledus ja värv, kahe projektori sobitamiseks:
projection-brightness = Heledus
projection-red = Punane
projection-green = Roheline
projection-blue = Sinine
projection-black-lift = Musta taseme tõste
projection-export = Kopeeri need seaded (JSON)
projection-import = Kleebi seaded (JSON)
projection-import-use = Kasuta neid seadeid
projection-import-problem = Neid seadeid ei saa kasutada: { $why }
