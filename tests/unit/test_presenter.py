"""The presenter's web server without ROS or a browser: state, answers, pictures, TLX;
answers checked against the message they become, requests from other sites refused, and
HTTP's edges (lengths, slow clients, bursts) met with a reply and bounded threads."""
import http.client
import io
import json
import re
import socket
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

import pytest

from caa_mi_experiment.analysis.rows import read_tlx_csv
from caa_mi_experiment.presenter import PresenterServer
from caa_mi_experiment.presenter_state import MAX_QUESTION_ID, PresenterState, Unavailable
from caa_mi_experiment.stimuli_cli import main as make_stimuli
from caa_mi_msgs.msg import SecondaryTaskAnswer

FORM = "application/x-www-form-urlencoded"
RATING = {"participant": "P03", "controller": "mi", "mental": "50", "physical": "5",
          "temporal": "20", "performance": "40", "effort": "45", "frustration": "10"}


def as_message(forwarded):
    """A forward that serializes the SecondaryTaskAnswer the node would publish (raising
    as rospy's publish would on a value the message cannot hold) and keeps the answer."""
    def forward(question_id, answer, response_time):
        msg = SecondaryTaskAnswer(question_id=question_id, answer=1 if answer == "same" else 2,
                                  response_time=response_time)
        msg.serialize(io.BytesIO())
        forwarded.append((question_id, answer, response_time))
    return forward


@pytest.fixture(scope="module")
def stimuli(tmp_path_factory):
    """A stimulus set of two pairs, made once for the module."""
    folder = tmp_path_factory.mktemp("stimuli") / "set"
    make_stimuli(["--n", "2", "--out", str(folder)])
    return folder


@pytest.fixture
def serve(tmp_path, stimuli):
    """Starts a PresenterServer on a free port (keyword arguments passed on; stopped after
    the test): returns (server, state, forwarded answers, refusals logged)."""
    servers = []

    def start(forward=None, **options):
        forwarded, logged = [], []
        state = PresenterState()
        server = PresenterServer(state, str(stimuli), forward or as_message(forwarded),
                                 str(tmp_path / "tlx.csv"), port=0, log=logged.append, **options)
        server.start()
        servers.append(server)
        return server, state, forwarded, logged
    yield start
    for server in servers:
        server.stop()


@pytest.fixture
def served(serve, tmp_path, stimuli):
    server, state, forwarded, _ = serve()
    return server, state, forwarded, tmp_path, stimuli


def get(server, path, headers=None):
    request = urllib.request.Request(server.address.rstrip("/") + path, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=10) as reply:
            return reply.status, reply.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def post(server, path, data, content_type="application/json", headers=None, token=True):
    """POST ``data`` with the run's token (as the page's answers and the form carry it)."""
    headers = dict({"Content-Type": content_type}, **(headers or {}))
    if token and content_type == FORM:
        data += "&" + urllib.parse.urlencode({"csrf_token": server.token})
    elif token:
        headers["X-CSRF-Token"] = server.token
    request = urllib.request.Request(server.address.rstrip("/") + path, data=data.encode(),
                                     headers=headers)
    try:
        with urllib.request.urlopen(request, timeout=10) as reply:
            return reply.status, reply.read().decode()
    except urllib.error.HTTPError as error:
        return error.code, error.read().decode()


def read_all(sock):
    """What the server sends on ``sock`` until it closes the connection."""
    reply = b""
    while True:
        chunk = sock.recv(65536)
        if not chunk:
            return reply
        reply += chunk


def raw(server, request):
    """Send ``request`` (bytes) on a connection of its own; the whole reply."""
    with socket.create_connection(server.httpd.server_address[:2], timeout=10) as sock:
        sock.sendall(request)
        return read_all(sock)


def status_of(reply):
    return int(reply.split(b" ", 2)[1]) if reply else None


def head(server, path, content_type, length_lines):
    """A POST's request line and headers, with ``length_lines`` for Content-Length."""
    lines = ["POST %s HTTP/1.1" % path, "Host: 127.0.0.1:%d" % server.httpd.server_address[1],
             "Content-Type: " + content_type, "X-CSRF-Token: " + server.token] + list(length_lines)
    return ("\r\n".join(lines) + "\r\n\r\n").encode()


def test_state_and_pictures(served):
    server, state, _, _, stimuli = served
    assert json.loads(get(server, "/state")[1])["active"] is False
    stimulus = sorted(p.name for p in stimuli.glob("*.png"))[0][:-4]
    state.session_started("trial")
    state.show(1, stimulus, 10.0)
    snapshot = json.loads(get(server, "/state")[1])
    assert snapshot["question"]["image"] == "/stimulus/%s.png" % stimulus
    status, body = get(server, snapshot["question"]["image"])
    assert status == 200 and body[:4] == b"\x89PNG"
    assert get(server, "/stimulus/sm-99-000-same.png")[0] == 404
    assert get(server, "/stimulus/../answers.csv")[0] == 404
    status, page = get(server, "/")
    assert status == 200 and b"id='pair'" in page and b"Attend to the robot" in page


def test_each_answer_is_forwarded_once_and_only_in_its_session(served):
    server, state, forwarded, _, _ = served
    state.session_started("trial")
    answer = {"client_id": "a1", "token": state.token, "question_id": 1, "answer": "same",
              "response_time": 1.25}
    assert post(server, "/answer", json.dumps(answer))[0] == 200
    assert post(server, "/answer", json.dumps(answer))[0] == 200  # resent after a reload
    assert forwarded == [(1, "same", 1.25)]
    state.session_started("trial")  # a new token: ids start again
    stale = dict(answer, client_id="a2")
    assert "earlier session" in post(server, "/answer", json.dumps(stale))[1]
    assert len(forwarded) == 1
    assert post(server, "/answer", json.dumps(dict(answer, answer="maybe",
                                                   client_id="a3")))[0] == 400
    assert post(server, "/answer", "not json")[0] == 400
    assert post(server, "/answer", "[1, 2]")[0] == 400
    # Another run of the presenter (a relaunch) never takes this run's tokens.
    assert PresenterState().instance != state.instance


def test_an_answer_whose_forwarding_failed_is_taken_when_resent(tmp_path):
    state, tries = PresenterState(), []

    def flaky(*answer):
        tries.append(answer)
        if len(tries) == 1:
            raise RuntimeError("publisher closed")
    state.session_started("trial")
    answer = {"client_id": "b1", "token": state.token, "question_id": 2, "answer": "mirrored",
              "response_time": 0.8}
    with pytest.raises(RuntimeError):
        state.accept(answer, flaky)
    assert state.accept(answer, flaky) == "forwarded"
    assert state.accept(answer, flaky) == "already received"
    assert len(tries) == 2


def test_the_tlx_form_posts_a_row_and_refuses_gaps_and_duplicates(served):
    server, _, _, tmp_path, _ = served
    status, body = post(server, "/tlx", urllib.parse.urlencode(dict(RATING, effort="")), FORM)
    assert status == 400 and "every scale needs a rating" in body
    assert post(server, "/tlx", urllib.parse.urlencode(RATING), FORM)[0] == 200
    status, body = post(server, "/tlx", urllib.parse.urlencode(RATING), FORM)
    assert status == 409 and "already rated" in body
    (row,) = read_tlx_csv(str(tmp_path / "tlx.csv"))
    assert row["effort"] == 45.0


def answer_json(state, name, **change):
    """Answer ``name`` as the page posts it (to question 1 unless ``change`` says otherwise)."""
    return json.dumps(dict({"client_id": name, "token": state.token, "question_id": 1,
                            "answer": "same", "response_time": 1.5}, **change))


MALFORMED = [  # (what is changed, the reason given)
    ({"question_id": 1099511627776}, "question_id 1099511627776: an integer 1 to 4294967295"),
    ({"question_id": MAX_QUESTION_ID + 1}, "question_id"),
    ({"question_id": -1}, "question_id -1"),
    ({"question_id": 0}, "question_id 0"),
    ({"question_id": "3"}, "question_id '3'"),
    ({"question_id": 2.5}, "question_id 2.5"),
    ({"question_id": True}, "question_id True"),
    ({"answer": "maybe"}, "answer 'maybe'"),
    ({"answer": 1}, "answer 1"),
    ({"response_time": float("nan")}, "response_time nan"),
    ({"response_time": float("inf")}, "response_time inf"),
    ({"response_time": 1e39}, "response_time"),  # more than a float32 holds
    ({"response_time": -0.5}, "response_time -0.5"),
    ({"response_time": "1.5"}, "response_time '1.5'"),
    ({"response_time": False}, "response_time False"),
    ({"client_id": "x" * 65}, "client_id"),
    ({"client_id": "caf\u00e9"}, "client_id"),
    ({"client_id": 7}, "client_id 7"),
    ({"token": None}, "token None"),
]


def test_a_malformed_answer_is_refused_with_the_reason_and_the_next_ones_arrive(serve):
    server, state, forwarded, logged = serve()
    state.session_started("trial")
    question_ids = []
    for k, (change, reason) in enumerate(MALFORMED):
        status, body = post(server, "/answer", answer_json(state, "bad%d" % k, **change))
        assert status == 400, (change, body)
        assert reason in json.loads(body)["error"], change
        assert reason in logged[-1] and "(400)" in logged[-1], logged
        # The answers after it are forwarded; the largest id the message holds too.
        for question_id in (k + 1, MAX_QUESTION_ID - k):
            status, body = post(server, "/answer", answer_json(
                state, "ok%d-%d" % (k, question_id), question_id=question_id))
            assert (status, json.loads(body)["status"]) == (200, "forwarded"), (change, body)
            question_ids.append(question_id)
    assert [a[0] for a in forwarded] == question_ids


def test_an_answer_missing_a_field_or_not_an_object_is_refused(served):
    server, state, forwarded, _, _ = served
    answer = json.loads(answer_json(state, "c1"))
    del answer["response_time"]
    status, body = post(server, "/answer", json.dumps(answer))
    assert status == 400 and "needs response_time" in body
    assert post(server, "/answer", "[" * 50000)[0] == 400  # too deep for json
    assert post(server, "/answer", "1")[0] == 400
    assert forwarded == []


def test_an_answer_nothing_can_receive_is_kept_by_the_page_and_taken_when_sent_again(serve):
    link = {"up": False}

    def forward(*answer):
        if not link["up"]:
            raise Unavailable("no secondary task connected yet: answers wait in this page")
        forwarded.append(answer)
    server, state, forwarded, _ = serve(forward)
    state.session_started("trial")
    state.set_link("no secondary task connected yet: answers wait in this page")
    assert "answers wait" in json.loads(get(server, "/state")[1])["link"]
    status, body = post(server, "/answer", answer_json(state, "w1"))
    assert status == 503 and "no secondary task" in json.loads(body)["error"]
    link["up"] = True
    state.set_link("")
    status, body = post(server, "/answer", answer_json(state, "w1"))
    assert (status, json.loads(body)["status"]) == (200, "forwarded")
    assert forwarded == [(1, "same", 1.5)]


def test_pages_of_other_sites_cannot_post_or_read(served):
    server, state, forwarded, tmp_path, _ = served
    state.session_started("trial")
    port = server.httpd.server_address[1]
    answer, rating = answer_json(state, "x1"), urllib.parse.urlencode(RATING)
    evil = {"Origin": "http://evil.example"}
    rebound = {"Host": "evil.example:%d" % port}
    for headers in (evil, rebound, {"Host": "127.0.0.1:%d" % (port + 1)}, {"Origin": "null"}):
        status, body = post(server, "/answer", answer, headers=headers)
        assert status == 403 and "not this server" in body, (headers, body)
        assert post(server, "/tlx", rating, FORM, headers=headers)[0] == 403
    assert get(server, "/state", rebound)[0] == 403  # a rebinding site reads nothing
    assert get(server, "/tlx", evil)[0] == 403
    # A page elsewhere can send a text/plain or form body without asking first.
    status, body = post(server, "/answer", answer, "text/plain")
    assert status == 403 and "must be application/json" in body
    assert post(server, "/tlx", rating, "text/plain")[0] == 403
    assert post(server, "/answer", answer, FORM)[0] == 403
    # And it does not know the run's token.
    status, body = post(server, "/answer", answer, token=False)
    assert status == 403 and "X-CSRF-Token" in body
    assert post(server, "/answer", answer, headers={"X-CSRF-Token": "guess"}, token=False)[0] \
        == 403
    status, body = post(server, "/tlx", rating, FORM, token=False)
    assert status == 403 and "open /tlx again" in body
    assert post(server, "/tlx", rating + "&csrf_token=guess", FORM, token=False)[0] == 403
    assert forwarded == [] and not (tmp_path / "tlx.csv").exists()
    assert server.refused >= 14
    # The pages themselves carry the token, and their own requests pass.
    assert server.token in get(server, "/")[1].decode()
    assert server.token in get(server, "/tlx")[1].decode()
    same_site = {"Origin": "http://localhost:%d" % port, "Host": "localhost:%d" % port}
    assert post(server, "/answer", answer, headers=same_site)[0] == 200
    assert post(server, "/tlx", rating, FORM, headers=same_site)[0] == 200
    assert forwarded and len(read_tlx_csv(str(tmp_path / "tlx.csv"))) == 1


def test_a_lan_bind_takes_the_hosts_and_origins_it_is_given(serve):
    server, state, forwarded, _ = serve(allowed_hosts=["Tablet.lab", "10.0.0.7:9000"],
                                        allowed_origins=["http://kiosk.lab:8000"])
    port = server.httpd.server_address[1]
    assert {"tablet.lab:%d" % port, "10.0.0.7:9000", "localhost:%d" % port} <= server.hosts
    state.session_started("trial")
    for k, headers in enumerate(({"Host": "tablet.lab:%d" % port},
                                 {"Host": "10.0.0.7:9000", "Origin": "http://10.0.0.7:9000"},
                                 {"Origin": "http://kiosk.lab:8000"})):
        assert post(server, "/answer", answer_json(state, "t%d" % k, question_id=1 + k),
                    headers=headers)[0] == 200, headers
    assert post(server, "/answer", answer_json(state, "t9", question_id=9),
                headers={"Host": "10.0.0.7:%d" % port})[0] == 403
    assert len(forwarded) == 3
    for bad in ({"allowed_hosts": ["http://tablet.lab"]}, {"allowed_hosts": ["a b"]},
                {"allowed_origins": ["kiosk.lab"]}):
        with pytest.raises(ValueError):
            serve(**bad)


@pytest.mark.parametrize("lines, status, reason", [
    (["Content-Length: -1"], 400, b"is not a number of bytes"),
    (["Content-Length: abc"], 400, b"is not a number of bytes"),
    (["Content-Length: 12", "Content-Length: 13"], 400, b"is not a number of bytes"),
    ([], 411, b"needs a Content-Length"),
    (["Transfer-Encoding: chunked"], 411, b"needs a Content-Length"),
    (["Content-Length: %d" % (10 * 2 ** 20)], 413, b"at most 65536"),
])
def test_a_body_of_no_or_a_bad_or_a_huge_length_is_refused_unread(served, lines, status,
                                                                  reason):
    server, state, forwarded, tmp_path, _ = served
    for path, content_type in (("/tlx", FORM), ("/answer", "application/json")):
        # A few bytes of body follow: the server must answer without waiting for more.
        reply = raw(server, head(server, path, content_type, lines) + b"participant=P0")
        assert status_of(reply) == status and reason in reply, reply
    assert not (tmp_path / "tlx.csv").exists() and forwarded == []


def test_a_10_mb_body_gets_its_413_reply_and_nothing_is_saved(served):
    server, _, _, tmp_path, _ = served
    body = urllib.parse.urlencode(dict(RATING, csrf_token=server.token)) + "&notes=" + \
        "x" * (10 * 2 ** 20)
    connection = http.client.HTTPConnection(*server.httpd.server_address[:2], timeout=20)
    connection.request("POST", "/tlx", body=body.encode(), headers={"Content-Type": FORM})
    reply = connection.getresponse()
    assert reply.status == 413 and b"at most 65536" in reply.read()
    connection.close()
    assert not (tmp_path / "tlx.csv").exists()
    assert post(server, "/tlx", urllib.parse.urlencode(RATING), FORM)[0] == 200


def test_a_slow_client_is_cut_off_and_does_not_hold_the_server(serve):
    server = serve(timeout=0.5, workers=1)[0]
    address = server.httpd.server_address[:2]
    silent = socket.create_connection(address, timeout=10)
    silent.sendall(b"GET /state HTTP/1.1\r\n")  # and nothing more
    started = time.monotonic()
    assert silent.recv(100) == b""  # closed without a reply
    assert time.monotonic() - started < 5.0
    silent.close()

    # One that sends a byte well within the socket timeout, for ever, is cut too.
    dribbler = socket.create_connection(address, timeout=10)

    def dribble():
        try:
            for byte in b"GET /state HTTP/1.1\r\nX-Slow: " + b"a" * 200:
                dribbler.send(bytes([byte]))
                time.sleep(0.1)
        except OSError:  # cut off
            pass
    threading.Thread(target=dribble, daemon=True).start()
    started = time.monotonic()
    try:
        assert dribbler.recv(100) == b""
    except ConnectionResetError:
        pass
    assert time.monotonic() - started < 5.0
    dribbler.close()
    # The only worker is free again.
    assert get(server, "/state")[0] == 200


def test_a_burst_of_50_connections_is_answered_by_a_bounded_pool(serve):
    server, _, _, _ = serve(workers=4)
    address = server.httpd.server_address[:2]
    base = {t.ident for t in threading.enumerate()}
    connections = [socket.create_connection(address, timeout=20) for _ in range(50)]
    request = ("GET /state HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n" % address[1]).encode()
    for connection in connections:
        connection.sendall(request)  # the blank line that ends it comes later
    time.sleep(0.5)
    serving = [t for t in threading.enumerate() if t.ident not in base]
    assert len(serving) <= 4, [t.name for t in serving]
    for connection in connections:
        connection.sendall(b"\r\n")
    replies = []
    for connection in connections:
        replies.append(status_of(read_all(connection)))
        connection.close()
    assert replies == [200] * 50


def test_the_pages_carry_the_token_and_the_form_keeps_it_after_a_refusal(served):
    server = served[0]
    page = get(server, "/tlx")[1].decode()
    assert re.search(r"name='csrf_token' value='%s'" % re.escape(server.token), page)
    status, body = post(server, "/tlx", urllib.parse.urlencode(dict(RATING, effort="")), FORM)
    assert status == 400 and server.token in body  # corrected and sent again from there
