"""Layer 1: every MJCF compiles and steps 1 s of random control with no MuJoCo warning (menagerie's test)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from dm_control import mjcf

from khepera_emo.arena import model as model_lib
from khepera_emo.config import WorldConfig


def _step_randomly(model: mujoco.MjModel, seconds: float = 1.0) -> mujoco.MjData:
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    low, high = -15.0, 15.0  # wheel speeds up to full speed, rad/s
    for _ in range(int(seconds / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(low, high, model.nu)
        mujoco.mj_step(model, data)
    return data


def _assert_no_warnings(data: mujoco.MjData) -> None:
    counts = {mujoco.mjtWarning(i).name: int(data.warning[i].number) for i in range(len(data.warning))}
    assert not any(counts.values()), counts


@pytest.mark.parametrize("path", [model_lib.ROBOT_XML, model_lib.ARENA_XML])
def test_each_file_compiles_and_steps(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    _assert_no_warnings(_step_randomly(model))


def test_world_model_compiles_and_steps():
    model = model_lib.compile_mjcf(model_lib.build_world_mjcf(WorldConfig().control_dt))
    data = _step_randomly(model)
    _assert_no_warnings(data)
    assert np.all(np.isfinite(data.qpos))


def test_layout_matches_spec_sensor_poses():
    model = model_lib.compile_mjcf(model_lib.build_world_mjcf(0.05))
    layout = model_lib.read_layout(model, 5)
    spec_mm = [(9.5, 23), (18, 17.5), (24.5, 5.5), (24.5, -5.5), (18, -17.5), (9.5, -23), (-23, -9.5), (-23, 9.5)]
    spec_deg = [90, 45, 0, 0, -45, -90, 180, 180]
    np.testing.assert_allclose(layout.sensor_xy * 1000, spec_mm, atol=1e-9)
    yaw = np.degrees(layout.sensor_yaw)
    np.testing.assert_allclose(np.cos(np.radians(yaw - spec_deg)), 1.0, atol=1e-12)
    assert layout.n_substeps == 5
    assert layout.n_lamps == 3
    assert layout.robot_radius == pytest.approx(0.0275)


def test_contact_history_layout_reads_each_substep():
    """The history indices the world reads hold the bump sensor's value of every substep."""
    model = model_lib.compile_mjcf(model_lib.build_world_mjcf(0.05))
    layout = model_lib.read_layout(model, 5)
    data = mujoco.MjData(model)
    model_lib.write_pose(data.qpos[None], layout, [0], [[0.5 - 0.0275 - 0.01, -0.25, 0.0]])  # 10 mm off the east wall
    data.ctrl[layout.actuators] = 0.1  # m/s: full speed, facing the wall
    seen = []
    for _ in range(12):
        mujoco.mj_step(model, data, 5)
        seen.append(data.history[layout.contact_history[0]].copy())
    seen = np.array(seen)
    # Once in contact, every substep's sample shows it; before, none does; and the onset falls mid-step.
    assert seen[0].max() == 0 and seen[-1].min() > 0
    onset = np.flatnonzero(seen.max(axis=1) > 0)[0]
    assert 0 < onset < 11
    assert data.sensordata[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "khepera/bump")] > 0


def test_missing_model_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.xml"):
        model_lib.load_robot_mjcf(tmp_path / "nowhere.xml")


def test_malformed_model_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><geom type='box'</worldbody>")
    with pytest.raises(ValueError, match="bad.xml"):
        model_lib.load_arena_mjcf(bad)


def test_arena_without_lamps_is_rejected(tmp_path):
    path = tmp_path / "empty.xml"
    path.write_text("<mujoco><worldbody><geom name='floor' type='plane' size='1 1 1'/></worldbody></mujoco>")
    with pytest.raises(ValueError, match="lamp_0"):
        model_lib.load_arena_mjcf(path)


def test_control_dt_must_be_a_multiple_of_the_timestep():
    with pytest.raises(ValueError, match="control_dt=0.055"):
        model_lib.build_world_mjcf(0.055)


def test_arena_uses_its_own_options_not_composers():
    arena = mjcf.from_path(str(model_lib.ARENA_XML))
    model = model_lib.compile_mjcf(model_lib.build_world_mjcf(0.05))
    assert model.opt.timestep == float(arena.option.timestep) == 0.01
    assert model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert model.opt.noslip_iterations == 0


def test_the_behaviours_sensor_angles_are_the_models():
    """behaviours.SENSOR_ANGLES is read from models/khepera.xml; the compiled model's axes agree to 1e-15 rad."""
    from khepera_emo import behaviours

    model = model_lib.compile_mjcf(model_lib.build_world_mjcf(0.05))
    layout = model_lib.read_layout(model, 5)
    np.testing.assert_allclose(behaviours.SENSOR_ANGLES, layout.sensor_yaw, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(np.degrees(behaviours.SENSOR_ANGLES)[[0, 2, 5, 6]], [90, 0, -90, 180])
