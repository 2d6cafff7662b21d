# The stage page (www/stage.html, www/stage.js), in English: its title and the "M" overlay for
# whoever stands at the projector PC. Every message is in ../et/stage.ftl too.

page-title = Kehastus — stage
fullscreen = Fullscreen (F)
stage-starting = starting…
stage-cannot-start = The stage could not start: { $error }
stage-status = { $backend } · { $link } · drawn { $drawn }/s · received { $received }/s · { $on_stage } on stage · frame { $frame } · reconnects { $reconnects }
link-connecting = connecting to the bridge
link-connected = connected
link-lost = bridge unreachable, retrying
link-refused = refused by the bridge
