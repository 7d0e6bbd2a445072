"""The presenter and the NASA-TLX form in a real browser (Debian's headless Chromium driven
by Selenium), as an operator and an experimenter use them: the secondary_task node draws
from a stimulus set, the presenter shows its pairs, three are answered by key (one of them
while the connection is down, then the page reloaded), and the answers with their
correctness reach secondary_task/events; the TLX form refuses a missing scale in the page
and writes the row analyze reads."""
import os
import shutil
import subprocess
import time

import pytest
from processes import Process, own_master, wait_until

from caa_mi.stimuli_cli import main as make_stimuli
from caa_mi_sim.analysis import read_tlx_csv
from caa_mi_sim.run_trial import free_port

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
    web_port = free_port()
    with own_master(str(tmp_path)) as (env, started):
        started.append(Process(["rosrun", "caa_mi_sim", "secondary_task", "_stimuli:=" + stimuli,
                                "_duration:=300", "_question_timeout:=60", "_seed:=3",
                                "_inter_question_interval:=0.5"], env))
        presenter = Process(["rosrun", "caa_mi", "secondary_task_presenter",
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
        assert not os.path.exists(tlx_file)
        driver.find_element(By.CSS_SELECTOR, "input[name=frustration][value='35']").click()
        driver.find_element(By.ID, "submit").click()
        wait_until(lambda: driver.find_elements(By.ID, "saved"), 20, "the saved page")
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
