"""The command line: run, check, compile, info; scenario files, their errors, the results folder.

Runs are short (``--duration``): the point is that every path works and every file is
written, not the physics (tests/test_simulation.py covers that).
"""

from __future__ import annotations

import copy
import json
import os
import re
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image
from typer.testing import CliRunner

import coopdyn as cd
from coopdyn import scenarios
from coopdyn.cli import compile as compile_jobs
from coopdyn.cli.app import EXIT_FAULT, EXIT_INPUT, EXIT_INTERRUPTED, app
from coopdyn.cli.controllers import waypoint_path
from coopdyn.cli.run import run_scenario
from coopdyn.cli.scenario import build_scenario, load_scenario
from coopdyn.cli.schema import Path as PathBlock
from coopdyn.model import ModelError
from coopdyn.spatial import homogeneous, rpy_to_rotation

ROOT = Path(__file__).resolve().parents[1]
SHORT = "0.2"
PLOTS = ("joints.png", "base.png", "payload_tracking.png", "momentum_closure.png", "forces.png",
         "torques.png")


def invoke(*args):
    """``coopdyn ARGS`` in-process, on a terminal wide enough that Rich wraps no table cell."""
    return CliRunner(env={"COLUMNS": "200"}).invoke(app, [str(a) for a in args])


def write(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False) if not isinstance(data, str) else data)
    return path


def servicer_scenario(**changes) -> dict:
    """The default scenario's document with top-level blocks replaced."""
    doc = yaml.safe_load(scenarios.path(scenarios.DEFAULT).read_text())
    doc.update(changes)
    return doc


# -- info, help ------------------------------------------------------------------------------
def test_info_lists_version_models_and_scenarios():
    r = invoke("info")
    assert r.exit_code == 0, r.output
    assert cd.__version__ in r.stdout
    for name in cd.examples.names() + scenarios.names():
        assert name in r.stdout
    assert str(scenarios.directory()) in r.stdout.replace("\n", "")


def test_help_and_version():
    r = invoke("--help")
    assert r.exit_code == 0 and all(c in r.stdout for c in ("run", "check", "info"))
    assert "Exit codes" in r.stdout
    r = invoke("--version")
    assert r.exit_code == 0 and r.stdout.strip() == f"coopdyn {cd.__version__}"


# -- compile --------------------------------------------------------------------------------
def test_compile_runs_every_job_and_reports_it():
    r = invoke("compile", "--jobs", "1")
    assert r.exit_code == 0, r.output
    assert all(f"{job.__name__} " in r.stdout for job in compile_jobs.JOBS)
    assert "), in __pycache__ beside the sources in" in r.stdout    # where, not only how long


def test_compile_calls_every_public_kernel_function():
    """A public function the install-time compile never calls would JIT on first use."""
    import inspect

    public = {name for name in cd.__all__ if inspect.isfunction(getattr(cd, name))
              and getattr(cd, name).__module__ in ("coopdyn.kinematics", "coopdyn.dynamics",
                                                   "coopdyn.batch")}
    called = set(compile_jobs.api_kinematics.__code__.co_names) | set(
        compile_jobs.api_dynamics.__code__.co_names)
    assert public and public <= called, sorted(public - called)


def test_a_compile_on_first_use_is_announced_once():
    import numba
    from rich.console import Console

    from coopdyn.cli.app import compile_notice

    @numba.njit
    def fresh(x):
        return 2 * x

    console = Console(record=True, width=200)
    with compile_notice(console):
        fresh(1.0)
        fresh(1)                         # a second compile: no second line
    assert console.export_text().count("compiling kernels on first use") == 1
    console = Console(record=True, width=200)
    with compile_notice(console):
        fresh(2.0)                       # compiled already: nothing to say
    assert console.export_text() == ""


# -- every shipped scenario -----------------------------------------------------------------
def test_the_shipped_scenarios():
    assert scenarios.DEFAULT in scenarios.names()
    assert set(scenarios.names()) >= {"servicer_transfer", "free_flying_station_keeping",
                                      "fixed_base_dual_arm", "three_arm_transfer",
                                      "single_arm_free_floating", "dual_panda_transfer"}
    modes = {load_scenario(n).base_mode for n in scenarios.names()}
    assert modes == {"free-floating", "free-flying", "fixed"}


@pytest.mark.parametrize("name", scenarios.names())
def test_every_example_scenario_runs_in_short_form(name, tmp_path):
    r = invoke("run", name, "--duration", SHORT, "--out", tmp_path)
    assert r.exit_code == 0, r.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["run"]["status"] == "ok"
    assert summary["run"]["simulated_time"] == pytest.approx(float(SHORT))
    assert summary["scenario"]["name"] == name
    for f in summary["files"]:
        assert (tmp_path / f).stat().st_size > 0
    assert "payload" in r.stdout and "joint torque" in r.stdout


@pytest.mark.parametrize("name", ["fixed_dual_arm", "three_arm_servicer", "single_arm_servicer"])
def test_new_example_models_close_at_home_and_are_well_conditioned(name):
    system = cd.examples.load(name)
    state = cd.close_chain(system, cd.State.at_rest(system))
    assert np.abs(cd.forward_kinematics(system, state).closure_error).max() < 1e-12
    assert np.abs(state.q - system.model.home).max() < 1e-6       # home is (nearly) closed
    _, Jq = cd.ee_jacobians(system, state)
    for j, arm in enumerate(system.arm_names):
        sigma = np.linalg.svd(Jq[6 * j:6 * j + 6, system.joint_slice(arm)], compute_uv=False)
        assert sigma.min() > 0.15, (arm, sigma)


# -- the results folder ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("default")
    old = os.umask(0o022)
    try:
        result = run_scenario(load_scenario(duration=0.3), out)
    finally:
        os.umask(old)
    return result, out


def test_results_folder_holds_every_file(default_run):
    result, out = default_run
    names = {"trajectory.npz", "trajectory.csv", "summary.json", "animation.gif", *PLOTS}
    assert {p.name for p in out.iterdir()} == names
    assert {p.name for p in result.files} == names
    for p in out.iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p.name


def test_npz_loads_back_to_an_equal_trajectory(default_run):
    result, out = default_run
    assert cd.Trajectory.load(out / "trajectory.npz").equals(result.trajectory)


def test_csv_names_joints_and_arms(default_run):
    result, out = default_run
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert "q[left/joint1]" in header and "tau[right/joint7]" in header and "ee[left]_fx" in header
    assert "internal[right]_nz" in header and len(set(header)) == len(header)
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert rows.shape[0] == len(result.trajectory) == 31         # 0.3 s, a row every 10 ms


def test_summary_json_has_the_table_numbers(default_run):
    result, out = default_run
    doc = json.loads((out / "summary.json").read_text())
    assert doc["coopdyn"] == cd.__version__
    assert doc["system"]["name"] == "dual-arm servicer" and doc["system"]["base_mass"] == 500.0
    assert doc["run"]["base_mode"] == "free-floating" and doc["run"]["steps"] == 300
    metrics = doc["metrics"]
    for key in ("payload_position_error", "base_position_drift", "base_attitude_change",
                "linear_momentum_drift", "closure_error", "joint_torque.left", "ee_force.right",
                "squeeze.left"):
        assert set(metrics[key]) == {"final", "peak", "unit", "note"}
        assert metrics[key]["peak"] == pytest.approx(result.summary.row(key).peak)
    assert metrics["squeeze.left"]["final"] == pytest.approx(20.0, rel=1e-6)
    assert metrics["linear_momentum_drift"]["peak"] < 1e-9
    energy = metrics["energy_balance_error"]
    assert energy["unit"] == "J" and 0.0 <= energy["peak"] < 1e-6      # an accurate run
    assert metrics["base_position_drift"]["peak"] > 0.0            # the base reacted


def test_plots_and_gif_are_real_pictures(default_run):
    _, out = default_run
    for name in PLOTS:
        with Image.open(out / name) as im:
            assert im.size == (1600, 1000) and len(im.getcolors(1 << 20)) > 50, name
    with Image.open(out / "animation.gif") as gif:
        assert gif.size == (800, 600) and gif.n_frames == 31
        gif.seek(0)
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    assert (first != last).any(axis=2).sum() > 100                   # the scene moved


def test_run_prints_the_summary_table(tmp_path):
    r = invoke("run", "--duration", "0.05", "--out", tmp_path)
    assert r.exit_code == 0, r.output
    for words in ("payload position error", "base position drift", "base attitude change",
                  "linear momentum drift", "closure error", "joint torque, left",
                  "EE force, right", "squeeze force, left", "ok: 0.05 of 0.05 s simulated"):
        assert words in r.stdout, words
    assert f"results: {tmp_path}/" in r.stdout


def test_default_results_folder_is_named_after_the_scenario(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    doc = servicer_scenario(name="my-run", outputs={"files": ["summary"]})
    r = invoke("run", write(tmp_path / "s.yaml", doc), "--duration", "0.01")
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "results" / "my-run").iterdir()) == ["summary.json"]


# -- interrupt, fault, errors --------------------------------------------------------------------
def test_ctrl_c_writes_the_partial_results(tmp_path, monkeypatch):
    real = cd.simulate

    def interrupted(system, state, *, controller=None, **kw):
        def ctrl(t, s):
            if t >= 0.05:
                raise KeyboardInterrupt
            return controller(t, s)
        return real(system, state, controller=ctrl, **kw)

    monkeypatch.setattr(cd, "simulate", interrupted)
    r = invoke("run", "--duration", "1.0", "--out", tmp_path)
    assert r.exit_code == EXIT_INTERRUPTED, r.output
    assert "interrupted" in r.stderr and "Traceback" not in r.output
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["run"]["status"] == "interrupted" and doc["run"]["simulated_time"] < 0.1
    traj = cd.Trajectory.load(tmp_path / "trajectory.npz")
    assert traj.status == "interrupted" and 0 < len(traj) <= 6
    assert (tmp_path / "animation.gif").exists() and (tmp_path / "forces.png").exists()


def test_a_faulted_run_prints_the_diagnostic_writes_results_and_exits_3(tmp_path):
    doc = {"system": "dual_arm_servicer",
           "controller": {"type": "joint_pd", "targets": {"left": [0.0] * 7}, "kp": 1.0e6},
           "simulation": {"duration": 0.5, "dt": 0.01},
           "outputs": {"files": ["npz", "summary"]}}
    r = invoke("run", write(tmp_path / "fault.yaml", doc), "--out", tmp_path / "out")
    assert r.exit_code == EXIT_FAULT, r.output
    assert re.search(r"fault \((nan|closure|singular|diverged)\): .+ at t = ", r.stderr)
    doc = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert doc["run"]["status"] in ("nan", "closure", "singular", "diverged") and doc["run"]["message"]


BAD = {  # file content (a change of the default scenario) → (field, words of the problem)
    "unknown_key": ({"controller": {"type": "payload_tracking", "bandwith": 2.0,
                                    "path": {"waypoints": [{"t": 1.0}]}}},
                    "controller.bandwith", "unknown key"),
    "missing_system_file": ({"system": "no/such/model.yaml"}, "system", "no such model file"),
    "unknown_example": ({"system": "quad_arm"}, "system", "no example system"),
    "fixed_model_floating_mode": ({"system": "fixed_dual_arm", "controller": {"type": "none"},
                                   "base": {"mode": "free-floating"}}, "base.mode",
                                  "can only be fixed"),
    "wrench_times": ({"base": {"mode": "free-flying", "wrench": {
        "times": [0.0, 2.0, 1.0], "values": [[0.0] * 6] * 3}}}, "base.wrench.times",
        "strictly increasing"),
    "wrench_without_free_flying": ({"base": {"wrench": {"times": [0.0], "values": [[0.0] * 6]}}},
                                   "base.wrench", "only for mode free-flying"),
    "nan": ({"initial": {"base": {"position": [0.0, float("nan"), 0.0]}}},
            "initial.base.position[1]", "finite"),
    "wrong_joint_count": ({"initial": {"joints": {"left": [0.0, 0.0, 0.0]}}},
                          "initial.joints.left", "has 3 values but arm 'left' has 7 joints"),
    "unknown_arm": ({"initial": {"joint_rates": {"middle": [0.0] * 7}}},
                    "initial.joint_rates.middle", "names no arm"),
    "unknown_controller": ({"controller": {"type": "pid"}}, "controller.type",
                           "unknown controller type 'pid'"),
    "negative_duration": ({"simulation": {"duration": -1.0}}, "simulation.duration",
                          "greater than 0"),
    "not_whole_steps": ({"simulation": {"duration": 1.0005, "dt": 0.001}}, "simulation.duration",
                        "whole number of steps"),
    "bad_quaternion": ({"initial": {"base": {"quaternion": [0.0, 0.0, 0.0, 2.0]}}},
                       "initial.base.quaternion", "unit norm"),
    "path_times": ({"controller": {"type": "payload_tracking", "path": {"waypoints": [
        {"t": 2.0}, {"t": 1.0}]}}}, "controller.path.waypoints", "strictly increasing"),
    "squeeze_count": ({"controller": {"type": "payload_tracking", "squeeze": [[0.0] * 6],
                                      "path": {"waypoints": [{"t": 1.0}]}}},
                      "controller.squeeze", "one [n; f] per arm"),
    "resolved_rate_flying": ({"base": {"mode": "free-flying", "station_keeping": {}},
                              "controller": {"type": "resolved_rate",
                                             "path": {"waypoints": [{"t": 1.0}]}}},
                             "controller.type", "free-floating"),
    "inline_model": ({"system": {"base": {"mass": -5.0, "inertia": {"ixx": 1, "iyy": 1,
                                                                    "izz": 1}},
                                 "arms": []}}, "system.base.mass", "must be positive"),
    "bad_name": ({"name": "my results/x"}, "name", "names the results folder"),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_bad_scenarios_give_one_line_and_exit_2(kind, tmp_path):
    change, field, words = BAD[kind]
    path = write(tmp_path / f"{kind}.yaml", servicer_scenario(**change))
    r = invoke("run", path, "--out", tmp_path / "out")
    assert r.exit_code == EXIT_INPUT, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.output, r.output
    assert lines[0].startswith(f"error: {path}: {field}: "), lines[0]
    assert words in lines[0]
    assert not (tmp_path / "out").exists()


def test_bad_duration_option(tmp_path):
    for value, words in (("-1", "positive"), ("0.0005", "at least one step"),
                         ("0.0015", "whole number of steps")):
        r = invoke("run", "--duration", value, "--out", tmp_path)
        assert r.exit_code == EXIT_INPUT and "--duration: " in r.stderr and words in r.stderr


def test_missing_scenario_file(tmp_path):
    r = invoke("run", tmp_path / "nothere.yaml")
    assert r.exit_code == EXIT_INPUT
    assert r.stderr.startswith(f"error: {tmp_path / 'nothere.yaml'}: no such scenario file")


def test_running_a_model_file_says_so():
    model = cd.examples.path("fixed_dual_arm")
    r = invoke("run", model)
    assert r.exit_code == EXIT_INPUT
    assert r.stderr.startswith(f"error: {model}: is a model file, not a scenario")


def test_debug_shows_the_traceback(tmp_path):
    path = write(tmp_path / "bad.yaml", servicer_scenario(controller={"type": "pid"}))
    for args in (("run", path, "--debug"), ("--debug", "run", path)):
        r = invoke(*args)
        assert r.exit_code == EXIT_INPUT
        assert "Traceback (most recent call last)" in r.stderr and "ModelError" in r.stderr
        assert r.stderr.strip().splitlines()[-1].startswith(f"error: {path}: controller.type")


# -- check ------------------------------------------------------------------------------------
def test_check_a_model_with_urdf_arms_lists_arms_and_joints():
    r = invoke("check", cd.examples.path("dual_panda_servicer"))
    assert r.exit_code == 0, r.output
    # 8.22: the fingers (2 × 15 g, off the chain) are carried by the hand
    for words in ("URDF panda.urdf", "panda_link0 → panda_hand_tcp", "panda_joint1",
                  "panda_joint7", "base / (arms + payload) = 8.22", "grasps at the home",
                  "close", "valid model"):
        assert words in r.stdout, words
    assert r.stdout.count("panda_joint4") == 2


@pytest.mark.parametrize("path", [cd.examples.path(n) for n in cd.examples.names()]
                         + [scenarios.path(n) for n in scenarios.names()], ids=lambda p: p.name)
def test_check_passes_every_shipped_model_and_scenario(path):
    r = invoke("check", path)
    assert r.exit_code == 0, r.output
    assert "warning" not in r.stdout and f"ok: {path} is a valid" in r.stdout


def test_check_a_scenario():
    r = invoke("check", scenarios.path("free_flying_station_keeping"))
    assert r.exit_code == 0, r.output
    for words in ("base mode free-flying", "station keeping", "controller payload_tracking",
                  "grasps at the initial configuration: close", "valid scenario"):
        assert words in r.stdout, words


def _far_grasps(tmp_path) -> Path:
    """The servicer with its grasps 4 m apart: no configuration closes them."""
    doc = yaml.safe_load(cd.examples.path("dual_arm_servicer").read_text())
    doc["payload"]["grasps"][1]["xyz"] = [0.0, -4.0, 0.0]
    return write(tmp_path / "far.yaml", doc)


def test_check_fails_on_grasps_that_cannot_close(tmp_path):
    model = _far_grasps(tmp_path)
    r = invoke("check", model)
    assert r.exit_code == EXIT_INPUT
    assert "DO NOT CLOSE" in r.stdout
    assert r.stderr.startswith(f"error: {model}: home: the grasps do not close")
    # the default scenario asks for the model's home (joints: home): the model is named
    scenario = write(tmp_path / "s.yaml", servicer_scenario(system="far.yaml"))
    r = invoke("check", scenario)
    assert r.exit_code == EXIT_INPUT and "DO NOT CLOSE" in r.stdout
    assert r.stderr.startswith(f"error: {model}: home: the grasps do not close")
    given = servicer_scenario(system="far.yaml")
    given["initial"]["joints"] = {a: [0.1] * 7 for a in ("left", "right")}
    r = invoke("run", write(tmp_path / "s2.yaml", given))
    assert r.exit_code == EXIT_INPUT and "initial.joints: the grasps do not close" in r.stderr


def test_check_fails_on_a_bad_model(tmp_path):
    doc = yaml.safe_load(cd.examples.path("dual_arm_servicer").read_text())
    doc["arms"][1]["links"] = copy.deepcopy(doc["arms"][1]["links"])   # unshare the YAML alias
    doc["arms"][1]["links"][3]["mass"] = 0.0
    path = write(tmp_path / "bad.yaml", doc)
    r = invoke("check", path)
    assert r.exit_code == EXIT_INPUT
    assert r.stderr.strip() == f"error: {path}: arms[1].links[3].mass: must be positive, got 0.0"
    r = invoke("check", tmp_path / "none.yaml")
    assert r.exit_code == EXIT_INPUT and "cannot read the file" in r.stderr


# -- what scenarios mean ------------------------------------------------------------------------
def test_relative_payload_and_world_waypoints():
    start = homogeneous(rpy_to_rotation(np.array([0.3, -0.2, 0.5])), np.array([1.0, 2.0, 3.0]))
    d, rpy = np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.4, 0.0])

    def end(frame, xyz, angles):
        block = PathBlock(frame=frame, waypoints=[{"t": 2.0, "xyz": list(xyz),
                                                    "rpy": list(angles)}])
        path = waypoint_path(block, start)
        assert path.times.tolist() == [0.0, 2.0] and np.array_equal(path.poses[0], start)
        return path.poses[-1]

    rel = end("relative", d, rpy)
    assert np.allclose(rel[:3, 3], start[:3, 3] + d)                        # "0.3 m up"
    assert np.allclose(rel[:3, :3], rpy_to_rotation(rpy) @ start[:3, :3])
    body = end("payload", d, rpy)
    assert np.allclose(body[:3, 3], start[:3, 3] + start[:3, :3] @ d)
    assert np.allclose(body[:3, :3], start[:3, :3] @ rpy_to_rotation(rpy))
    world = end("world", rel[:3, 3], [0.0, 0.0, 0.0])
    assert np.allclose(world[:3, 3], rel[:3, 3]) and np.allclose(world[:3, :3], np.eye(3))


def test_system_file_relative_to_the_scenario_and_inline(tmp_path):
    (tmp_path / "models").mkdir()
    model = cd.examples.path("dual_arm_servicer").read_text()
    (tmp_path / "models" / "m.yaml").write_text(model)
    (tmp_path / "runs").mkdir()
    path = tmp_path / "runs" / "s.yaml"
    s = build_scenario(servicer_scenario(system="../models/m.yaml"), path)
    assert s.system.source == str((tmp_path / "models" / "m.yaml").resolve())
    inline = build_scenario(servicer_scenario(system=yaml.safe_load(model)), path)
    assert inline.system.name == "dual-arm servicer" and inline.system.n_joints == 14


def test_initial_state_is_closed_consistent_and_takes_momentum(tmp_path):
    P = [0.5, -0.2, 0.3, 1.0, 0.5, -0.3]
    doc = servicer_scenario(initial={"joints": "home", "joint_rates": {"left": [0.1] * 7},
                                     "momentum": P, "base": {"position": [1, 2, 3],
                                                             "rpy": [0.1, 0.2, 0.3]}})
    s = build_scenario(doc, tmp_path / "s.yaml")
    assert np.abs(cd.forward_kinematics(s.system, s.state).closure_error).max() < 1e-12
    G = cd.constraint_jacobian(s.system, s.state)
    assert np.abs(G @ np.concatenate([s.state.base_twist, s.state.qd])).max() < 1e-10
    assert np.allclose(cd.momentum(s.system, s.state), P, atol=1e-9)
    assert np.allclose(s.state.base_position, [1, 2, 3])
    assert s.closure.after < 1e-12 < s.closure.before


def test_fixed_mode_holds_a_floating_base_and_station_keeping_combines(tmp_path):
    s = build_scenario(servicer_scenario(base={"mode": "fixed"}), tmp_path / "s.yaml")
    assert s.system.fixed_base and s.base_mode == "fixed"
    doc = servicer_scenario(base={"mode": "free-flying", "station_keeping": {"bandwidth": 1.0}},
                            controller={"type": "joint_pd", "kp": 100.0, "kd": 20.0})
    s = build_scenario(doc, tmp_path / "s.yaml")
    tau, fb = s.controller(0.0, s.state.replace(base_position=[0.1, 0.0, 0.0]))
    assert tau.shape == (14,) and fb[3] < 0.0                   # pushes the base back
    tracking = build_scenario(servicer_scenario(
        base={"mode": "free-flying", "station_keeping": {}}), tmp_path / "s.yaml")
    assert tracking.controller.base_controller is not None


def test_adaptive_integrator_and_json_scenario(tmp_path):
    doc = servicer_scenario(simulation={"duration": 0.1, "dt": 0.05, "integrator": "dop853"},
                            outputs={"files": ["npz", "summary"]})
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    r = invoke("run", path, "--out", tmp_path / "out")
    assert r.exit_code == 0, r.output
    traj = cd.Trajectory.load(tmp_path / "out" / "trajectory.npz")
    assert traj.meta["method"] == "dop853" and len(traj) == 3 and traj.ok


def test_docs_example_scenarios_build(tmp_path):
    text = (ROOT / "docs" / "scenarios.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 2
    for block in blocks:
        doc = yaml.safe_load(block)
        if "system" in doc:
            build_scenario(doc, tmp_path / "doc.yaml")


def test_scenario_errors_are_model_errors(tmp_path):
    with pytest.raises(ModelError, match="initial.joints.right"):
        build_scenario(servicer_scenario(initial={"joints": {"right": [0.0]}}), tmp_path / "s.yaml")


# -- end to end ---------------------------------------------------------------------------------
def test_the_installed_command_end_to_end(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    r = subprocess.run([sys.executable, "-m", "coopdyn", "run", "three_arm_transfer", "--duration",
                        "0.02", "--out", str(tmp_path)], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    assert "squeeze force, top" in r.stdout and (tmp_path / "summary.json").exists()
    r = subprocess.run([sys.executable, "-m", "coopdyn", "check", str(tmp_path / "none.yaml")],
                       capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == EXIT_INPUT and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
