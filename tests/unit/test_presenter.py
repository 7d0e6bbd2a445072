"""The presenter's web server without ROS or a browser: state, answers, pictures, TLX."""
import json
import urllib.error
import urllib.parse
import urllib.request

import pytest

from caa_mi.presenter import PresenterServer, PresenterState
from caa_mi.stimuli_cli import main as make_stimuli
from caa_mi_sim.analysis import read_tlx_csv


@pytest.fixture
def served(tmp_path):
    make_stimuli(["--n", "2", "--out", str(tmp_path / "set")])
    forwarded = []
    state = PresenterState()
    server = PresenterServer(state, str(tmp_path / "set"),
                             lambda *a: forwarded.append(a), str(tmp_path / "tlx.csv"), port=0)
    server.start()
    yield server, state, forwarded, tmp_path
    server.stop()


def get(server, path):
    try:
        with urllib.request.urlopen(server.address.rstrip("/") + path, timeout=10) as reply:
            return reply.status, reply.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def post(server, path, data, content_type="application/json"):
    request = urllib.request.Request(server.address.rstrip("/") + path, data=data.encode(),
                                     headers={"Content-Type": content_type})
    try:
        with urllib.request.urlopen(request, timeout=10) as reply:
            return reply.status, reply.read().decode()
    except urllib.error.HTTPError as error:
        return error.code, error.read().decode()


def test_state_and_pictures(served):
    server, state, _, tmp_path = served
    assert json.loads(get(server, "/state")[1])["active"] is False
    stimulus = sorted(p.name for p in (tmp_path / "set").glob("*.png"))[0][:-4]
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
    server, state, forwarded, _ = served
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
    server, _, _, tmp_path = served
    fields = {"participant": "P03", "controller": "mi", "mental": "50", "physical": "5",
              "temporal": "20", "performance": "40", "effort": "45", "frustration": "10"}
    form = "application/x-www-form-urlencoded"
    status, body = post(server, "/tlx", urllib.parse.urlencode(dict(fields, effort="")), form)
    assert status == 400 and "every scale needs a rating" in body
    assert post(server, "/tlx", urllib.parse.urlencode(fields), form)[0] == 200
    status, body = post(server, "/tlx", urllib.parse.urlencode(fields), form)
    assert status == 409 and "already rated" in body
    (row,) = read_tlx_csv(str(tmp_path / "tlx.csv"))
    assert row["effort"] == 45.0
