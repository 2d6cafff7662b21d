# Silla laused inimesele: miks käsk tagasi lükati, mis on allika nimi.
# Iga sõnum on ka failis shared/texts/en/bridge.ftl samade muutujatega (test kontrollib).

## Mis lava toidab

bridge-source-demo = näidisesinejad
bridge-source-take = salvestis { $file }
bridge-source-file = salvestus { $path }
bridge-source-kinect2 = Kinect v2
bridge-source-azure = Azure Kinect / Femto nr { $device } ({ $processing })
bridge-source-cameras = kaameralehed
bridge-source-nodes = andurid (liidetud)
bridge-source-calm-demo = rahulik näidis

## Mida sild andurist leidis

bridge-sensor-not-looked-for = veel otsimata
bridge-sensor-in-use = etenduses kasutusel
bridge-kinect2-windows-only = Kinect for Windows SDK 2.0 töötab ainult Windowsis
bridge-kinect2-not-installed = Kinect for Windows SDK 2.0 pole paigaldatud
bridge-kinect2-installed = SDK on paigaldatud (vali see, et andur avada)
bridge-kinect2-plugged-in = Kinect v2 on ühendatud
bridge-kinect2-not-answering = SDK on paigaldatud, aga ükski Kinect v2 ei vasta (ühendatud, toide sees, USB 3?)
bridge-azure-not-installed = Azure Kinecti Sensor SDK (või Orbbeci K4A ümbris) pole paigaldatud
bridge-body-tracking-unusable = Body Tracking SDK-d ei saa kasutada: { $why }
bridge-azure-no-device = SDK-d on paigaldatud, aga ükski Azure Kinect ega Femto pole ühendatud
bridge-sensors-found = { $count ->
    [one] leitud 1 andur
   *[other] leitud { $count } andurit
}

## Andurisõlmed

bridge-node-lost = andurisõlm „{ $name }“ kadus { $seconds } s tagasi
bridge-node-moved = andurisõlm „{ $name }“ erineb teistest { $cm } cm võrra: see võis nihkuda, kalibreeri uuesti

## Mis kasutab kogu faili

bridge-use-slot = koht { $number }
bridge-use-cue = märk { $number } { $name }
bridge-use-output = väljund { $name }
bridge-use-source = allikas
bridge-use-recording = käimasolev salvestus
bridge-use-fusing = uuesti liitmine

## Tagasi lükatud: kes tohib

bridge-not-allowed = see klient ei saa etendust muuta: { $why }
bridge-without-token = see ühendus tuli ilma operaatori võtmeta
bridge-locked = seadistus on etenduseks lukus: muutmiseks hoia juhtpaneelil nuppu „Hoia avamiseks“
bridge-version-changes-setup = versioonile { $id } minek muudaks seadistust, mis on etenduseks lukus: ava see enne juhtpaneelil nupuga „Hoia avamiseks“
bridge-shutting-down = sild sulgub

## Tagasi lükatud: väärtus lubatust väljas (kontrolli enda ingliskeelsed sõnad on $why-s)

bridge-invalid = { $why }
bridge-bad-model-name = { $why }
bridge-no-slot = kohta { $number } pole: kohad on 1 kuni { $count }
bridge-slot-invalid = koht { $number }: { $why }
bridge-output-invalid = väljund { $output }: { $why }
bridge-output-refused = väljund { $output }: { $why }
bridge-cannot-remove-output = { $why }
bridge-projection-locked = väljundi { $name } projektsioon on lukus: ava see enne (selle Projektsiooni vahekaardil)
bridge-swap-itself = koht { $number } ei saa iseendaga vahetuda

## Tagasi lükatud: mudelid, salvestised, dekoratsioonid

bridge-no-model = mudelit „{ $name }“ pole kogus
bridge-model-unusable = mudelit { $name } ei saa kasutada: { $why }
bridge-no-set = dekoratsioonide kogus pole dekoratsiooni „{ $name }“
bridge-set-unusable = dekoratsiooni { $name } ei saa kasutada: { $why }
bridge-no-take = salvestiste kaustas pole salvestist „{ $file }“
bridge-take-unusable = salvestist { $file } ei saa esitada: { $why }
bridge-take-being-recorded = { $file } salvestatakse praegu: seda saab esitada, kui salvestus on peatatud
bridge-file-outside-takes = salvestust väljastpoolt salvestiste kausta saab valida ainult silla käsurealt; laadi see hoopis salvestiste hulka üles
bridge-no-file = { $library ->
    [takes] salvestiste kogus pole salvestist „{ $name }“
    [sets] dekoratsioonide kogus pole dekoratsiooni „{ $name }“
   *[models] mudelite kogus pole mudelit „{ $name }“
}
bridge-file-in-use = { $doing ->
    [renamed] { $name } ei saa ümber nimetada: seda kasutab { $uses }; vali seal enne midagi muud
   *[deleted] { $name } ei saa kustutada: seda kasutab { $uses }; vali seal enne midagi muud
}
bridge-rename-extension = ümbernimetamine hoiab failitüübi: { $to } peab lõppema .{ $extension }, nagu { $from }
bridge-name-taken = { $library ->
    [takes] salvestis nimega { $name } on juba olemas
    [sets] dekoratsioon nimega { $name } on juba olemas
   *[models] mudel nimega { $name } on juba olemas
}
bridge-not-deleted = { $name } kustutamine ei õnnestunud: { $why }
bridge-not-renamed = { $name } ümbernimetamine ei õnnestunud: { $why }

## Tagasi lükatud: salvestamine ja esitus

bridge-already-recording = juba salvestan faili { $file }
bridge-not-recording = midagi ei salvestata
bridge-cannot-record = faili { $path } ei saa salvestada: { $why }
bridge-live-source = { $source } on otseallikas: esitada, peatada või kerida saab ainult salvestist

## Tagasi lükatud: kaamerad ja andurisõlmed

bridge-cameras-not-source = kaamerad ei toida lava: vali enne kaamerad
bridge-cameras-measuring = kaameraid juba mõõdetakse
bridge-nodes-not-source = andurisõlmed ei toida lava: vali enne Andurid (liidetud)
bridge-walk-under-way = kalibreerimiskõnd juba käib
bridge-take-without-nodes = { $file } ei hoidnud ühegi andurisõlme voogu: uuesti liita saab ainult salvestist, mis tehti Anduritest (liidetud) koos sõlmede voogudega
bridge-fusing-under-way = salvestist liidetakse juba uuesti

## Tagasi lükatud: märgid

bridge-no-cues = märke pole: salvesta enne üks
bridge-last-cue = märk { $number } on viimane
bridge-first-cue = enne seda märki pole ühtegi
bridge-no-cue = märki { $number } pole: märgid on 1 kuni { $count }
bridge-no-cue-named = märki nimega „{ $name }“ pole
bridge-cues-full = etendusel on kuni { $count } märki: asenda või kustuta mõni
bridge-cue-number = märki { $number } ei saa salvestada: salvesta numbriga 1 kuni { $count }
bridge-cue-cannot-run = märki { $number } ei saa käivitada: { $why }
bridge-cue-slot = märgi koht { $number }: { $why }

## Tagasi lükatud: tagasivõtmine ja etenduse versioonid

bridge-nothing-to-undo = pole midagi tagasi võtta
bridge-nothing-to-redo = pole midagi uuesti teha
bridge-version-gone = versiooni { $id } enam ei hoita
bridge-version-damaged = versioon { $id } on rikutud: { $why }
bridge-version-unreadable = versiooni { $id } ei saa lugeda: { $why }
bridge-cannot-go-back = versioonile { $id } ei saa tagasi minna: { $why }

## Tehtud, aga

bridge-not-saved = tehtud, aga SALVESTAMATA: { $why }. Taaskäivitus kaotaks selle; sild proovib edasi salvestada
bridge-failed = { $why }
