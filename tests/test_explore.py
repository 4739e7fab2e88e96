"""``tpsopt explore`` without a browser: its controls and their ranges, its evaluation against
``simulate`` (the reference: the same design loaded by the command line's own function), the
newest-wins evaluator, the server's Host/Origin guard and its signals, saving, and bad input.
The page in a real browser is tested in ``tests/test_explore_browser.py``."""

from __future__ import annotations

import http.client
import signal
import threading

import numpy as np
import pytest
import yaml

from tests.conftest import PROBLEMS
from tests.explorer import ExplorerProcess
from tpsopt.design.errors import RANGES, ConfigError, value_kind
from tpsopt.design.problem import load_problem
from tpsopt.design.schema import load_design
from tpsopt.design.spec import load_spec
from tpsopt.explore.controls import design_controls, problem_controls
from tpsopt.explore.evaluation import EvaluationError, Source, evaluate
from tpsopt.explore.server import Saver
from tpsopt.explore.workers import Newest, with_given_start
from tpsopt.optimize.multistart import start_specs
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.simulation import simulate

ORTHOSIS = PROBLEMS / "orthosis.yaml"
ROW3 = PROBLEMS / "paper" / "table2" / "row03.yaml"


@pytest.fixture(scope="module")
def orthosis():
    return Source.from_file(ORTHOSIS)


# controls


def test_a_design_gets_a_control_per_value_the_issue_names_within_its_physical_range():
    design = load_design(ROW3)
    controls = {c.key: c for c in design_controls(design)}
    for p in design.pulleys:
        for k in ("at_mm", "height_mm", "width_mm", "depth_mm"):
            assert f"{p.name}.{k}" in controls
    assert {"FDP.insertion.at_mm", "tension_N", "stiffness_PIP_Nmm_per_deg", "neutral_DIP_deg"} <= set(controls)
    for key, c in controls.items():
        low, high = RANGES[value_kind(key)]
        assert low <= c.low <= c.start <= c.value <= c.end <= c.high <= high, key
        assert c.step > 0
    a2 = controls["A2.at_mm"]
    assert (a2.low, a2.high) == design.finger.bone_span_mm(0)  # on the bone, as the file's check wants
    assert controls["neutral_PIP_deg"].high == design.finger.limits_deg[1]
    assert controls["tension_N"].end < 1000  # a slider over a useful span, the number box to the range


def test_a_problem_gets_a_control_per_free_value_within_its_bounds(orthosis):
    controls = problem_controls(orthosis.problem)
    assert [c.key for c in controls] == [fv.path for fv in orthosis.problem.free]
    for c, fv in zip(controls, orthosis.problem.free, strict=True):
        assert (c.low, c.high, c.start, c.end) == (fv.low, fv.high, fv.low, fv.high)
        assert c.unit == "mm"
    start = DesignSpace(orthosis.problem).values_of(orthosis.problem.design)
    assert {c.key: c.value for c in controls} == pytest.approx(start)


def test_a_value_outside_its_range_is_refused_naming_the_control_and_the_range(orthosis):
    with pytest.raises(EvaluationError, match=r"^pulleys\[0\]\.at: must be from 2\.5 to 39\.5 mm; got 45$") as e:
        evaluate(orthosis, {"pulleys[0].at": 45.0})
    assert e.value.key == "pulleys[0].at"
    design = Source(load_design(ROW3))
    with pytest.raises(EvaluationError, match=r"^A2.at_mm: must be from 2.5 to 39.5 mm") as e:
        evaluate(design, {"A2.at_mm": 41.0})
    assert e.value.key == "A2.at_mm"


# evaluation against simulate


@pytest.mark.parametrize("a2", [6.0, 14.27945933508593, 33.0])
def test_the_evaluation_is_simulate_of_the_same_design(orthosis, a2):
    """Reference: ``simulate`` of the design the free values make (the command line's function);
    ROF to 1e-9 deg, every number the page shows equal."""
    shown = evaluate(orthosis, {"pulleys[0].at": a2})
    reference = simulate(DesignSpace(orthosis.problem).design({"pulleys[0].at": a2}))
    assert shown.rof_deg == pytest.approx(reference.summary["rof_deg"]["8.0"], abs=1e-9)
    by_name = {n: v for n, v, _ in shown.numbers}
    assert by_name["bowstringing_PIP_mm"] == pytest.approx(reference.summary["bowstringing_by_joint_mm"]["PIP"],
                                                           abs=1e-9)
    assert by_name["stroke_mm"] == pytest.approx(reference.summary["stroke_mm"], abs=1e-9)
    (margin,) = shown.margins
    assert margin.name == "bowstringing_mm_max" and margin.limit == 9.0
    assert margin.value == pytest.approx(reference.summary["bowstringing_mm"], abs=1e-9)
    assert margin.passed == (reference.summary["bowstringing_mm"] <= 9.0 + 1e-6)
    assert shown.objective[0] == "rof" and shown.objective[1] == pytest.approx(shown.rof_deg, abs=1e-12)


def test_the_drawn_bowstring_is_the_models_bowstringing():
    """The dashed segment from each joint to its tendon chord has the length the model reports
    (``bowstringing_{J}_mm``) to 1e-9 mm, flexible pulleys included (Table 2 row 3, CD~-CD~-C)."""
    shown = evaluate(Source(load_design(ROW3)), {})
    row = shown.result.outputs_at(shown.design.loading.tension_N)
    assert len(shown.shapes["bowstrings"]) == 3
    for joint, tendon, z, foot, distance in shown.shapes["bowstrings"]:
        assert np.linalg.norm(foot - z) == pytest.approx(distance, abs=1e-12)
        assert distance == pytest.approx(row[f"bowstringing_{tendon}_{joint}_mm"], abs=1e-9)


def test_a_design_with_a_spec_shows_the_specs_requirements():
    spec = load_spec(PROBLEMS / "specs" / "orthosis-grasp.yaml")
    shown = evaluate(Source(load_design(PROBLEMS / "paper" / "table2" / "row04.yaml"), spec=spec), {})
    assert [m.name for m in shown.margins] and shown.objective is None
    from tpsopt.specs.check import check

    reference = check(spec, shown.design, suggest=False)
    assert [(m.name, m.value, m.passed) for m in shown.margins] == \
        [(r.name, r.value, r.passed) for r in reference.requirements]


# the newest wins


def test_newest_runs_only_the_newest_of_the_requests_that_came_while_it_worked():
    """While one evaluation runs, 500 more requests come; only the newest of them runs next."""
    release, ran, finished = threading.Event(), [], threading.Event()

    def work(request):
        if request == 0:
            release.wait(timeout=60)
        ran.append(request)
        return request

    newest = Newest(work, lambda request, outcome: finished.set() if request == 500 else None)
    newest.submit(0)
    for k in range(1, 501):
        newest.submit(k)
    release.set()
    assert finished.wait(timeout=60)
    newest.stop()
    assert ran[-1] == 500 and len(ran) <= 2 and newest.submitted == 501


def test_an_evaluation_error_is_handed_back_not_raised():
    seen = []
    done = threading.Event()

    def work(request):
        raise EvaluationError("pulleys[0].at: no", "pulleys[0].at")

    newest = Newest(work, lambda r, outcome: (seen.append(outcome), done.set()))
    newest.submit({})
    assert done.wait(timeout=60)
    newest.stop()
    assert isinstance(seen[0], EvaluationError) and seen[0].key == "pulleys[0].at"


# the given start, and saving


def test_solve_from_here_tries_the_shown_values_first_and_keeps_the_problems_starts(orthosis):
    here = {"pulleys[0].at": 12.0, "pulleys[1].at": 9.0, "tendons.FDP.insertion.at": 6.0}
    problem = with_given_start(orthosis.problem, here)
    specs = start_specs(DesignSpace(problem))
    own = start_specs(DesignSpace(orthosis.problem))
    assert specs[0].label == "given 1" and specs[0].start_values == here
    assert [s.label for s in specs[1:]] == [s.label for s in own]


def test_save_writes_a_design_simulate_reproduces_and_a_problem_that_starts_there(orthosis, tmp_path):
    here = {"pulleys[0].at": 12.5, "pulleys[1].at": 9.25, "tendons.FDP.insertion.at": 6.0}
    shown = evaluate(orthosis, here)
    design_file, problem_file = Saver(orthosis, tmp_path / "explore")(shown)
    assert design_file.parent == problem_file.parent == tmp_path / "explore"
    assert simulate(load_design(design_file)).summary["rof_deg"]["8.0"] == pytest.approx(shown.rof_deg, abs=1e-9)
    saved = load_problem(problem_file)
    assert saved.starts["values"][0] == here
    assert [fv.path for fv in saved.free] == [fv.path for fv in orthosis.problem.free]


def test_given_starts_in_a_problem_file_are_validated(tmp_path):
    data = yaml.safe_load(ORTHOSIS.read_text())
    for bad, message in (({"values": [{"pulleys[5].at": 3}]}, r"starts\.values\[0\]\.pulleys\[5\]\.at: unknown key"),
                         ({"values": [{"pulleys[0].at": 50}]}, r"starts\.values\[0\]\.pulleys\[0\]\.at: .*39\.5"),
                         ({"values": {"pulleys[0].at": 5}}, r"starts\.values: must be a list of starts")):
        path = tmp_path / "p.yaml"
        path.write_text(yaml.safe_dump({**data, "starts": bad}))
        with pytest.raises(ConfigError, match=message):
            load_problem(path)


# the server


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    proc = ExplorerProcess(ORTHOSIS, "--out", tmp_path_factory.mktemp("explore"))
    yield proc
    status, _ = proc.stop(signal.SIGINT)
    assert status == 130


def _get(port: int, headers: dict, path: str = "/") -> int:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    conn.request("GET", path, headers=headers)
    status = conn.getresponse().status
    conn.close()
    return status


def test_the_server_serves_its_own_host_and_refuses_a_foreign_host_or_origin(server):
    own = f"127.0.0.1:{server.port}"
    assert _get(server.port, {"Host": own}) == 200
    assert _get(server.port, {"Host": f"localhost:{server.port}"}) == 200
    assert _get(server.port, {"Host": "evil.example:80"}) == 403  # DNS rebinding
    assert _get(server.port, {"Host": own, "Origin": "http://evil.example"}) == 403
    assert _get(server.port, {"Host": own, "Origin": f"http://{own}"}) == 200
    websocket = {"Host": own, "Upgrade": "websocket", "Connection": "Upgrade", "Sec-WebSocket-Version": "13",
                 "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==", "Origin": "http://evil.example"}
    assert _get(server.port, websocket, "/ws") == 403


def test_the_server_listens_on_loopback_only(server):
    """Its listening sockets (Linux's /proc/net/tcp and tcp6) are bound to 127.0.0.1 and nothing else."""
    from pathlib import Path

    listening = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, port = local.split(":")
            if int(port, 16) == server.port and state == "0A":  # 0A: LISTEN
                listening.append(address)
    assert listening == ["0100007F"]  # 127.0.0.1, little-endian hex


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_explore_stops_cleanly_on_a_signal(tmp_path, sig, status):
    proc = ExplorerProcess(ROW3, "--out", tmp_path / "out")
    code, stderr = proc.stop(sig)
    assert code == status
    assert "Traceback" not in stderr and f"interrupted by {signal.Signals(sig).name}" in stderr
    assert not (tmp_path / "out").exists()  # nothing was saved, so nothing was written


@pytest.mark.parametrize(("args", "message"), [
    (["nothing.yaml"], "error: nothing.yaml: no such file"),
    ([ORTHOSIS, "--port", "70000"], "error: argument --port: must be a port number from 0"),
    ([ORTHOSIS, "--spec", PROBLEMS / "specs" / "orthosis-grasp.yaml"], "error: --spec: a problem file's"),
    ([PROBLEMS / "specs" / "orthosis-grasp.yaml"], "error: requirements: a design file has no requirements"),
])
def test_bad_input_is_one_line_and_exit_2(args, message, capsys):
    from tpsopt.cli import main

    assert main(["explore", *map(str, args), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1


@pytest.mark.parametrize("cancelled", [True, False])
def test_a_solve_job_whose_process_is_gone_reports_once_what_ended_it(cancelled):
    """The reader may find the child gone and its queue empty before ``cancel`` has queued its
    message (a loaded machine): it reports the cancel itself then (a crash, were it not cancelled),
    once, and stops; the page then says "solve cancelled" (``test_explore_browser``)."""
    import queue

    from tpsopt.explore.workers import SolveJob

    class Gone:
        exitcode = -15

        def is_alive(self):
            return False

    job = object.__new__(SolveJob)  # (its reader alone: no child started)
    reports = []
    job._queue, job.process, job.cancelled, job._report = queue.Queue(), Gone(), cancelled, reports.append
    job._read()
    assert reports == ([("cancelled",)] if cancelled else [("failed", "the solve's process ended (exit -15)")])
