"""The presenter and the NASA-TLX form in a real browser (Debian's headless Chromium driven
by Selenium), as an operator and an experimenter use them: the secondary_task node draws
from a stimulus set, the presenter shows its pairs, a malformed answer in the page's outbox
is refused with its reason shown and holds up none after it, three are answered by key (one
of them while the connection is down, then the page reloaded), and the answers with their
correctness reach secondary_task/events; the TLX form refuses a missing scale in the page
and appends the row analyze reads to a TLX file that a spreadsheet saved with a BOM. A
page of another origin in the same browser cannot post an answer or a rating. When the
secondary task goes away the page says so and keeps the answers given meanwhile."""
import http.server
import shutil
import subprocess
import threading
import time

import pytest
from processes import Process, own_master, wait_until

from caa_mi.own_master import free_port
from caa_mi_experiment import tlx
from caa_mi_experiment.analysis.rows import read_tlx_csv
from caa_mi_experiment.stimuli_cli import main as make_stimuli

webdriver = pytest.importorskip("selenium.webdriver", reason="selenium: run scripts/setup.sh")
from selenium.webdriver.common.by import By  # noqa: E402


def browser():
    if not (shutil.which("chromium") and shutil.which("chromedriver")):
        pytest.skip("Debian's chromium and chromium-driver are not installed: run scripts/setup.sh")
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1280,800"):
        options.add_argument(flag)
    service = webdriver.ChromeService(executable_path=shutil.which("chromedriver"))
    return webdriver.Chrome(options=options, service=service)


def events(echo):
    """SecondaryTaskEvents printed by ``rostopic echo -p``: a dict per line."""
    lines = [line for line in list(echo.lines) if line]
    if not lines or not lines[0].startswith("%time"):
        return []
    names = [n.replace("field.", "") for n in lines[0].lstrip("%").split(",")]
    return [dict(zip(names, line.split(","))) for line in lines[1:]
            if len(line.split(",")) == len(names)]


def shown_question(driver, after=0):
    """(question id, stimulus picture URL) once the page shows a question past ``after``."""
    def showing():
        pair = driver.find_element(By.ID, "pair")
        if pair.is_displayed() and int(pair.get_attribute("data-question") or 0) > after \
                and driver.execute_script("return arguments[0].complete", pair):
            return int(pair.get_attribute("data-question")), pair.get_attribute("src")
        return None
    return wait_until(showing, 30, "a question on the page")


def other_site(page):
    """An HTTP server on a free loopback port serving ``page`` at /, in a thread; stop it
    with shutdown()."""
    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            data = page.encode()
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

        def log_message(self, *args):
            pass
    server = http.server.HTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


# A page elsewhere that posts what the presenter's own pages post, without their token:
# an answer as a "simple" request (no CORS preflight), and a rating by a form.
ATTACK = """<!doctype html><html><body>
<form id='rate' method='post' action='%(target)stlx'>%(fields)s</form>
<script>
fetch('%(target)sanswer', {method: 'POST', mode: 'no-cors', headers: {'Content-Type':
  'text/plain'}, body: JSON.stringify({client_id: 'evil-1', token: %(token)s,
  question_id: %(question)d, answer: 'same', response_time: 1.0})})
  .catch(() => null).then(() => document.getElementById('rate').submit());
</script></body></html>"""


@pytest.fixture
def driver():
    """Headless Chromium, closed after the test."""
    chromium = browser()
    yield chromium
    chromium.quit()


def test_presenter_and_tlx_form_in_chromium(tmp_path, driver):
    stimuli = str(tmp_path / "stimuli")
    make_stimuli(["--n", "8", "--seed", "2", "--out", stimuli])
    tlx_file = str(tmp_path / "tlx.csv")
    header = ",".join(tlx.COLUMNS) + "\n"
    with open(tlx_file, "w", encoding="utf-8", newline="") as stream:
        stream.write("\ufeff" + header)  # as a spreadsheet saves CSV as UTF-8
    web_port = free_port()
    with own_master(str(tmp_path)) as (env, started):
        task = Process(["rosrun", "caa_mi_experiment", "secondary_task", "_stimuli:=" + stimuli,
                        "_duration:=300", "_question_timeout:=60", "_seed:=3",
                        "_inter_question_interval:=0.5"], env)
        started.append(task)
        presenter = Process(["rosrun", "caa_mi_experiment", "secondary_task_presenter",
                             "_stimuli:=" + stimuli, "_port:=%d" % web_port,
                             "_tlx_file:=" + tlx_file, "_participant:=P07",
                             "_controller:=caa_mi"], env)
        started.append(presenter)
        presenter.wait_for(lambda: "presenter at" in presenter.text(), 60, "no presenter")
        echo = Process(["rostopic", "echo", "-p", "/secondary_task/events"], env)
        started.append(echo)
        url = "http://127.0.0.1:%d/" % web_port
        driver.get(url)
        wait_until(lambda: "Attend to the robot" in driver.find_element(By.ID, "message").text,
                   20, "the page between sessions")

        subprocess.run(["rosservice", "call", "--wait", "/secondary_task/start_session"], env=env,
                       check=True, capture_output=True, timeout=30)
        given, question = [], 0
        for k in range(3):
            question, src = shown_question(driver, question)
            if k == 0:
                # An answer the message cannot hold, first in the outbox: refused with the
                # reason shown, dropped, and the answers after it go through.
                driver.execute_script(
                    "outbox.push({client_id: 'bad-1', token: pair.dataset.token, "
                    "question_id: 1099511627776, answer: 'same', response_time: 1.0});"
                    "save(); flush();")
                wait_until(lambda: "question_id 1099511627776" in
                           driver.find_element(By.ID, "refused").text, 20,
                           "the refused answer's reason on the page")
                assert driver.execute_script("return outbox.length") == 0
                session_token = driver.execute_script("return pair.dataset.token")
                screenshot = str(tmp_path / "pair.png")
                driver.save_screenshot(screenshot)
                import matplotlib.image
                pixels = matplotlib.image.imread(screenshot)[..., :3].mean(axis=2)
                assert (pixels < 0.6).mean() > 0.01, "the screenshot shows no figures"
            right = "mirrored" if "-mirrored.png" in src else "same"
            answer = right if k != 1 else ("same" if right == "mirrored" else "mirrored")
            if k == 2:  # the connection drops; the answer waits in the page; reload
                driver.set_network_conditions(offline=True, latency=0,
                                              download_throughput=1, upload_throughput=1)
                # The page has seen the connection drop; the pair must stay answerable.
                wait_until(lambda: "connection lost" in
                           driver.find_element(By.ID, "status").text, 10, "the page offline")
            driver.find_element(By.TAG_NAME, "body").send_keys("s" if answer == "same" else "m")
            given.append(answer == right)
            if k == 2:
                time.sleep(1.0)
                assert len([e for e in events(echo) if e["type"] == "3"]) == 2, \
                    "an answer got through an offline connection"
                driver.delete_network_conditions()
                driver.refresh()
        answers = wait_until(lambda: [e for e in events(echo) if e["type"] == "3"] if
                             len([e for e in events(echo) if e["type"] == "3"]) >= 3 else None,
                             30, "three answers on secondary_task/events")
        assert [a["correct"] == "1" for a in answers] == given, answers
        assert all(0.0 < float(a["response_time"]) < 60.0 for a in answers)
        time.sleep(1.0)
        assert len([e for e in events(echo) if e["type"] == "3"]) == 3, "an answer counted twice"

        driver.get(url + "tlx")
        assert driver.find_element(By.NAME, "participant").get_attribute("value") == "P07"
        ratings = {"mental": 55, "physical": 10, "temporal": 40, "performance": 30,
                   "effort": 50, "frustration": 35}
        for scale, value in list(ratings.items())[:-1]:
            driver.find_element(By.CSS_SELECTOR, "input[name=%s][value='%d']"
                                % (scale, value)).click()
        driver.find_element(By.ID, "submit").click()
        missing = driver.find_element(By.CSS_SELECTOR, "input[name=frustration][value='0']")
        assert missing.get_attribute("validationMessage"), "the page sent a form with a gap"
        assert open(tlx_file, encoding="utf-8").read() == "\ufeff" + header
        driver.find_element(By.CSS_SELECTOR, "input[name=frustration][value='35']").click()
        driver.find_element(By.ID, "submit").click()
        wait_until(lambda: driver.find_elements(By.ID, "saved"), 20, "the saved page")
        text = open(tlx_file, encoding="utf-8").read()
        assert text.startswith("\ufeff" + header) and text.count("\n") == 2, text
        (row,) = read_tlx_csv(tlx_file)
        assert (row["participant"], row["controller"]) == ("P07", "caa_mi")
        assert {s: row[s] for s in ratings} == ratings

        driver.get(url + "tlx")
        for scale, value in ratings.items():
            driver.find_element(By.CSS_SELECTOR, "input[name=%s][value='%d']"
                                % (scale, value)).click()
        driver.find_element(By.ID, "submit").click()
        error = wait_until(lambda: driver.find_elements(By.ID, "error"), 20, "a refusal")
        assert "already rated" in error[0].text
        assert len(read_tlx_csv(tlx_file)) == 1

        # Another origin (localhost, another port) in the same browser: both posts refused.
        fields = dict({s: str(v) for s, v in ratings.items()}, participant="P66",
                      controller="mi")
        evil = other_site(ATTACK % {
            "target": url, "token": '"%s"' % session_token, "question": question + 1,
            "fields": "".join("<input type='hidden' name='%s' value='%s'>" % kv
                              for kv in fields.items())})
        try:
            driver.get("http://localhost:%d/" % evil.server_address[1])
            error = wait_until(lambda: driver.find_elements(By.ID, "error"), 20,
                               "the presenter's refusal of the other site's form")
            assert "Origin 'http://localhost:%d' is not this server's page" % \
                evil.server_address[1] in error[0].text
        finally:
            evil.shutdown()
            evil.server_close()
        assert [r["participant"] for r in read_tlx_csv(tlx_file)] == ["P07"]
        presenter.wait_for(lambda: "refused POST /answer from 127.0.0.1 (403): Origin "
                           "'http://localhost:%d'" % evil.server_address[1] in presenter.text(),
                           10, "the other site's answer refused")
        assert len([e for e in events(echo) if e["type"] == "3"]) == 3

        # The secondary task goes away: the page says so, and keeps the answer given then.
        driver.get(url)
        shown_question(driver)
        task.stop()
        wait_until(lambda: "lost the connection to the secondary task" in
                   driver.find_element(By.ID, "status").text, 20, "the lost link on the page")
        driver.find_element(By.TAG_NAME, "body").send_keys("s")
        time.sleep(1.0)
        assert driver.execute_script("return outbox.length") == 1, "an answer went nowhere"
        assert "lost the connection to the secondary task" in presenter.text()
