"""The presenter's HTML pages: the secondary task's full-screen page, with the script that
shows each pair, takes the answer and keeps it until the server has it, and the NASA-TLX
form (caa_mi_experiment.presenter serves them)."""
import html
import json

from caa_mi_experiment import tlx

#: The form field that carries the run's token (the answers' requests carry a header).
TOKEN_FIELD = "csrf_token"


def page(title, body, script=""):
    """A whole HTML page: ``title``, the ``body`` markup, and an optional ``script``."""
    return ("<!doctype html><html><head><meta charset='utf-8'><title>%s</title>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            "<style>%s</style></head><body>%s%s</body></html>"
            % (html.escape(title), _STYLE, body, "<script>%s</script>" % script if script else ""))


_STYLE = """
body { font-family: sans-serif; margin: 0; background: #fff; color: #111; }
#stage { height: 100vh; display: flex; flex-direction: column; align-items: center;
         justify-content: center; }
#pair { max-width: 100vw; max-height: 78vh; display: none; }
#message { font-size: 2.2em; text-align: center; padding: 1em; }
#buttons { display: none; gap: 2em; margin-top: 1em; }
#buttons button { font-size: 1.6em; padding: 0.6em 2.2em; }
#corner { position: fixed; top: 0.5em; right: 0.5em; font-size: 0.9em; color: #666; }
form { max-width: 60em; margin: 1em auto; padding: 0 1em; }
fieldset { margin: 1em 0; border: 1px solid #bbb; }
.scale { display: flex; justify-content: space-between; }
.scale label { display: flex; flex-direction: column; align-items: center; font-size: 0.75em; }
.ends { display: flex; justify-content: space-between; font-size: 0.85em; color: #444; }
.error { color: #a00; font-weight: bold; }
"""


def presenter_page(keys, token, instance):
    """The secondary task's page: ``keys`` (answer -> key), the run's ``token``, and the
    presenter's ``instance`` id (a page of an earlier run reloads itself)."""
    body = ("<div id='stage'><img id='pair' alt='mental-rotation pair'>"
            "<div id='message'>Connecting...</div><div id='buttons'>"
            "<button id='same'>Same (%s)</button><button id='mirrored'>Mirrored (%s)</button>"
            "</div></div><div id='corner'><span id='status'></span> "
            "<span id='refused' class='error'></span> "
            "<button id='fullscreen'>Full screen</button></div>"
            % (html.escape(keys["same"].upper()), html.escape(keys["mirrored"].upper())))
    return page("Secondary task", body, _PRESENTER_SCRIPT % (
        json.dumps(keys), json.dumps(token), json.dumps(instance)))


# Unsent answers live in localStorage until the server acknowledges them; answered
# questions too, so that a reload does not show a question again that was answered. Only
# what may yet succeed is sent again (no reply, 503); an answer refused (400, 403) never
# will be: it leaves the outbox, and the page says why.
_PRESENTER_SCRIPT = """
const KEYS = %s, TOKEN = %s, INSTANCE = %s;
const store = window.localStorage;
let outbox = JSON.parse(store.getItem('caa_mi_outbox') || '[]');
let answered = JSON.parse(store.getItem('caa_mi_answered') || '[]');
let shown = null, shownAt = null, sending = false;
const pair = document.getElementById('pair'), message = document.getElementById('message');
const buttons = document.getElementById('buttons'), status = document.getElementById('status');
const refused = document.getElementById('refused');
function save() {
  store.setItem('caa_mi_outbox', JSON.stringify(outbox));
  store.setItem('caa_mi_answered', JSON.stringify(answered.slice(-500)));
}
function say(text) { pair.style.display = 'none'; buttons.style.display = 'none';
                     message.style.display = 'block'; message.textContent = text; shown = null; }
function render(state) {
  // Another presenter run: this page's token is stale, and a reload brings the new one.
  if (state.instance !== INSTANCE) { location.reload(); return; }
  if (store.getItem('caa_mi_instance') !== state.instance) {
    // A new presenter run: what this page kept belongs to sessions that are over.
    outbox = []; answered = []; store.setItem('caa_mi_instance', state.instance); save();
  }
  const q = state.question;
  const key = q ? state.token + ':' + q.id : null;
  if (!state.active) { say('Attend to the robot.'); return; }
  if (!q || answered.includes(key)) { say('+'); return; }
  if (shown === key) return;
  shown = key; shownAt = null;
  pair.onload = () => requestAnimationFrame(() => {
    if (shown === key) shownAt = performance.now();
  });
  pair.onerror = () => {
    say('Picture ' + q.stimulus_id + ' is missing: tell the experimenter.'); shown = key;
  };
  pair.src = q.image;
  pair.dataset.question = q.id; pair.dataset.token = state.token;
  message.style.display = 'none'; pair.style.display = 'block'; buttons.style.display = 'flex';
}
function answer(kind) {
  if (shown === null || shownAt === null) return;
  const rt = (performance.now() - shownAt) / 1000.0;
  outbox.push({client_id: Date.now() + '-' + Math.random().toString(36).slice(2),
               token: pair.dataset.token, question_id: Number(pair.dataset.question),
               answer: kind, response_time: rt});
  answered.push(shown); save(); say('+'); flush();
}
async function flush() {
  if (sending) return;
  sending = true;
  try {
    while (outbox.length) {
      const r = await fetch('/answer', {method: 'POST', body: JSON.stringify(outbox[0]),
                                        headers: {'Content-Type': 'application/json',
                                                  'X-CSRF-Token': TOKEN}});
      if (r.status === 503) break;  // not delivered now: kept for the next try
      if (r.status !== 200) {
        const reply = await r.json().catch(() => ({}));
        refused.textContent = 'answer not counted: ' + (reply.error || 'HTTP ' + r.status);
      }
      outbox.shift(); save();
    }
  } catch (e) { } finally { sending = false; }
}
async function poll() {
  try {
    const r = await fetch('/state', {cache: 'no-store'});
    const state = await r.json();
    status.textContent = [state.link, state.active ? state.progress.answers + ' answered' : '']
      .filter(Boolean).join(' | ');
    render(state);
    flush();
  } catch (e) {
    // A pair on screen stays answerable: its answer waits in the outbox.
    status.textContent = 'connection lost: reconnecting';
    if (shown === null) say('Connection lost: reconnecting...');
  }
  setTimeout(poll, 200);
}
document.addEventListener('keydown', (e) => {
  const k = e.key.toLowerCase();
  if (k === KEYS.same) answer('same'); else if (k === KEYS.mirrored) answer('mirrored');
});
document.getElementById('same').onclick = () => answer('same');
document.getElementById('mirrored').onclick = () => answer('mirrored');
document.getElementById('fullscreen').onclick = () => document.documentElement.requestFullscreen();
poll();
"""


def tlx_page(values, error="", token=""):
    """The TLX form, filled with ``values`` (field -> text), with ``error`` above it;
    ``token`` is the run's, which the server requires with the form."""
    rows = []
    for scale, (title, question, low, high) in tlx.SCALES.items():
        chosen = str(values.get(scale, ""))
        marks = "".join(
            "<label>%d<input type='radio' name='%s' value='%d'%s%s></label>"
            % (v, scale, v, " required" if v == 0 else "", " checked" if chosen == str(v) else "")
            for v in range(0, 101, tlx.STEP))
        rows.append("<fieldset><legend><b>%s</b></legend><p>%s</p><div class='scale'>%s</div>"
                    "<div class='ends'><span>%s</span><span>%s</span></div></fieldset>"
                    % (title, html.escape(question), marks, low, high))
    options = "".join("<option value='%s'%s>%s</option>"
                      % (c, " selected" if values.get("controller") == c else "", c)
                      for c in tlx.CONDITIONS)
    body = ("<form method='post' action='/tlx'><h1>NASA Task Load Index</h1>"
            "<input type='hidden' name='%s' value='%s'>"
            "%s<p>Rate the trial you have just completed on each scale.</p>"
            "<p><label>Participant <input name='participant' required value='%s'></label> "
            "<label>Controller <select name='controller' required><option value=''></option>"
            "%s</select></label></p>%s<button type='submit' id='submit'>Submit</button></form>"
            % (TOKEN_FIELD, html.escape(token, quote=True),
               "<p class='error' id='error'>%s</p>" % html.escape(error) if error else "",
               html.escape(str(values.get("participant", "")), quote=True), options,
               "".join(rows)))
    return page("NASA-TLX", body)
