"""Trajectory.potential_energy and .work: the energy balance a run keeps, in every base mode."""

import csv

import numpy as np
import pytest

import coopdyn as cd
from tests.test_simulation_faults import _moving


@pytest.mark.parametrize("name", ["dual_arm_servicer", "three_arm_servicer", "fixed_dual_arm"])
def test_the_energy_balance_holds_with_work_and_gravity(name):
    """Torques (and thrust, where the base moves) do work; the fixed arm stands in gravity:
    kinetic + potential − work stays constant to the integrator's error."""
    system, state = _moving(name, seed=2, momentum=None)
    n = system.n_joints
    push = lambda t, s: (np.full(n, 2.0) * np.cos(3.0 * t), np.array([0, 0, 0.5, 1.0, 0, 0]))  # noqa: E731
    tr = cd.simulate(system, state, duration=0.5, dt=1e-3, controller=push)
    assert tr.ok
    assert abs(tr.work[-1]) > 1e-3 and tr.work[0] == 0.0          # the torques did work
    error = tr.energy_balance_error()
    in_play = max(np.abs(tr.kinetic_energy).max(), np.ptp(tr.potential_energy), abs(tr.work).max())
    assert error.max() <= 1e-6 * in_play
    # the potential is gravity's, −g·Σ m c: zero in orbit, nonzero where gravity acts
    g = np.asarray(system.model.gravity)
    assert np.any(tr.potential_energy != 0.0) == bool(np.any(g != 0.0))
    # a wrong work history breaks the balance: the check can fail
    assert (np.abs(tr.kinetic_energy + tr.potential_energy - 0.5 * tr.work
                   - tr.kinetic_energy[0] - tr.potential_energy[0]).max() > 100 * error.max())


def test_a_file_without_the_energy_fields_loads_with_nan(tmp_path):
    """Files written before these fields existed still load; the fields are then NaN."""
    system, state = _moving()
    tr = cd.simulate(system, state, duration=0.01, dt=1e-3)
    path = tmp_path / "t.npz"
    tr.save(path)
    with np.load(path) as data:
        old = {k: data[k] for k in data.files if k not in ("potential_energy", "work")}
    np.savez_compressed(tmp_path / "old.npz", **old)
    back = cd.Trajectory.load(tmp_path / "old.npz")
    assert np.all(np.isnan(back.potential_energy)) and np.all(np.isnan(back.work))
    np.testing.assert_array_equal(back.q, tr.q)
    assert cd.Trajectory.load(path).equals(tr)


def test_the_csv_has_the_energy_columns(tmp_path):
    system, state = _moving()
    tr = cd.simulate(system, state, duration=0.01, dt=1e-3)
    tr.to_csv(tmp_path / "t.csv")
    with open(tmp_path / "t.csv") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    assert head[-3:] == ["closure_error", "potential_energy", "work"]    # earlier columns stay
    np.testing.assert_array_equal([float(r[-1]) for r in rows[1:]], tr.work)
