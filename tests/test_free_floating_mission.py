"""The keys of a free-floating servicer in a mission file: the base, the arm's masses, the frame of the
targets and the quiet-base search, each with its message."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from hyperik.cli.main import main
from hyperik.dynamics.mass import cylinder_inertia
from hyperik.mission import MissionError, load_mission, load_mission_dict

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
FREE = MISSIONS / "truss_20dof_free.yaml"


def free_mission() -> dict:
    return yaml.safe_load(FREE.read_text())


def problems(tmp_path: Path, change) -> list[str]:
    data = free_mission()
    change(data)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(MissionError) as info:
        load_mission(path)
    lines = str(info.value).splitlines()
    assert all(line.startswith(f"{path}: ") for line in lines)
    return [line[len(f"{path}: "):] for line in lines]


def test_the_free_floating_truss_mission_loads_its_masses():
    m = load_mission(FREE)
    assert m.free_floating and m.targets_frame == "inertial"
    mass = m.mass
    assert mass.base_mass_kg == 1200.0 and mass.payload_kg == 2.0
    np.testing.assert_array_equal(mass.base_com_m, [-0.7, 0.0, 0.0])
    np.testing.assert_array_equal(mass.base_inertia_kgm2, np.diag([288, 340, 340]))
    np.testing.assert_array_equal(mass.link_mass_kg, np.full(10, 3.0))
    np.testing.assert_allclose(mass.link_inertia_kgm2, np.broadcast_to(cylinder_inertia(3.0, 0.0225, 0.15),
                                                                       (10, 3, 3)))
    assert mass.total_mass_kg == 1232.0
    # the same truss and nodes as the fixed-base mission
    fixed = load_mission(MISSIONS / "truss_20dof.yaml")
    assert fixed.mass is None and fixed.targets_frame == "base"
    assert fixed.environment == m.environment
    np.testing.assert_array_equal([n.p_tip for n in fixed.nodes], [n.p_tip for n in m.nodes])


def test_masses_per_link_a_full_inertia_and_a_given_link_inertia(tmp_path):
    data = free_mission()
    data["manipulator"]["link_mass_kg"] = [float(k) for k in range(1, 11)]
    data["manipulator"]["link_inertia_kgm2"] = [0.001, 0.006, 0.006]
    data["base"]["inertia_kgm2"] = [[96, 2, 0], [2, 113.3, 0], [0, 0, 113.3]]
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    mass = load_mission(path).mass
    np.testing.assert_array_equal(mass.link_mass_kg, np.arange(1.0, 11.0))
    np.testing.assert_array_equal(mass.link_inertia_kgm2[4], np.diag([0.001, 0.006, 0.006]))
    assert mass.base_inertia_kgm2[0, 1] == 2.0


@pytest.mark.parametrize("change, expected", [
    (lambda d: d["base"].pop("mass_kg"), "base.mass_kg: required key is missing (with free_floating: true)"),
    (lambda d: d["base"].pop("inertia_kgm2"),
     "base.inertia_kgm2: required key is missing (with free_floating: true)"),
    (lambda d: d["base"].pop("free_floating"), "base.free_floating: required key is missing"),
    (lambda d: d["manipulator"].pop("link_mass_kg"),
     "manipulator.link_mass_kg: required key is missing (with base.free_floating: true)"),
    (lambda d: d["manipulator"].update(link_mass_kg=[1, 2, 3]),
     "manipulator.link_mass_kg: expected one mass or 10 (one per link), got 3"),
    (lambda d: d["manipulator"].update(link_mass_kg=[1, -2]),
     "manipulator.link_mass_kg: every mass must be a number greater than 0 (kg), got [1, -2]"),
    (lambda d: d["manipulator"].update(payload_kg=-1), "manipulator.payload_kg: must be 0 or more, got -1"),
    (lambda d: d["base"].update(mass_kg=0), "base.mass_kg: must be greater than 0, got 0"),
    (lambda d: d["base"].update(inertia_kgm2=[1, 1, 5]),
     ("base.inertia_kgm2: no rigid body has these principal moments: the two smaller (1, 1) must add up to at "
      "least the largest (5)")),
    (lambda d: d["base"].update(inertia_kgm2=[[1, 0, 0], [0, 1, 0], [0.5, 0, 1]]),
     "base.inertia_kgm2: must be a symmetric matrix, but row 1 column 3 is 0 and row 3 column 1 is 0.5"),
    (lambda d: d["base"].update(inertia_kgm2=[1, 2]),
     "base.inertia_kgm2: must be 3 principal moments [Ixx, Iyy, Izz] or a 3 x 3 matrix (kg m^2), got [1, 2]"),
    (lambda d: d["manipulator"].update(link_inertia_kgm2=[0, 1, 1]),
     "manipulator.link_inertia_kgm2: its principal moments must be positive, got [0.0, 1.0, 1.0]"),
    (lambda d: d["base"].update(com=[0, 0, 0]), "base.com: unknown key (did you mean 'com_m'?)"),
    (lambda d: d["trajectory"].update(targets_frame="world"),
     "trajectory.targets_frame: must be 'base' or 'inertial', got 'world'"),
    (lambda d: d["base"].update(free_floating=False) or d["optimize"].update(base_attitude=True),
     "optimize.base_attitude: needs a free-floating base (base.free_floating: true)"),
    (lambda d: d["optimize"].update(base_attitude_weight_m_per_deg=0.02),
     "optimize.base_attitude_weight_m_per_deg: used only with base_attitude: true"),
    (lambda d: d["optimize"].update(joint_motion_weight_m_per_deg=0.01),
     "optimize.joint_motion_weight_m_per_deg: used only with base_attitude: true"),
    (lambda d: d["optimize"].update(base_attitude=True, joint_motion_weight_m_per_deg=-1),
     "optimize.joint_motion_weight_m_per_deg: must be 0 or more, got -1"),
    (lambda d: d["optimize"].update(base_attitude=True, joint_motion_weight_m_per_deg="much"),
     "optimize.joint_motion_weight_m_per_deg: must be a number, got 'much'"),
])
def test_each_mistake_has_its_message(tmp_path, change, expected):
    assert problems(tmp_path, change) == [expected]


def test_the_free_truss_mission_starts_and_ends_stowed_and_weighs_joint_motion():
    """The approach and the retreat are planned on a floating base: the mission file gives both, as the
    fixed-base truss mission does, and the quiet-base search's trade-off loads (0, the quietest, by default)."""
    m = load_mission(FREE)
    fixed = load_mission(MISSIONS / "truss_20dof.yaml")
    np.testing.assert_array_equal(m.start_q_rad, fixed.start_q_rad)
    np.testing.assert_array_equal(m.end_q_rad, fixed.end_q_rad)
    assert m.optimize.joint_motion_weight_m_per_deg == 0.0
    data = free_mission()
    data["optimize"].update(base_attitude=True, joint_motion_weight_m_per_deg=0.004)
    assert load_mission_dict(data, str(FREE)).optimize.joint_motion_weight_m_per_deg == 0.004


def test_a_fixed_base_keeps_todays_meaning(tmp_path):
    data = free_mission()
    data["base"]["free_floating"] = False
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    m = load_mission(path)
    assert m.mass is None and not m.free_floating


def test_the_command_line_refuses_a_bad_base_with_status_2(tmp_path, capsys):
    data = copy.deepcopy(free_mission())
    data["base"]["inertia_kgm2"] = [1, 1, 5]
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: base.inertia_kgm2: no rigid body" in err and "Traceback" not in err
