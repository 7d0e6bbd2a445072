"""The secondary task's presenter and the NASA-TLX form as a local web server (no ROS).

``/`` shows the operator the current mental-rotation pair full screen and takes the answer
by key (S same, M mirrored by default) or by touch; the browser measures the response time
from the picture appearing to the key. Between sessions the page says to attend to the
robot. Answers wait in the browser's storage until the server has them, so a reload or a
dropped connection loses none, and each carries an id so none is counted twice.
``/tlx`` is the raw NASA-TLX form; a submission is checked and appended to the TLX file.

Only this machine's own pages may use it, on loopback too: another site open in the same
browser could otherwise post answers or ratings, and a DNS-rebinding site could read the
page. Every request must name this server in its Host header (the bound address, localhost
or 127.0.0.1, with the port, or an allowed host), an Origin header must be one of those
(or an allowed origin), and every POST must carry the run's token, which only the served
pages hold, with its own content type. Requests are bounded: a body over
:data:`MAX_BODY` is refused unread, a connection gets ``timeout`` s in all, and a bounded
pool of worker threads serves them (a burst waits in the listen backlog).

The ROS node (caa_mi_experiment.ros.presenter_node) feeds :class:`PresenterState` from the
secondary_task node's topics and publishes the answers :class:`PresenterServer` receives.
"""
import hmac
import html
import json
import math
import os
import re
import secrets
import socket
import sys
import threading
import time
import traceback
import urllib.parse
import uuid
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from http.server import BaseHTTPRequestHandler, HTTPServer

from caa_mi_experiment import tlx
from caa_mi_experiment.stimuli import parse_stimulus_id

ANSWERS = ("same", "mirrored")
#: Answer ids remembered for de-duplication (far more than a session's answers).
_REMEMBERED = 4096
#: SecondaryTaskAnswer.question_id is a uint32; id 0 is the blank between questions.
MAX_QUESTION_ID = 2 ** 32 - 1
#: s: the longest response time taken (a question times out long before).
MAX_RESPONSE_TIME = 3600.0
#: Characters of an answer's client_id and session token (the page makes ~25 and 14).
MAX_ID_LENGTH = 64
#: Bytes a POST body may have (an answer or a TLX form is well under 2 KiB).
MAX_BODY = 65536
#: s a connection may take in all, from accept to the reply sent.
TIMEOUT = 10.0
#: Requests served at once; connections beyond wait in the listen backlog.
WORKERS = 16
#: Connections the kernel queues while every worker is busy (a burst of page loads).
BACKLOG = 128
#: s spent at most reading and dropping a refused body, so that its client reads the reply
#: (closing a socket with unread data resets the connection, reply and all).
_DISCARD_TIME = 2.0
#: The header that carries the run's token on an answer (the form has a field instead).
TOKEN_HEADER = "X-CSRF-Token"
_TOKEN_FIELD = "csrf_token"
_BODY_TYPES = {"/answer": "application/json", "/tlx": "application/x-www-form-urlencoded"}
_HOST = re.compile(r"[a-z0-9]([a-z0-9.-]*[a-z0-9])?(:[0-9]{1,5})?\Z")
_ORIGIN = re.compile(r"https?://[a-z0-9]([a-z0-9.-]*[a-z0-9])?(:[0-9]{1,5})?\Z")


class Unavailable(Exception):
    """Raised by the forward callback when nothing can receive an answer now (no
    secondary task connected): the page keeps the answer and sends it again."""


def _shown(value):
    """``value`` for a reason: its repr, cut short (a reason is logged and shown)."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def parse_answer(answer):
    """(client_id, token, question_id, answer, response_time) of one answer from the page,
    each checked against what SecondaryTaskAnswer can carry (question_id a uint32 other than
    0, answer same or mirrored, a finite response time in s that float32 holds) and JSON's
    own types (no "3" for 3, no true for 1); ValueError with the reason otherwise. A value
    the message cannot hold must never reach the publisher: rospy would leave it half
    written in its buffer, and the subscriber would drop the connection on it."""
    if not isinstance(answer, dict):
        raise ValueError("an answer is a JSON object")
    missing = [k for k in ("client_id", "token", "question_id", "answer", "response_time")
               if k not in answer]
    if missing:
        raise ValueError("an answer needs %s" % ", ".join(missing))
    for name in ("client_id", "token"):
        value = answer[name]
        if not (isinstance(value, str) and 0 < len(value) <= MAX_ID_LENGTH
                and value.isascii() and value.isprintable()):
            raise ValueError("%s %s: 1 to %d printable ASCII characters"
                             % (name, _shown(value), MAX_ID_LENGTH))
    question_id = answer["question_id"]
    if isinstance(question_id, bool) or not isinstance(question_id, int) \
            or not 1 <= question_id <= MAX_QUESTION_ID:
        raise ValueError("question_id %s: an integer 1 to %d" % (_shown(question_id),
                                                                 MAX_QUESTION_ID))
    kind = answer["answer"]
    if kind not in ANSWERS:
        raise ValueError("answer %s: one of %s" % (_shown(kind), ", ".join(ANSWERS)))
    response_time = answer["response_time"]
    if isinstance(response_time, bool) or not isinstance(response_time, (int, float)) \
            or not (math.isfinite(response_time) and 0.0 < response_time < MAX_RESPONSE_TIME):
        raise ValueError("response_time %s: s between 0 and %g"
                         % (_shown(response_time), MAX_RESPONSE_TIME))
    return answer["client_id"], answer["token"], question_id, kind, float(response_time)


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
        self.link = ""            # why answers cannot reach the task now; "" when they can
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

    def set_link(self, problem):
        """Why answers cannot reach the secondary task now ("": they can); the page shows it."""
        with self._lock:
            self.link = problem

    def snapshot(self):
        """The page's view of the state, as JSON-ready values."""
        with self._lock:
            question = dict(self.question) if self.question else None
            if question:
                question["image"] = "/stimulus/%s.png" % question["stimulus_id"]
            return {"active": self.active, "session": self.session, "token": self.token,
                    "instance": self.instance, "question": question,
                    "progress": dict(self.progress), "link": self.link}

    def accept(self, answer, forward):
        """Take one answer from the page: call ``forward(question_id, answer,
        response_time)`` unless it was received already or is from an earlier session, and
        return why (it is then acknowledged, not forwarded); ValueError for a malformed one
        (:func:`parse_answer`), checked before forward is called. An answer counts as
        received only once forward returned, so one whose forwarding failed (Unavailable)
        is taken again when the page resends it."""
        client_id, token, question_id, kind, response_time = parse_answer(answer)
        with self._lock:
            if client_id in self._seen:
                return "already received"
            if token != self.token:
                self._seen.append(client_id)
                return "from an earlier session"
            forward(question_id, kind, response_time)
            self._seen.append(client_id)
        return "forwarded"


def _checked(entries, pattern, what):
    """``entries`` lower-cased as a set, each matching ``pattern``; ValueError naming the
    first that does not (``what`` says what each should be)."""
    names = set()
    for entry in entries:
        name = str(entry).strip().lower().rstrip("/")
        if not pattern.match(name):
            raise ValueError("%r is not %s" % (entry, what))
        names.add(name)
    return names


class PresenterServer:
    """The web server; ``on_answer(question_id, answer, response_time)`` gets each answer
    to forward ("same" or "mirrored", s) and raises Unavailable when it cannot be delivered
    now. ``allowed_hosts`` (names or addresses, each with or without :port) and
    ``allowed_origins`` (http://host[:port]) are accepted besides this server's own
    (ValueError for a malformed one). ``log(message)`` gets one line for each request
    refused (the node throttles it)."""

    def __init__(self, state, stimuli_dir, on_answer, tlx_path, bind="127.0.0.1", port=8080,
                 keys=("s", "m"), participant="", controller="", allowed_hosts=(),
                 allowed_origins=(), timeout=TIMEOUT, workers=WORKERS,
                 log=lambda message: None):
        self.state, self.stimuli_dir, self.on_answer = state, stimuli_dir, on_answer
        self.tlx_path, self.keys = tlx_path, {"same": keys[0], "mirrored": keys[1]}
        self.tlx_defaults = {"participant": participant, "controller": controller}
        self.log = log
        extra_hosts = _checked(allowed_hosts, _HOST, "a host name or address (with :port or "
                                                     "without)")
        extra_origins = _checked(allowed_origins, _ORIGIN, "an origin, http://host[:port]")
        # Only the pages this server serves hold the token: another site cannot read them.
        self.token = secrets.token_urlsafe(24)
        self.refused = 0
        self._count_lock = threading.Lock()
        server = self

        class Handler(_Handler):
            presenter = server
        Handler.timeout = timeout  # of each read and write; the connection's deadline is below
        self.httpd = _PooledHTTPServer((bind, port), Handler, workers, timeout, log)
        host, port = self.httpd.server_address[:2]
        names = {"localhost", "127.0.0.1"} | extra_hosts
        if host != "0.0.0.0":  # every interface: which name a client uses is not known
            names |= {host, str(bind).lower()}
        hosts = set()
        for name in names:
            if ":" in name:
                hosts.add(name)
            else:
                hosts.add("%s:%d" % (name, port))
                if port == 80:  # a browser leaves the default port out
                    hosts.add(name)
        #: The Host header values accepted, and the Origin header values.
        self.hosts = frozenset(hosts)
        self.origins = frozenset({"http://" + h for h in hosts} | extra_origins)
        self.address = "http://%s:%d/" % (host, port)
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="presenter",
                                        daemon=True)

    def start(self):
        """Serve in a thread of its own."""
        self._thread.start()

    def stop(self):
        """Stop serving and close the socket."""
        self.httpd.shutdown()
        self.httpd.server_close()

    def count_refusal(self):
        """One more request refused (for the node's diagnostics)."""
        with self._count_lock:
            self.refused += 1


class _PooledHTTPServer(HTTPServer):
    """An HTTPServer that serves each connection on one of ``workers`` threads. With every
    worker busy the accept loop waits and new connections queue in the listen backlog, so
    a flood makes neither threads nor open sockets beyond the pool and the backlog.

    A connection still open ``timeout`` s after it was accepted is shut down: the socket
    timeout alone would let a client that sends a byte every few seconds hold its worker
    for good."""

    request_queue_size = BACKLOG

    def __init__(self, address, handler, workers, timeout, log):
        super().__init__(address, handler)
        self.connection_time, self.log = timeout, log
        self._pool = ThreadPoolExecutor(workers, thread_name_prefix="presenter")
        self._slots = threading.BoundedSemaphore(workers)
        # Connections being served -> deadline; the lock also keeps the deadline thread from
        # shutting down a socket that its worker is closing (its number may be reused).
        self._open = {}
        self._lock = threading.Lock()
        self._closed = threading.Event()
        threading.Thread(target=self._cut_late, name="presenter-deadlines", daemon=True).start()

    def process_request(self, request, client_address):
        self._slots.acquire()
        with self._lock:
            self._open[request] = time.monotonic() + self.connection_time
        self._pool.submit(self._serve, request, client_address)

    def _serve(self, request, client_address):
        try:
            self.finish_request(request, client_address)
        except Exception:
            self.handle_error(request, client_address)
        finally:
            with self._lock:
                del self._open[request]
                self.shutdown_request(request)
            self._slots.release()

    def _cut_late(self):
        while not self._closed.wait(min(1.0, self.connection_time / 4)):
            now = time.monotonic()
            with self._lock:
                for request, deadline in self._open.items():
                    if deadline < now:
                        try:
                            request.shutdown(socket.SHUT_RDWR)  # its worker's read returns
                        except OSError:
                            pass
                        self._open[request] = math.inf

    def handle_error(self, request, client_address):
        if isinstance(sys.exc_info()[1], OSError):
            return  # the client went away, or its connection was cut at its deadline
        self.log("request from %s failed:\n%s" % (client_address[0], traceback.format_exc()))

    def server_close(self):
        super().server_close()
        self._closed.set()
        self._pool.shutdown(wait=False)


class _Handler(BaseHTTPRequestHandler):
    presenter = None  # set per server
    server_version = "caa_mi-presenter"
    _body_unread = False  # a POST whose body is still in the socket

    def log_message(self, *args):  # the node logs what matters
        pass

    def log_error(self, format, *args):  # http.server's own refusals: bad syntax, timeouts
        self.presenter.log("request from %s: %s" % (self.client_address[0], format % args))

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

    def _refuse(self, status, reason):
        """Answer ``status`` with ``reason`` (JSON to the page's answers, a page otherwise),
        log it, and drop the rest of a body left unread."""
        p = self.presenter
        p.count_refusal()
        p.log("refused %s %s from %s (%d): %s" % (self.command, self._path(),
                                                  self.client_address[0], status, reason))
        if self._path() == "/answer":
            self._json(status, {"ok": False, "error": reason})
        else:
            self._send(status, _page("Refused", "<p class='error' id='error'>%s</p>"
                                     % html.escape(reason)))
        if self._body_unread:
            self._discard_body()

    def _discard_body(self):
        # Closing a socket with unread data resets the connection, and a client that is
        # still sending its body would lose the reply: read and drop, for a while.
        self.close_connection = True
        try:
            self.connection.shutdown(socket.SHUT_WR)
            deadline = time.monotonic() + _DISCARD_TIME
            while time.monotonic() < deadline:
                self.connection.settimeout(max(0.01, deadline - time.monotonic()))
                if not self.rfile.read1(65536):
                    break
        except OSError:
            pass

    def _path(self):
        return urllib.parse.urlsplit(self.path).path

    def _trusted(self):
        """Whether the request names this server and comes from its pages; refused (403)
        otherwise. A foreign Host is a DNS-rebinding site, a foreign Origin another site's
        page in the same browser."""
        p = self.presenter
        hosts = self.headers.get_all("Host") or []
        host = hosts[0] if len(hosts) == 1 else hosts  # none or several: never accepted
        if not isinstance(host, str) or host.strip().lower() not in p.hosts:
            self._refuse(403, "Host %s is not this server (accepted: %s; add a LAN name or "
                         "address to allowed_hosts)" % (_shown(host), ", ".join(sorted(p.hosts))))
            return False
        origin = self.headers.get("Origin")
        if origin is not None and origin.strip().lower().rstrip("/") not in p.origins:
            self._refuse(403, "Origin %s is not this server's page (add it to "
                         "allowed_origins if it should be)" % _shown(origin))
            return False
        return True

    def do_GET(self):
        if not self._trusted():
            return
        p = self.presenter
        path = self._path()
        if path == "/":
            self._send(200, _presenter_page(p.keys, p.token, p.state.instance))
        elif path == "/state":
            self._json(200, p.state.snapshot())
        elif path == "/tlx":
            self._send(200, tlx_page(dict(p.tlx_defaults), token=p.token))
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
        """The POST body as text, or None once refused: its length is checked before a
        byte of it is read."""
        lengths = self.headers.get_all("Content-Length") or []
        if self.headers.get("Transfer-Encoding") is not None or not lengths:
            self._refuse(411, "a POST needs a Content-Length (and no Transfer-Encoding)")
            return None
        text = lengths[0].strip()
        if len(set(lengths)) != 1 or not re.fullmatch(r"[0-9]{1,18}", text):
            self._refuse(400, "Content-Length %s is not a number of bytes" % _shown(
                lengths[0] if len(lengths) == 1 else lengths))
            return None
        length = int(text)
        if length > MAX_BODY:
            self._refuse(413, "a body of %d bytes: at most %d are taken" % (length, MAX_BODY))
            return None
        data = self.rfile.read(length)  # a socket timeout raises; the deadline cuts it short
        if len(data) < length:
            self.close_connection = True  # the client stopped sending: nobody reads a reply
            self.presenter.log("request from %s: the body ended after %d of %d bytes"
                               % (self.client_address[0], len(data), length))
            return None
        self._body_unread = False
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError:
            self._refuse(400, "the body is not UTF-8")
            return None

    def do_POST(self):
        self._body_unread = True
        if not self._trusted():
            return
        path = self._path()
        if path not in _BODY_TYPES:
            self._refuse(404, "nothing to post to %s" % _shown(path))
            return
        # A page of another site may send a form's or text/plain body without asking the
        # server first (no CORS preflight): only this page's own content types are taken.
        content_type = self.headers.get("Content-Type")
        if content_type is None or self.headers.get_content_type() != _BODY_TYPES[path]:
            self._refuse(403, "a POST to %s must be %s, not %s" % (
                path, _BODY_TYPES[path], _shown(content_type)))
            return
        if path == "/answer":
            self._answer()
        else:
            self._tlx()

    def _token_is(self, token):
        return hmac.compare_digest(str(token).encode("utf-8"),
                                   self.presenter.token.encode("utf-8"))

    def _answer(self):
        p = self.presenter
        if not self._token_is(self.headers.get(TOKEN_HEADER, "")):
            self._refuse(403, "no valid %s header: post answers from this run's page (reload "
                         "it)" % TOKEN_HEADER)
            return
        body = self._body()
        if body is None:
            return
        try:
            answer = json.loads(body)
        except (ValueError, RecursionError):
            self._refuse(400, "an answer is a JSON object")
            return
        try:
            reason = p.state.accept(answer, p.on_answer)
        except ValueError as error:
            self._refuse(400, str(error))
            return
        except Exception as error:  # not delivered now: the page keeps it and retries
            self._json(503, {"ok": False, "error": str(error)})
            return
        self._json(200, {"ok": True, "status": reason})

    def _tlx(self):
        p = self.presenter
        body = self._body()
        if body is None:
            return
        try:
            fields = {k: v[0] for k, v in urllib.parse.parse_qs(body, max_num_fields=50).items()}
        except ValueError as error:
            self._refuse(400, "not a TLX form: %s" % error)
            return
        if not self._token_is(fields.pop(_TOKEN_FIELD, "")):
            self._refuse(403, "this form is not from this run of the presenter: open /tlx "
                         "again and submit from there")
            return
        try:
            row = tlx.parse_submission(fields)
            tlx.append_rating(p.tlx_path, row)
        except tlx.DuplicateRating as error:
            self._send(409, tlx_page(fields, str(error), p.token))
            return
        except (tlx.TlxError, OSError) as error:
            self._send(400, tlx_page(fields, str(error), p.token))
            return
        self._send(200, _page("Saved", "<h1 id='saved'>Thank you</h1><p>Your ratings for "
                              "%s are saved.</p>" % html.escape(row["controller"])))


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


def _presenter_page(keys, token, instance):
    body = ("<div id='stage'><img id='pair' alt='mental-rotation pair'>"
            "<div id='message'>Connecting...</div><div id='buttons'>"
            "<button id='same'>Same (%s)</button><button id='mirrored'>Mirrored (%s)</button>"
            "</div></div><div id='corner'><span id='status'></span> "
            "<span id='refused' class='error'></span> "
            "<button id='fullscreen'>Full screen</button></div>"
            % (html.escape(keys["same"].upper()), html.escape(keys["mirrored"].upper())))
    return _page("Secondary task", body, _PRESENTER_SCRIPT % (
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
            % (_TOKEN_FIELD, html.escape(token, quote=True),
               "<p class='error' id='error'>%s</p>" % html.escape(error) if error else "",
               html.escape(str(values.get("participant", "")), quote=True), options,
               "".join(rows)))
    return _page("NASA-TLX", body)
