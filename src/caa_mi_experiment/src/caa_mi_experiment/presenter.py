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

The ROS node (caa_mi_experiment.ros.presenter_node) feeds a PresenterState
(caa_mi_experiment.presenter_state) from the secondary_task node's topics and publishes
the answers :class:`PresenterServer` receives; caa_mi_experiment.presenter_pages writes
the pages.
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
from concurrent.futures import ThreadPoolExecutor
from http.server import BaseHTTPRequestHandler, HTTPServer

from caa_mi_experiment import tlx
from caa_mi_experiment.presenter_state import shown
from caa_mi_experiment.presenter_pages import TOKEN_FIELD, page, presenter_page, tlx_page
from caa_mi_experiment.stimuli import parse_stimulus_id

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
_BODY_TYPES = {"/answer": "application/json", "/tlx": "application/x-www-form-urlencoded"}
_HOST = re.compile(r"[a-z0-9]([a-z0-9.-]*[a-z0-9])?(:[0-9]{1,5})?\Z")
_ORIGIN = re.compile(r"https?://[a-z0-9]([a-z0-9.-]*[a-z0-9])?(:[0-9]{1,5})?\Z")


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
    to forward ("same" or "mirrored", s) and raises presenter_state.Unavailable when it
    cannot be delivered now. ``allowed_hosts`` (names or addresses, each with or without :port) and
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
            self._send(status, page("Refused", "<p class='error' id='error'>%s</p>"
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
                         "address to allowed_hosts)" % (shown(host), ", ".join(sorted(p.hosts))))
            return False
        origin = self.headers.get("Origin")
        if origin is not None and origin.strip().lower().rstrip("/") not in p.origins:
            self._refuse(403, "Origin %s is not this server's page (add it to "
                         "allowed_origins if it should be)" % shown(origin))
            return False
        return True

    def do_GET(self):
        if not self._trusted():
            return
        p = self.presenter
        path = self._path()
        if path == "/":
            self._send(200, presenter_page(p.keys, p.token, p.state.instance))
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
            self._refuse(400, "Content-Length %s is not a number of bytes" % shown(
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
            self._refuse(404, "nothing to post to %s" % shown(path))
            return
        # A page of another site may send a form's or text/plain body without asking the
        # server first (no CORS preflight): only this page's own content types are taken.
        content_type = self.headers.get("Content-Type")
        if content_type is None or self.headers.get_content_type() != _BODY_TYPES[path]:
            self._refuse(403, "a POST to %s must be %s, not %s" % (
                path, _BODY_TYPES[path], shown(content_type)))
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
        if not self._token_is(fields.pop(TOKEN_FIELD, "")):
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
        self._send(200, page("Saved", "<h1 id='saved'>Thank you</h1><p>Your ratings for "
                              "%s are saved.</p>" % html.escape(row["controller"])))
