"""The secondary task's presenter and the NASA-TLX form as a local web server (no ROS).

``/`` shows the operator the current mental-rotation pair full screen and takes the answer
by key (S same, M mirrored by default) or by touch; the browser measures the response time
from the picture appearing to the key. Between sessions the page says to attend to the
robot. Answers wait in the browser's storage until the server has them, so a reload or a
dropped connection loses none, and each carries an id so none is counted twice.
``/tlx`` is the raw NASA-TLX form; a submission is checked and appended to the TLX file.

The ROS node (caa_mi.ros.presenter_node) feeds :class:`PresenterState` from the
secondary_task node's topics and publishes the answers :class:`PresenterServer` receives.
"""
import html
import json
import os
import threading
import urllib.parse
import uuid
from collections import deque
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from caa_mi import tlx
from caa_mi.stimuli import parse_stimulus_id

ANSWERS = ("same", "mirrored")
#: Answer ids remembered for de-duplication (far more than a session's answers).
_REMEMBERED = 4096


class PresenterState:
    """What the page shows, shared between the ROS callbacks and the web server's threads."""

    def __init__(self):
        self._lock = threading.Lock()
        self.active = False
        self.session = ""
        # Question ids restart in each session, and a page's storage outlives this process:
        # a token names the session in this server's run, so an old answer never counts.
        self.instance = uuid.uuid4().hex[:12]
        self._sessions = 0
        self.token = "%s:0" % self.instance
        self.question = None      # {"id", "stimulus_id", "timeout"} or None
        self.progress = {"answers": 0, "correct": 0, "missed": 0}
        self._seen = deque(maxlen=_REMEMBERED)

    def session_started(self, session):
        """A session began: question ids start again."""
        with self._lock:
            self.active, self.session = True, session
            self._sessions += 1
            self.token = "%s:%d" % (self.instance, self._sessions)
            self.progress = {"answers": 0, "correct": 0, "missed": 0}

    def session_ended(self):
        """The session ended: the page asks the operator to attend to the robot."""
        with self._lock:
            self.active, self.question = False, None

    def counts(self, answers, correct, missed):
        """The session's counts so far (from the task's events)."""
        with self._lock:
            self.progress = {"answers": answers, "correct": correct, "missed": missed}

    def show(self, question_id, stimulus_id, timeout):
        """The current question (id 0: none, the blank between questions)."""
        with self._lock:
            self.question = None if question_id == 0 else {
                "id": question_id, "stimulus_id": stimulus_id, "timeout": timeout}

    def snapshot(self):
        """The page's view of the state, as JSON-ready values."""
        with self._lock:
            question = dict(self.question) if self.question else None
            if question:
                question["image"] = "/stimulus/%s.png" % question["stimulus_id"]
            return {"active": self.active, "session": self.session, "token": self.token,
                    "instance": self.instance, "question": question,
                    "progress": dict(self.progress)}

    def accept(self, answer, forward):
        """Take one answer from the page: call ``forward(question_id, answer,
        response_time)`` unless it was received already or is from an earlier session, and
        return why (it is then acknowledged, not forwarded); ValueError for a malformed one.
        An answer counts as received only once forward returned, so one whose forwarding
        failed is taken again when the page resends it."""
        try:
            client_id, token = str(answer["client_id"]), str(answer["token"])
            question_id = int(answer["question_id"])
            kind = answer["answer"]
            response_time = float(answer["response_time"])
        except (KeyError, TypeError, ValueError):
            raise ValueError("an answer needs client_id, token, question_id, answer and "
                             "response_time") from None
        if kind not in ANSWERS or not 0.0 < response_time < 3600.0:
            raise ValueError("answer %r with response time %r" % (kind, response_time))
        with self._lock:
            if client_id in self._seen:
                return "already received"
            if token != self.token:
                self._seen.append(client_id)
                return "from an earlier session"
            forward(question_id, kind, response_time)
            self._seen.append(client_id)
        return "forwarded"


class PresenterServer:
    """The web server; ``on_answer(question_id, answer, response_time)`` gets each answer
    to forward ("same" or "mirrored", s)."""

    def __init__(self, state, stimuli_dir, on_answer, tlx_path, bind="127.0.0.1", port=8080,
                 keys=("s", "m"), participant="", controller=""):
        self.state, self.stimuli_dir, self.on_answer = state, stimuli_dir, on_answer
        self.tlx_path, self.keys = tlx_path, {"same": keys[0], "mirrored": keys[1]}
        self.tlx_defaults = {"participant": participant, "controller": controller}
        server = self

        class Handler(_Handler):
            presenter = server
        self.httpd = ThreadingHTTPServer((bind, port), Handler)
        self.httpd.daemon_threads = True
        self.address = "http://%s:%d/" % self.httpd.server_address[:2]
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="presenter",
                                        daemon=True)

    def start(self):
        """Serve in a thread of its own."""
        self._thread.start()

    def stop(self):
        """Stop serving and close the socket."""
        self.httpd.shutdown()
        self.httpd.server_close()


class _Handler(BaseHTTPRequestHandler):
    presenter = None  # set per server
    server_version = "caa_mi-presenter"

    def log_message(self, *args):  # the node logs what matters
        pass

    def _send(self, status, body, content_type="text/html; charset=utf-8"):
        data = body if isinstance(body, bytes) else body.encode("utf-8")
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(data)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(data)

    def _json(self, status, value):
        self._send(status, json.dumps(value), "application/json")

    def do_GET(self):
        p = self.presenter
        path = urllib.parse.urlsplit(self.path).path
        if path == "/":
            self._send(200, _presenter_page(p.keys))
        elif path == "/state":
            self._json(200, p.state.snapshot())
        elif path == "/tlx":
            self._send(200, tlx_page(dict(p.tlx_defaults)))
        elif path.startswith("/stimulus/") and path.endswith(".png"):
            self._picture(path[len("/stimulus/"):-len(".png")])
        else:
            self._send(404, "<p>Nothing here: the presenter is at / and the TLX form at /tlx.")

    def _picture(self, stimulus):
        try:
            parse_stimulus_id(stimulus)  # only a stimulus id names a file, never a path
        except ValueError as error:
            self._send(404, str(error), "text/plain; charset=utf-8")
            return
        try:
            with open(os.path.join(self.presenter.stimuli_dir, stimulus + ".png"), "rb") as f:
                data = f.read()
        except OSError:
            self._send(404, "stimulus %s is not in %s" % (stimulus, self.presenter.stimuli_dir),
                       "text/plain; charset=utf-8")
            return
        self._send(200, data, "image/png")

    def _body(self):
        length = int(self.headers.get("Content-Length") or 0)
        return self.rfile.read(min(length, 65536)).decode("utf-8", "replace")

    def do_POST(self):
        p = self.presenter
        path = urllib.parse.urlsplit(self.path).path
        if path == "/answer":
            try:
                answer = json.loads(self._body())
                if not isinstance(answer, dict):
                    raise ValueError("an answer is a JSON object")
                reason = p.state.accept(answer, p.on_answer)
            except ValueError as error:
                self._json(400, {"ok": False, "error": str(error)})
                return
            except Exception as error:  # forwarding failed: the page keeps it and retries
                self._json(503, {"ok": False, "error": str(error)})
                return
            self._json(200, {"ok": True, "status": reason})
        elif path == "/tlx":
            fields = {k: v[0] for k, v in urllib.parse.parse_qs(self._body()).items()}
            try:
                row = tlx.parse_submission(fields)
                tlx.append_rating(p.tlx_path, row)
            except tlx.DuplicateRating as error:
                self._send(409, tlx_page(fields, str(error)))
                return
            except (tlx.TlxError, OSError) as error:
                self._send(400, tlx_page(fields, str(error)))
                return
            self._send(200, _page("Saved", "<h1 id='saved'>Thank you</h1><p>Your ratings for "
                                  "%s are saved.</p>" % html.escape(row["controller"])))
        else:
            self._send(404, "<p>Nothing to post here.")


def _page(title, body, script=""):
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


def _presenter_page(keys):
    body = ("<div id='stage'><img id='pair' alt='mental-rotation pair'>"
            "<div id='message'>Connecting...</div><div id='buttons'>"
            "<button id='same'>Same (%s)</button><button id='mirrored'>Mirrored (%s)</button>"
            "</div></div><div id='corner'><span id='status'></span> "
            "<button id='fullscreen'>Full screen</button></div>"
            % (html.escape(keys["same"].upper()), html.escape(keys["mirrored"].upper())))
    return _page("Secondary task", body, _PRESENTER_SCRIPT % json.dumps(keys))


# Unsent answers live in localStorage until the server acknowledges them; answered
# questions too, so that a reload does not show a question again that was answered.
_PRESENTER_SCRIPT = """
const KEYS = %s;
const store = window.localStorage;
let outbox = JSON.parse(store.getItem('caa_mi_outbox') || '[]');
let answered = JSON.parse(store.getItem('caa_mi_answered') || '[]');
let shown = null, shownAt = null, sending = false;
const pair = document.getElementById('pair'), message = document.getElementById('message');
const buttons = document.getElementById('buttons'), status = document.getElementById('status');
function save() {
  store.setItem('caa_mi_outbox', JSON.stringify(outbox));
  store.setItem('caa_mi_answered', JSON.stringify(answered.slice(-500)));
}
function say(text) { pair.style.display = 'none'; buttons.style.display = 'none';
                     message.style.display = 'block'; message.textContent = text; shown = null; }
function render(state) {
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
                                        headers: {'Content-Type': 'application/json'}});
      if (r.status !== 200 && r.status !== 400) break;  // keep it for the next try
      outbox.shift(); save();
    }
  } catch (e) { } finally { sending = false; }
}
async function poll() {
  try {
    const r = await fetch('/state', {cache: 'no-store'});
    const state = await r.json();
    status.textContent = state.active ? state.progress.answers + ' answered' : '';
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


def tlx_page(values, error=""):
    """The TLX form, filled with ``values`` (field -> text), with ``error`` above it."""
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
                      for c in tlx.CONTROLLERS)
    body = ("<form method='post' action='/tlx'><h1>NASA Task Load Index</h1>"
            "%s<p>Rate the trial you have just completed on each scale.</p>"
            "<p><label>Participant <input name='participant' required value='%s'></label> "
            "<label>Controller <select name='controller' required><option value=''></option>"
            "%s</select></label></p>%s<button type='submit' id='submit'>Submit</button></form>"
            % ("<p class='error' id='error'>%s</p>" % html.escape(error) if error else "",
               html.escape(str(values.get("participant", "")), quote=True), options,
               "".join(rows)))
    return _page("NASA-TLX", body)
