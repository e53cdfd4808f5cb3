"""The command line's error lines, one test per defect of the CLI audit: each bad input
gives exit code 2 and one line naming the file, the field and the problem, no traceback.

Fast: ``check``, or runs of a few steps that write only ``summary.json``.
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

import coopdyn as cd
from coopdyn import scenarios
from coopdyn.cli import app as cli_app
from coopdyn.cli import run as cli_run
from coopdyn.cli.app import EXIT_INPUT, EXIT_INTERRUPTED, app
from coopdyn.cli.scenario import build_scenario
from coopdyn.cli.summary import summarize
from tests.test_cli import invoke, servicer_scenario, write

FEW_STEPS = "0.005"


def model_doc() -> dict:
    """The dual-arm servicer model, its YAML aliases unshared."""
    return json.loads(json.dumps(yaml.safe_load(cd.examples.path("dual_arm_servicer").read_text())))


def one_error_line(r, *words) -> str:
    """The single stderr line of a bad-input exit; it holds every one of ``words``."""
    assert r.exit_code == EXIT_INPUT, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.output, r.output
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def short(**changes) -> dict:
    """The default scenario, a few steps, writing only summary.json."""
    doc = servicer_scenario(**changes)
    doc.setdefault("outputs", {})["files"] = doc.get("outputs", {}).get("files", ["summary"])
    return doc


# -- 1. not UTF-8 ----------------------------------------------------------------------------------
def test_a_file_that_is_not_utf8_is_named(tmp_path):
    latin1 = tmp_path / "latin1.yaml"
    latin1.write_bytes("title: caf\xe9\nsystem: dual_arm_servicer\n".encode("latin-1"))
    for command in ("check", "run"):
        one_error_line(invoke(command, latin1),
                       f"error: {latin1}: not valid UTF-8 text (byte 0xe9 at offset 10)")
    binary = tmp_path / "model.yaml"
    binary.write_bytes(bytes(range(256)))
    one_error_line(invoke("check", binary), f"{binary}: not valid UTF-8 text (byte 0x80 at")


# -- 1b. YAML 1.1 forms -----------------------------------------------------------------------------
@pytest.mark.parametrize("line, words", [
    ("simulation: {duration: 0.005, projection: no}",
     "simulation.projection: must be true or false (got the string 'no')"),
    ("simulation: {duration: 0.005, projection: on}", "(got the string 'on')"),
    ("simulation: {duration: '1:00'}", "simulation.duration: must be a number (got the string '1:00')"),
    ("simulation: {duration: 1:00}", "simulation.duration: must be a number (got the string '1:00')"),
    ("simulation: {duration: 2024-01-01}", "simulation.duration: must be a number"),
    ("description: !!binary aGk=", "not valid YAML: could not determine a constructor for the tag"),
    ("description: !!timestamp 2024-01-01", "line 2"),
])
def test_yaml_1_1_forms_are_not_read_as_booleans_numbers_or_bytes(tmp_path, line, words):
    """Before: PyYAML's YAML 1.1 read yes/no/on/off as booleans, 1:00 as 60 (base 60), 010 as
    8 (octal) and dates as dates, and one !!binary value made validation lax for the file."""
    path = write(tmp_path / "s.yaml", f"system: dual_arm_servicer\n{line}\n")
    for command in ("check", "run"):
        one_error_line(invoke(command, path), words)


def test_yaml_numbers_follow_yaml_1_2(tmp_path):
    from coopdyn.model.schema import read_document
    path = write(tmp_path / "s.yaml", "a: 010\nb: 1e-3\nc: -.inf\nd: true\ne: 12\nf: ~\n")
    assert read_document(path) == {"a": 10.0, "b": 1e-3, "c": float("-inf"), "d": True, "e": 12,
                                   "f": None}


def test_a_byte_order_mark_is_read_past_in_json_as_in_yaml(tmp_path):
    text = json.dumps(short(simulation={"duration": 0.01}))
    for name in ("s.json", "s.yaml"):
        path = tmp_path / name
        path.write_bytes(b"\xef\xbb\xbf" + text.encode())
        r = invoke("check", path)
        assert r.exit_code == 0, r.output


# -- 2. duplicate keys -----------------------------------------------------------------------------
def test_duplicate_keys_are_rejected_with_their_line(tmp_path):
    path = write(tmp_path / "dup.yaml", "system: dual_arm_servicer\nsimulation: {duration: 0.1}\n"
                                        "simulation: {duration: 0.2}\n")
    for command in ("check", "run"):
        one_error_line(invoke(command, path), f"{path}: line 3: duplicate key 'simulation'")
    text = cd.examples.path("dual_arm_servicer").read_text().replace(
        "  mass: 500.0\n", "  mass: 500.0\n  mass: 400.0\n", 1)
    model = write(tmp_path / "model.yaml", text)
    assert "mass: 400.0" in text
    one_error_line(invoke("check", model), f"{model}: line ", "duplicate key 'mass'")
    js = write(tmp_path / "s.json", '{"system": "dual_arm_servicer", "system": "x"}')
    one_error_line(invoke("check", js), f"{js}: duplicate key 'system'")


def test_yaml_merge_keys_may_still_be_overridden(tmp_path):
    text = ("system: dual_arm_servicer\nsimulation: &sim {duration: 0.1, dt: 0.001}\n"
            "outputs: {files: [summary]}\ncontroller:\n  type: joint_pd\n  <<: {kp: 10.0}\n"
            "  kp: 20.0\n")
    r = invoke("check", write(tmp_path / "merge.yaml", text))
    assert r.exit_code == 0, r.output


# -- 3. wrong types are not coerced ----------------------------------------------------------------
@pytest.mark.parametrize("where, value, words", [
    (("base", "mass"), True, "base.mass: must be a number (got true)"),
    (("base", "mass"), "500", "base.mass: must be a number (got the string '500')"),
    (("base", "fixed"), "no", "base.fixed: must be true or false (got the string 'no')"),
])
def test_model_types_are_strict(tmp_path, where, value, words):
    doc = model_doc()
    doc[where[0]][where[1]] = value
    path = write(tmp_path / "m.yaml", doc)
    one_error_line(invoke("check", path), f"error: {path}: {words}")


@pytest.mark.parametrize("simulation, words", [
    ({"projection": 1}, "simulation.projection: must be true or false (got 1)"),
    ({"projection": "yes"}, "simulation.projection: must be true or false"),
    ({"baumgarte": "on"}, "simulation.baumgarte: must be true or false"),
    ({"duration": "1"}, "simulation.duration: must be a number"),
])
def test_scenario_types_are_strict(tmp_path, simulation, words):
    path = write(tmp_path / "s.yaml", short(simulation={"duration": 0.1, **simulation}))
    one_error_line(invoke("check", path), f"error: {path}: {words}")


def test_integers_and_exponents_are_numbers(tmp_path):
    doc = model_doc()
    doc["base"]["mass"] = 500
    doc["payload"]["mass"] = "5e1"          # stands for what the YAML text below says
    text = yaml.safe_dump(doc, sort_keys=False).replace("'5e1'", "5e1")
    r = invoke("check", write(tmp_path / "m.yaml", text))
    assert r.exit_code == 0, r.output
    assert "payload 50 kg" in r.stdout
    r = invoke("check", write(tmp_path / "s.yaml", "system: dual_arm_servicer\n"
                                                   "simulation: {duration: 1, dt: 1e-3}\n"))
    assert r.exit_code == 0, r.output


# -- 4. plain words, no validator jargon -----------------------------------------------------------
_PATH = {"type": "payload_tracking", "path": {"waypoints": [{"t": 1.0}]}}


@pytest.mark.parametrize("change, words", [
    ({"controller": {"type": "payload_tracking", "path": {"waypoints": []}}},
     "controller.path.waypoints: needs at least 1 item"),
    ({"outputs": {"files": "npz"}}, "outputs.files: must be a list (got the string 'npz')"),
    ({"controller": {**_PATH, "squeeze": -1.0}},
     "controller.squeeze: must be greater than or equal to 0"),
    ({"controller": None}, "controller: must be a mapping (key: value)"),
    ({"initial": {"momentum": [0.0, 0.0, 1.0]}}, "initial.momentum: has 3 values, needs 6"),
])
def test_scenario_messages_are_plain(tmp_path, change, words):
    path = write(tmp_path / "s.yaml", short(**change))
    line = one_error_line(invoke("check", path), f"{path}: {words}")
    assert not any(jargon in line for jargon in ("constrained", "function-", "Tuple", "tuple",
                                                 "dictionary", "Input should"))


@pytest.mark.parametrize("change, words", [
    (lambda d: d["arms"][0].update(links={"a": 1}), "arms[0].links: must be a list"),
    (lambda d: d.update(home="zero"), "home: must be a mapping (key: value)"),
    (lambda d: d["base"].update(com=[0, 0]), "base.com: has 2 values, needs 3"),
    (lambda d: d.update(gravity=[0, 0, 0, 1]), "gravity: has 4 values, needs 3"),
])
def test_model_messages_are_plain(tmp_path, change, words):
    doc = model_doc()
    change(doc)
    path = write(tmp_path / "m.yaml", doc)
    one_error_line(invoke("check", path), f"{path}: {words}")


def test_further_problems_are_listed_on_the_line(tmp_path):
    doc = model_doc()
    doc["base"]["mass"] = -1.0
    doc["arms"][0]["links"][0]["mass"] = True
    path = write(tmp_path / "m.yaml", doc)
    one_error_line(invoke("check", path), "(and 1 more problem: ",
                   "arms[0].links[0].mass: must be a number (got true)")


# -- 5. --out and --duration -----------------------------------------------------------------------
def test_bad_out_folders(tmp_path):
    a_file = write(tmp_path / "a_file", "x")
    one_error_line(invoke("run", "--duration", FEW_STEPS, "--out", a_file),
                   f"error: --out: {a_file} is a file, not a directory")
    one_error_line(invoke("run", "--duration", FEW_STEPS, "--out", ""), "error: --out: empty path")
    one_error_line(invoke("run", "--duration", FEW_STEPS, "--out", a_file / "sub"),
                   f"error: --out: cannot create {a_file / 'sub'}: ")


def test_duration_errors_name_the_file():
    default = scenarios.path(scenarios.DEFAULT)
    for value in ("0", "0.0005"):
        one_error_line(invoke("run", "--duration", value), f"error: {default}: --duration: ")


# -- 6. stale files of an earlier run --------------------------------------------------------------
def test_stale_outputs_of_an_earlier_run_are_removed(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("joints.png", "animation.gif", "trajectory.csv", "notes.txt"):
        write(out / name, "old")
    path = write(tmp_path / "s.yaml", short(outputs={"files": ["npz", "summary"]}))
    r = invoke("run", path, "--duration", FEW_STEPS, "--out", out)
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "summary.json",
                                                     "trajectory.npz"]
    assert "removed 3 stale outputs of an earlier run" in r.stdout


def test_owned_plot_names_are_those_viz_writes():
    from coopdyn.viz import plots

    assert set(cli_run.PLOT_NAMES) == {name for name, _, _ in plots._PLOTS}


# -- 7. Ctrl-C -------------------------------------------------------------------------------------
def test_ctrl_c_outside_any_command_exits_130(monkeypatch, capsys):
    def pressed(**kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_app, "app", pressed)
    assert cli_app.main(["info"]) == EXIT_INTERRUPTED
    assert capsys.readouterr().err == "interrupted\n"


def test_ctrl_c_before_any_file_says_so(tmp_path, monkeypatch):
    def pressed(*args, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_run, "simulate_scenario", pressed)
    r = invoke("run", "--duration", FEW_STEPS, "--out", tmp_path / "out")
    assert r.exit_code == EXIT_INTERRUPTED
    assert r.stderr.strip().splitlines()[-1] == "error: interrupted before any file was written"


def test_ctrl_c_while_pictures_are_drawn_keeps_table_and_summary(tmp_path, monkeypatch):
    def pictures(scenario, traj, out, wanted):
        os.kill(os.getpid(), signal.SIGINT)        # deferred until the pictures are done
        picture = out / "joints.png"
        picture.write_bytes(b"png")
        return [picture]

    monkeypatch.setattr(cli_run, "_pictures", pictures)
    path = write(tmp_path / "s.yaml", short(outputs={"files": ["summary", "plots"]}))
    r = invoke("run", path, "--duration", FEW_STEPS, "--out", tmp_path / "out")
    assert r.exit_code == EXIT_INTERRUPTED, r.output
    assert "payload position error" in r.stdout and "interrupted while writing" in r.stderr
    doc = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert doc["files"] == ["summary.json", "joints.png"]


# -- 8. grasps that do not close -------------------------------------------------------------------
def _far_model(tmp_path, home: bool) -> Path:
    doc = model_doc()
    doc["payload"]["grasps"][1]["xyz"] = [0.0, -4.0, 0.0]
    if not home:
        doc.pop("home")
    return write(tmp_path / "far.yaml", doc)


@pytest.mark.parametrize("home, field", [(True, "home"), (False, "payload.grasps")])
def test_unclosed_grasps_name_the_model_when_the_scenario_sets_no_joints(tmp_path, home, field):
    model = _far_model(tmp_path, home)
    scenario = write(tmp_path / "s.yaml", {"system": "far.yaml"})
    for command in ("check", "run"):
        line = one_error_line(invoke(command, scenario),
                              f"error: {model.resolve()}: {field}: the grasps do not close")
        assert "initial.joints" not in line


def test_unclosed_grasps_name_the_model_when_the_scenario_asks_for_home(tmp_path):
    """Before: ``initial: {joints: home}`` blamed the scenario's initial.joints."""
    model = _far_model(tmp_path, True)
    scenario = write(tmp_path / "s.yaml", {"system": "far.yaml", "initial": {"joints": "home"}})
    one_error_line(invoke("check", scenario), f"error: {model.resolve()}: home: the grasps do not close")


# -- 8b. runs the machine cannot hold, rates that overflow ------------------------------------------
def test_a_run_too_large_for_memory_is_bad_input_for_check_and_run(tmp_path):
    """Before: check said ok, and run gave an internal error naming save_every, leaving an
    empty results folder."""
    path = write(tmp_path / "s.yaml", short(simulation={"duration": 1.0e6, "dt": 1.0e-6}))
    for command in ("check", "run"):
        args = ("--out", tmp_path / "out") if command == "run" else ()
        one_error_line(invoke(command, path, *args), "simulation.duration: 1e+06 s at dt 1e-06 s",
                       "rows", "GB of memory: raise outputs.sample_period or simulation.dt")
    assert not (tmp_path / "out").exists()
    one_error_line(invoke("run", "--duration", "1e7", "--out", tmp_path / "out"),
                   "--duration: 1e+07 s at dt 0.001 s")


@pytest.mark.parametrize("initial, field", [
    ({"base": {"twist": [1.0e200, 0, 0, 0, 0, 0]}}, "initial"),
    ({"momentum": [1.0e300, 0, 0, 0, 0, 0]}, "initial.momentum")])
def test_initial_rates_whose_energy_overflows_are_bad_input(tmp_path, initial, field):
    """Before: the run faulted before its first row and the summary of no rows crashed."""
    path = write(tmp_path / "s.yaml", short(initial=initial))
    for command in ("check", "run"):
        one_error_line(invoke(command, path), f"{field}: the initial rates are too large: the "
                       "kinetic energy is inf J")
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    with pytest.raises(ValueError, match="the initial rates are too large"):
        cd.simulate(system, state.replace(base_twist=[1e200, 0, 0, 0, 0, 0]), 0.01)


def test_the_summary_of_a_run_without_rows_has_only_its_facts():
    s = build_scenario(short(), Path("s.yaml"))
    traj = cd.simulate(s.system, s.state, duration=0.002, dt=1e-3).slice(slice(0, 0))
    summary = summarize(s, traj)
    assert summary.rows == () and len(traj) == 0


# -- 9. no wrapping off a terminal -----------------------------------------------------------------
def test_no_wrapping_and_no_trailing_spaces_off_a_terminal(tmp_path):
    deep = tmp_path / ("a-long-folder-name-" * 5)
    deep.mkdir()
    model = write(deep / "model.yaml", cd.examples.path("dual_arm_servicer").read_text())
    narrow = CliRunner(env={"COLUMNS": "80"})
    r = narrow.invoke(app, ["check", str(model)])
    assert r.exit_code == 0, r.output
    assert f"ok: {model} is a valid model\n" in r.stdout
    assert f"{model}: dual-arm servicer: base 500 kg, 2 arms" in r.stdout
    r = narrow.invoke(app, ["info"])
    assert r.exit_code == 0 and r.stdout
    for out in (r.stdout,):
        assert all(line == line.rstrip() for line in out.splitlines())
    bad = write(deep / "bad.yaml", servicer_scenario(controller={"type": "pid"}))
    r = narrow.invoke(app, ["check", str(bad)])
    one_error_line(r, f"error: {bad}: controller.type: unknown controller type")


# -- 10. check takes names; directories ------------------------------------------------------------
def test_check_takes_the_names_run_takes():
    for name in ("servicer_transfer", "dual_arm_servicer"):
        r = invoke("check", name)
        assert r.exit_code == 0, r.output
        assert "is a valid" in r.stdout


def test_a_directory_is_not_a_scenario(tmp_path):
    one_error_line(invoke("check", tmp_path), f"error: {tmp_path}: is a directory, not a model "
                                              "or scenario file")
    one_error_line(invoke("run", tmp_path), f"error: {tmp_path}: is a directory, not a scenario "
                                            "file")


def test_a_urdf_is_not_a_model_file(tmp_path):
    urdf = cd.examples.directory() / "panda.urdf"
    for command in ("check", "run"):
        one_error_line(invoke(command, urdf), f"error: {urdf}: is an XML file (a URDF?), not a "
                                              "YAML or JSON model or scenario", "arms[i].urdf")


def test_paths_the_system_cannot_take(tmp_path):
    """An unknown ``~user`` or a NUL character in a path: one line, not an internal error."""
    for urdf, words in (("~no_such_user_xyz/arm.urdf", "cannot resolve the path"),
                        ("arm\0.urdf", "NUL character")):
        doc = model_doc()
        doc["arms"][1] = {"name": "right", "urdf": urdf, "root_link": "a", "tip_link": "b"}
        model = write(tmp_path / "m.yaml", doc)
        one_error_line(invoke("check", model), f"error: {model}: arms[1].urdf: ", words)
        scenario = write(tmp_path / "s.yaml", short(system=doc))
        one_error_line(invoke("check", scenario), f"error: {scenario}: system.arms[1].urdf: ",
                       words)
    one_error_line(invoke("run", "--duration", FEW_STEPS, "--out", "~no_such_user_xyz/out"),
                   "error: --out: cannot resolve the path")


# -- 11. twist and momentum, late waypoints, plurals, no outputs -----------------------------------
def test_twist_and_momentum_together_are_rejected(tmp_path):
    path = write(tmp_path / "s.yaml", short(initial={"base": {"twist": [0.0] * 6},
                                                     "momentum": [0.0] * 6}))
    one_error_line(invoke("check", path), f"{path}: initial.momentum: give base.twist or "
                                          "momentum, not both")


def test_a_waypoint_after_the_end_is_a_warning(tmp_path):
    doc = short(simulation={"duration": 1.0},
                controller={"type": "payload_tracking", "path": {"waypoints": [{"t": 5.0}]}})
    r = invoke("check", write(tmp_path / "s.yaml", doc))
    assert r.exit_code == 0, r.output
    assert "warning: controller.path.waypoints[0]: t = 5 s is after the end of the run" \
        in r.stdout


def test_one_arm_is_not_arms():
    r = invoke("check", "single_arm_servicer")
    assert r.exit_code == 0, r.output
    assert "1 arm," in r.stdout and "1 arms" not in r.stdout


def test_no_outputs_says_so(tmp_path):
    path = write(tmp_path / "s.yaml", short(outputs={"files": []}))
    r = invoke("run", path, "--duration", FEW_STEPS, "--out", tmp_path / "out")
    assert r.exit_code == 0, r.output
    assert "results: no file written (outputs.files is empty)" in r.stdout
    assert not (tmp_path / "out").exists()


# -- 12. summary.json reproduces the run -----------------------------------------------------------
def test_summary_json_records_the_resolved_scenario(tmp_path):
    path = write(tmp_path / "s.yaml", short())
    r = invoke("run", path, "--duration", FEW_STEPS, "--out", tmp_path / "out")
    assert r.exit_code == 0, r.output
    settings = json.loads((tmp_path / "out" / "summary.json").read_text())["scenario"]["settings"]
    assert settings["controller"]["type"] == "payload_tracking"
    assert settings["controller"]["squeeze"] == 20.0 and settings["controller"]["bandwidth"] == 2.0
    assert settings["controller"]["path"]["waypoints"][0]["t"] == 10.0
    assert settings["base"]["mode"] == "free-floating"
    assert settings["simulation"]["duration"] == float(FEW_STEPS)
    assert settings["simulation"]["integrator"] == "rk4"
    assert settings["outputs"]["files"] == ["summary"]
    again = build_scenario(settings, tmp_path / "again.yaml")      # a scenario file itself
    assert again.spec.controller == build_scenario(short(), path).spec.controller
    assert not [w for w in again.warnings if "rk4" in w]   # before: rtol and atol, which
    assert "rtol" not in settings["simulation"]             # rk4 ignores, warned


def test_ctrl_c_while_the_library_loads_is_one_line(monkeypatch, capsys):
    """The console script (``coopdyn_cli``) catches a Ctrl-C that lands inside the imports."""
    import builtins

    import coopdyn_cli

    real_import = builtins.__import__

    def interrupted_import(name, *args, **kwargs):
        if name == "coopdyn.cli":
            raise KeyboardInterrupt
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", interrupted_import)
    assert coopdyn_cli.main() == coopdyn_cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err == "interrupted\n"


# -- 12. controllers, from the audit of their results ----------------------------------------------
def test_shipped_scenarios_raise_no_warning():
    for name in scenarios.names():
        path = scenarios.path(name)
        assert build_scenario(yaml.safe_load(path.read_text()), path).warnings == (), name


def test_joint_pd_gains_follow_each_joints_inertia(tmp_path):
    """Default gains come from a bandwidth (a wrist of 8e-4 kg·m² gets a light gain) and hold the
    fixed dual arm; uniform gains too fast for the control period are named with their joint."""
    hold = {"type": "joint_pd"}
    doc = short(system="fixed_dual_arm", base={"mode": "fixed"}, controller=hold,
                simulation={"duration": 0.2, "dt": 0.001})
    r = invoke("run", write(tmp_path / "pd.yaml", doc), "--out", tmp_path / "out")
    assert r.exit_code == 0 and "warning" not in r.output, r.output
    doc["controller"] = {"type": "joint_pd", "kp": 400.0, "kd": 40.0}
    r = invoke("check", write(tmp_path / "pd_uniform.yaml", doc))
    assert r.exit_code == 0, r.output
    assert "warning: controller (joint " in r.stdout and "the sampled loop may be unstable" \
        in r.stdout


def test_loop_rates_against_the_control_period(tmp_path):
    fast = short(controller={"type": "payload_tracking", "bandwidth": 1000.0,
                             "path": {"waypoints": [{"t": 1.0, "xyz": [0.02, 0, 0]}]}},
                 simulation={"duration": 1.0, "control_period": 0.005})
    r = invoke("check", write(tmp_path / "fast.yaml", fast))
    assert "warning: controller.bandwidth: 1000 × control period 0.005 s = 5 (> 0.5)" in r.stdout
    once = short(simulation={"duration": 0.5, "control_period": 0.5})
    r = invoke("check", write(tmp_path / "once.yaml", once))
    assert "warning: simulation.control_period: 0.5 s is as long as the run" in r.stdout


def test_a_single_arm_cannot_squeeze(tmp_path):
    doc = short(system="single_arm_servicer", controller={
        "type": "payload_tracking", "squeeze": 50.0, "path": {"waypoints": [{"t": 0.1}]}})
    path = write(tmp_path / "sq.yaml", doc)
    one_error_line(invoke("check", path), f"error: {path}: controller.squeeze: one arm cannot "
                                          "squeeze the payload")


def test_a_turn_over_half_a_revolution_is_a_warning(tmp_path):
    doc = short(controller={"type": "payload_tracking", "path": {
        "waypoints": [{"t": 0.5, "rpy": [0.0, 0.0, 4.71]}]}})
    r = invoke("check", write(tmp_path / "turn.yaml", doc))
    assert r.exit_code == 0, r.output
    assert "warning: controller.path.waypoints[0].rpy: an angle change over 180° from the start " \
        "is reached the short way round" in r.stdout
    # between two waypoints (before: only each against the start was checked)
    doc["controller"]["path"]["waypoints"] = [{"t": 0.5, "rpy": [0.0, 0.0, 2.0]},
                                              {"t": 1.0, "rpy": [0.0, 0.0, -2.0]}]
    r = invoke("check", write(tmp_path / "back.yaml", doc))
    assert r.exit_code == 0, r.output
    assert "warning: controller.path.waypoints[1].rpy: an angle change over 180° from the " \
        "previous waypoint" in r.stdout


def test_a_short_squeeze_wrench_gives_the_length_it_needs(tmp_path):
    """Before: only the first missing item of the union member was kept: 'needs 4'."""
    doc = short(controller={"type": "payload_tracking", "squeeze": [[0, 0, 0]],
                            "path": {"waypoints": [{"t": 1}]}})
    one_error_line(invoke("check", write(tmp_path / "s.yaml", doc)),
                   "controller.squeeze[0]: has 3 values, needs 6")


@pytest.mark.parametrize("depth, field", [(3000, ""), (400, "description[0]"), (40, "description[0]")])
def test_deeply_nested_input_is_refused_naming_the_file(tmp_path, depth, field):
    """Before: 3000 levels gave an internal RecursionError, 400 a JSON recursion error naming
    no field."""
    path = write(tmp_path / "s.yaml", f"system: dual_arm_servicer\ndescription: "
                                      f"{'[' * depth}{']' * depth}\n")
    line = one_error_line(invoke("check", path), f"error: {path}: {field}",
                          "nested more than 32 levels deep")
    assert len(line) < 300


def test_a_misspelled_system_key_is_checked_as_the_scenario_run_reads(tmp_path):
    """Before: check took a file without a system key but with a base block for a model."""
    path = write(tmp_path / "s.yaml", "sytem: dual_arm_servicer\nbase: {mode: fixed}\n")
    for command in ("check", "run"):
        one_error_line(invoke(command, path), "system: required field is missing",
                       "sytem: unknown key")


def test_check_says_which_configuration_it_closed(tmp_path):
    """initial.joints that do not fit: the grasps are checked at home, and check says so
    (before: "at the initial configuration")."""
    path = write(tmp_path / "s.yaml", "system: dual_arm_servicer\ninitial:\n  joints:\n"
                                      "    left: [0.1, 0.2, 0.3]\n")
    r = invoke("check", path)
    assert r.exit_code == 2 and "has 3 values but arm 'left' has 7 joints" in r.output
    assert "grasps at the home configuration (initial.joints does not fit): close" in r.stdout
    r = invoke("check", write(tmp_path / "ok.yaml", "system: dual_arm_servicer\n"))
    assert r.exit_code == 0 and "grasps at the initial configuration: close" in r.stdout


def test_an_empty_file_name_is_named(tmp_path):
    for command in ("check", "run"):
        one_error_line(invoke(command, ""), "error: an empty name '' is not a")


def test_tolerances_rk4_ignores_are_a_warning_and_files_are_listed_once(tmp_path):
    r = invoke("check", write(tmp_path / "t.yaml", short(simulation={"duration": 0.01,
                                                                    "rtol": 1e-6})))
    assert r.exit_code == 0 and "warning: simulation.rtol: rk4 takes fixed steps" in r.stdout
    r = invoke("check", write(tmp_path / "r.yaml", short(simulation={
        "duration": 0.01, "rtol": 1e-6, "integrator": "rk45"})))
    assert r.exit_code == 0 and "rk4 takes" not in r.stdout
    one_error_line(invoke("check", write(tmp_path / "f.yaml", short(outputs={
        "files": ["summary", "csv", "summary"]}))), "outputs.files: 'summary' is listed twice")


# -- 13. output files, from the audit of the results folder ----------------------------------------
def test_a_file_that_cannot_be_written_is_named_after_the_table(tmp_path, monkeypatch):
    import errno

    from coopdyn import _atomic as atomic

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", full)
    out = tmp_path / "out"
    doc = short()
    doc["outputs"]["files"] = ["npz", "summary"]
    r = invoke("run", write(tmp_path / "s.yaml", doc), "--duration", FEW_STEPS, "--out", out)
    assert r.exit_code == cli_app.EXIT_OUTPUT, r.output
    assert r.stderr.strip().splitlines()[-1] == (f"error: cannot write {out / 'trajectory.npz'}: "
                                                 "No space left on device")
    assert "payload position error" in r.stdout and "Traceback" not in r.output
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))


def test_a_picture_that_cannot_be_written_keeps_the_others(tmp_path):
    """Before: the GIF failing after the plots were drawn left them out of the run's files, so
    the stale-file sweep deleted them, unannounced."""
    out = tmp_path / "out"
    (out / cli_run.GIF_NAME).mkdir(parents=True)          # a folder where the GIF goes
    r = invoke("run", "--duration", "0.05", "--out", out)
    assert r.exit_code == cli_app.EXIT_OUTPUT, r.output
    assert r.stderr.strip().splitlines()[-1].startswith(f"error: cannot write {out / cli_run.GIF_NAME}")
    listed = json.loads((out / "summary.json").read_text())["files"]
    for name in cli_run.PLOT_NAMES:
        assert (out / name).is_file() and name in listed
    assert cli_run.GIF_NAME not in listed


def test_temporary_files_a_killed_run_left_are_removed(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    leftover = out / ".joints.png.x1y2z3.tmp"
    leftover.write_bytes(b"")
    mine = out / ".notes.txt.tmp"                       # not one of coopdyn's: kept
    mine.write_text("x")
    r = invoke("run", "--duration", FEW_STEPS, "--out", out)
    assert r.exit_code == 0, r.output
    assert not leftover.exists() and mine.exists()


def test_atomic_write_names_the_file_it_could_not_write(tmp_path):
    from coopdyn.io import WriteError, atomic_write_text
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(WriteError) as info:
        atomic_write_text(blocker / "sub" / "out.txt", "data")
    assert info.value.filename == str(blocker / "sub" / "out.txt")


def test_summary_json_reproduces_an_inline_urdf_system_from_anywhere(tmp_path):
    """An inline model's relative URDF paths are made absolute in the saved settings."""
    model = yaml.safe_load(cd.examples.path("dual_panda_servicer").read_text())
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "panda.urdf").write_text((cd.examples.directory() / "panda.urdf").read_text())
    for arm in model["arms"]:
        arm["urdf"] = "robots/panda.urdf"
    doc = {"system": model, "simulation": {"duration": 0.004, "dt": 0.001},
           "outputs": {"files": ["summary"]}}
    r = invoke("run", write(tmp_path / "s.yaml", doc), "--out", tmp_path / "out")
    assert r.exit_code == 0, r.output
    settings = json.loads((tmp_path / "out" / "summary.json").read_text())["scenario"]["settings"]
    urdf = settings["system"]["arms"][0]["urdf"]
    assert urdf == str((tmp_path / "robots" / "panda.urdf").resolve())
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert build_scenario(settings, elsewhere / "again.yaml").system.n_joints == 14


# -- 14. a second review of the command line -------------------------------------------------
def test_brackets_in_names_are_text_not_markup(tmp_path):
    """Before: "transfer [v2]" printed as "transfer", and "[/]" crashed the run after the
    simulation with an internal error (Rich markup)."""
    for title in ("transfer [v2]", "mass [/] load"):
        path = write(tmp_path / "s.yaml", short(title=title, simulation={"duration": 0.01}))
        r = invoke("run", path, "--no-progress", "--out", tmp_path / "out")
        assert r.exit_code == 0, r.output
        assert title in r.stdout


def test_a_longer_duration_checks_the_path_against_the_runs_end(tmp_path):
    """Before: the waypoint at 0.3 s was said to be cut short by the file's 0.1 s end."""
    doc = short(controller={"type": "payload_tracking",
                            "path": {"waypoints": [{"t": 0.3, "xyz": [0, 0, 0.01]}]}},
                simulation={"duration": 0.1, "control_period": 0.005})
    path = write(tmp_path / "s.yaml", doc)
    assert "cut short" not in str(build_scenario(doc, path, duration=0.5).warnings)
    assert "cut short" in str(build_scenario(doc, path, duration=0.2).warnings)
    assert "cut short" in str(build_scenario(doc, path).warnings)


def test_a_prismatic_arms_effort_is_in_newtons(tmp_path):
    link = {"name": "slide", "joint": "prismatic", "dh": {}, "mass": 2.0,
            "inertia": {"ixx": 0.01, "iyy": 0.01, "izz": 0.01},
            "limits": {"lower": -1, "upper": 1, "velocity": 1, "effort": 100}}
    doc = {"system": {"name": "slider", "gravity": [0, 0, -9.81], "base": {"fixed": True},
                      "arms": [{"name": "a", "links": [link]}]},
           "controller": {"type": "joint_pd"}, "simulation": {"duration": 0.01},
           "outputs": {"files": ["summary"]}}
    r = invoke("run", write(tmp_path / "s.yaml", doc), "--no-progress", "--out", tmp_path / "o")
    assert r.exit_code == 0, r.output
    row = next(line for line in r.stdout.splitlines() if "joint torque, a" in line)
    assert " N " in row and "N·m" not in row, row


def test_world_frame_waypoints_are_not_compared_with_zero(tmp_path):
    """Before: a world yaw of 3.3 rad from a start at 2.5 rad warned of a half turn."""
    doc = short(initial={"base": {"rpy": [0, 0, 2.5]}},
                controller={"type": "payload_tracking", "path": {"frame": "world", "waypoints": [
                    {"t": 0.1, "xyz": [-1.482, 1.107, 0.2], "rpy": [0, 0, 3.3]},
                    {"t": 0.2, "xyz": [-1.482, 1.107, 0.2], "rpy": [0, 0, -0.1]}]}},
                simulation={"duration": 0.2})
    notes = [w for w in build_scenario(doc, tmp_path / "s.yaml").warnings if "180°" in w]
    assert notes == [notes[0]] and notes[0].startswith("controller.path.waypoints[1].rpy")
    assert "previous waypoint" in notes[0]


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")    # inf × 0, the point
def test_a_controller_that_raises_is_a_fault_of_the_run(tmp_path):
    """A null-space gain whose square overflows: the run ends with status error, exit 3, its
    results written (before: an internal error, exit 1)."""
    doc = short(controller={"type": "payload_tracking", "null_bandwidth": 1e160,
                            "path": {"waypoints": [{"t": 0.005}]}},
                simulation={"duration": 0.01})
    r = invoke("run", write(tmp_path / "s.yaml", doc), "--no-progress", "--out", tmp_path / "o")
    assert r.exit_code == 3, r.output
    assert "fault (error): ValueError raised at t = 0 s" in r.output
    assert (tmp_path / "o" / "summary.json").exists()


def test_joint_pd_gains_are_given_one_way(tmp_path):
    doc = short(controller={"type": "joint_pd", "kp": 100, "kd": 10, "bandwidth": 3})
    one_error_line(invoke("check", write(tmp_path / "s.yaml", doc)),
                   "controller.bandwidth: is unused when kp and kd are both given")


def test_atomic_write_follows_links_and_refuses_what_is_no_file(tmp_path):
    """Before: a symbolic link was replaced by a file, and so was a device node (/dev/full
    became a regular file, as root; found by a helper)."""
    from coopdyn.io import WriteError, atomic_write_text
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    atomic_write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    (tmp_path / "folder").mkdir()
    with pytest.raises(WriteError, match="exists and is not a regular file") as info:
        atomic_write_text(tmp_path / "folder", "data")
    assert info.value.filename == str(tmp_path / "folder")


def test_check_warns_of_degrees_and_of_a_step_at_t0(tmp_path):
    """A new user's slips, legal but likely mistakes (a helper who read only the docs)."""
    model = yaml.safe_load(cd.examples.path("single_arm_servicer").read_text())
    model["arms"][0]["links"][1]["dh"]["alpha"] = -90
    r = invoke("check", write(tmp_path / "deg.yaml", model))
    assert r.exit_code == 0, r.output
    assert "warning: arms[0].links[1].dh.alpha: -90 rad is more than a turn" in r.stdout
    step = short(controller={"type": "payload_tracking",
                             "path": {"waypoints": [{"t": 0.0, "xyz": [0.1, 0, 0]}]}})
    notes = build_scenario(step, tmp_path / "s.yaml").warnings
    assert any(w.startswith("controller.path.waypoints[0]: a pose away from the start at t = 0")
               for w in notes), notes
    held = short(controller={"type": "payload_tracking", "path": {"waypoints": [{"t": 0.0}]}})
    assert not [w for w in build_scenario(held, tmp_path / "h.yaml").warnings if "step" in w]


def test_a_value_no_member_of_a_union_takes_says_what_it_got(tmp_path):
    """Before: "controller.squeeze: must be a number or a list", without the value given."""
    doc = short(controller={"type": "payload_tracking", "squeeze": "10",
                            "path": {"waypoints": [{"t": 1.0}]}})
    one_error_line(invoke("check", write(tmp_path / "s.yaml", doc)),
                   "controller.squeeze: must be a number or a list (got the string '10')")


def test_a_bad_option_is_one_error_line_too(capsys):
    """Before: the parser's four-line Usage / Try / Error block."""
    for argv, words in ((["run", "--duration", "0.01s"], "Invalid value for '--duration'"),
                        (["run", "--bogus"], "No such option: --bogus"),
                        (["check"], "Missing argument 'file'"),
                        (["bogus"], "No such command 'bogus'")):
        assert cli_app.main(argv) == EXIT_INPUT, argv
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], lines
        assert "-h' for help)" in lines[0]
    assert cli_app.main([]) == EXIT_INPUT                   # no command: the help, as before
    assert capsys.readouterr().err.startswith("Usage: coopdyn")
    assert cli_app.main(["--version"]) == 0
