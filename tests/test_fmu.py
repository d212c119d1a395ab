"""FMU export: the FMU built by ``swashplate fmu`` (pythonfmu), simulated with fmpy, gives the same 0 -> 18 deg
step as ``run_step`` (the library's own simulation), with the config's parameters."""

from __future__ import annotations

import numpy as np
import pytest

from swashplate.cli import main
from swashplate.experiments.step import run_step
from swashplate.params import load_parameters, template_with_values
from swashplate.solve import SolverOptions

fmpy = pytest.importorskip("fmpy")
pytestmark = pytest.mark.slow

DURATION = 0.1
STEP = 1e-3


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    cfg = d / "mine.toml"
    # a lever of 0.09 m: the FMU must carry the config's parameters, not the paper's
    cfg.write_text(template_with_values({"swash_plate.lever_m": 0.09}, "test"))
    out = d / "mechanism.fmu"
    assert main(["fmu", "--out", str(out), "--config", str(cfg)]) == 0
    return cfg, out


def _simulate(fmu, command_deg=18.0):
    names = ("angle_command_deg", "load_moment_nm", "piezo_force_n")
    inp = np.array([(0.0, command_deg, 0.0, 0.0), (1.0, command_deg, 0.0, 0.0)],
                   dtype=[("time", float)] + [(n, float) for n in names])
    return fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=DURATION, step_size=STEP, output_interval=STEP,
                             input=inp, output=["swash_angle_deg", "motor_current_a", "drive_force_n",
                                                "stiffness_n_per_m"])


def test_fmu_model_description(built):
    _, fmu = built
    md = fmpy.read_model_description(str(fmu))
    assert md.fmiVersion == "2.0" and md.coSimulation is not None
    causality = {v.name: v.causality for v in md.modelVariables}
    for name in ("angle_command_deg", "load_moment_nm", "piezo_force_n"):
        assert causality[name] == "input"
    for name in ("swash_angle_deg", "motor_current_a", "drive_force_n", "stiffness_n_per_m"):
        assert causality[name] == "output"


def test_fmu_step_matches_run_step(built):
    cfg, fmu = built
    params = load_parameters(cfg)
    r = _simulate(fmu)
    run = run_step(params, target_deg=18.0, duration_s=DURATION,
                   options=SolverOptions(progress=False, sample_rate_hz=1 / STEP))
    t = r["time"]
    ref = np.interp(t, run.result.time_s, run.result["swash_angle_deg"])
    # the whole trace within 1e-3 of the step (18 deg), and the step really happens
    assert np.max(np.abs(r["swash_angle_deg"] - ref)) <= 1e-3 * 18.0
    assert r["swash_angle_deg"][-1] == pytest.approx(18.0, abs=0.5)
    cur = np.interp(t, run.result.time_s, run.result["motor_current_a"])
    assert np.max(np.abs(r["motor_current_a"][1:] - cur[1:])) <= 1e-3 * np.max(np.abs(cur))
    k = np.interp(t, run.result.time_s, run.result["stiffness_n_per_m"])
    np.testing.assert_allclose(r["stiffness_n_per_m"][1:], k[1:], rtol=1e-3)
    # and it is the config's mechanism: the paper's lever gives a different trace
    paper = run_step(params.replaced(**{"swash_plate.lever_m": 0.10}), target_deg=18.0, duration_s=DURATION,
                     options=SolverOptions(progress=False, sample_rate_hz=1 / STEP))
    other = np.interp(t, paper.result.time_s, paper.result["swash_angle_deg"])
    assert np.max(np.abs(other - ref)) > 10 * np.max(np.abs(r["swash_angle_deg"] - ref))


def test_fmu_out_must_be_an_fmu_file(tmp_path, capsys):
    assert main(["fmu", "--out", str(tmp_path / "mechanism.zip")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out") and ".fmu" in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())




def test_fmu_holds_changed_inputs_like_the_library(built):
    """A load-moment and piezo-force step at t = 0.05 s: the FMU (inputs held between communication points, the
    system re-assembled on a change) follows the library's simulation of the same step inputs."""
    from swashplate.solve import simulate
    from swashplate.systems.models.electromechanical import MechanismInputs, build_electromechanical
    from swashplate.systems.signals import Signal

    cfg, fmu = built
    params = load_parameters(cfg)
    dtype = [("time", float), ("angle_command_deg", float), ("load_moment_nm", float), ("piezo_force_n", float)]
    inp = np.array([(0.0, 5.0, 0.0, 0.0), (0.05, 5.0, 0.0, 0.0), (0.05, 5.0, -200.0, 1000.0),
                    (1.0, 5.0, -200.0, 1000.0)], dtype=dtype)
    r = fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=DURATION, step_size=STEP, output_interval=STEP,
                          input=inp, output=["swash_angle_deg", "drive_force_n", "stiffness_n_per_m"])
    system = build_electromechanical(params, MechanismInputs(
        Signal.constant(np.radians(5.0)), Signal.steps([0.0, 0.05], [0.0, -200.0]),
        Signal.steps([0.0, 0.05], [0.0, 1000.0])))
    res = simulate(system, DURATION, SolverOptions(progress=False, sample_rate_hz=1 / STEP))
    t = r["time"]
    at_event = np.isclose(t, 0.05)  # fmpy samples the output before it applies the input of that instant
    for name in ("swash_angle_deg", "drive_force_n", "stiffness_n_per_m"):  # the FMU's names are the library's
        ref = np.interp(t, res.time_s, res[name])
        err = np.abs(r[name] - ref)[~at_event]
        assert np.max(err) <= 1e-3 * np.max(np.abs(ref)), name
    k = np.interp(t, res.time_s, res["stiffness_n_per_m"])
    assert k[-1] > 1.05 * k[t < 0.05][-1]  # the piezo force raised the preload and so the stiffness
