"""Node parameters: profiles load as ROS 2 params files, firmware names, ranges, refusals.

Why: a ROS user configures the graph with ``--params-file`` and ``-p``; a wrong value must be
refused before anything flies, with a message naming it, and the launcher's params file must
reproduce the RunConfig exactly (the determinism contract starts there).
"""

import dataclasses
from pathlib import Path

import pytest
import yaml

from crazyflie_sil.config import load_config
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import default_params
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.nodes.commander import CommanderNode
from crazyflie_sil.nodes.controller import ControllerNode
from crazyflie_sil.nodes.params import run_params_yaml
from crazyflie_sil.nodes.plant import PlantNode
from crazyflie_sil.nodes.recorder import RecorderNode
from crazyflie_sil.nodes.sensors import SensorsNode
from crazyflie_sil.nodes.testing import private_domain, ros_context
from crazyflie_sil.paths import profile_path

pytestmark = [pytest.mark.graph,
              pytest.mark.filterwarnings("ignore:module 'sre_:DeprecationWarning")]


@pytest.fixture
def context():
    with private_domain() as domain, ros_context(domain) as ctx:
        yield ctx


def _node(cls, context, *args: str):
    return cls(context=context, use_global_arguments=False, cli_args=["--ros-args", *args])


@pytest.mark.parametrize("profile", ["lab4", "sysid"])
def test_profiles_load_as_params_files(context, profile):
    node = _node(PlantNode, context, "--params-file", str(profile_path(profile)))
    try:
        cfg = load_config(profile)
        assert node.plant.params == cfg.vehicle
        assert node.get_parameter("vehicle.integrator").value == cfg.vehicle.integrator
        assert node.get_namespace() == "/cf1"
        desc = node.describe_parameter("vehicle.mass")
        assert desc.read_only and desc.floating_point_range
    finally:
        node.destroy_node()


def test_controller_declares_every_firmware_parameter(context):
    node = _node(ControllerNode, context, "-p", "firmware_variant:=2026.08",
                 "-p", "posCtlPid.xKp:=2.5", "-p", "pid_rate.roll_kd:=2.0", "-p", "plan:=B")
    try:
        names = {p.name for p in node._parameters.values()}
        assert set(default_params("2026.08")) <= names
        assert node.get_parameter("posCtlPid.xKp").value == 2.5
        # plan B's gains are the defaults unless a parameter says otherwise
        assert node.get_parameter("posCtlPid.yKp").value == load_plan("B").gains["posCtlPid.yKp"]
        assert node.firmware_params["pid_rate.roll_kd"] == 2.0
        assert node.onboard.fc.params["posCtlPid.xKp"] == 2.5
        assert node.describe_parameter("posCtlPid.thrustBase").floating_point_range[0].step == 1
    finally:
        node.destroy_node()


@pytest.mark.parametrize(("args", "name"), [
    (["-p", "vehicle.mass:=1"], "vehicle.mass"),                      # integer for a float
    (["-p", "vehicle.mass:=-0.5"], "vehicle.mass"),                   # out of range
    (["-p", "vehicle.dt:=0.0"], "vehicle.dt"),
    (["-p", "vehicle.integrator:=verlet"], "vehicle.integrator"),
    (["-p", "real_time_factor:=-1.0"], "real_time_factor"),
    (["-p", "plan:=Z"], "plan"),
])
def test_plant_refuses_bad_values_naming_them(context, args, name):
    with pytest.raises(ConfigError) as info:
        _node(PlantNode, context, *args)
    assert name in str(info.value)


@pytest.mark.parametrize(("args", "name"), [
    (["-p", "posCtlPid.thrustBase:=36000"], "posCtlPid.thrustBase"),    # int for a float
    (["-p", "posCtlPid.thrustBase:=36000.5"], "posCtlPid.thrustBase"),  # not a uint16
    (["-p", "posCtlPid.thrustBase:=70000.0"], "posCtlPid.thrustBase"),
    (["-p", "posCtlPid.rpLimit:=0.0"], "posCtlPid.rpLimit"),
    (["-p", "firmware_variant:=2020.01"], "firmware_variant"),
])
def test_controller_refuses_bad_values_naming_them(context, args, name):
    with pytest.raises(ConfigError) as info:
        _node(ControllerNode, context, *args)
    assert name in str(info.value)


@pytest.mark.parametrize("cls", [PlantNode, SensorsNode, ControllerNode, CommanderNode,
                                 RecorderNode])
def test_every_node_refuses_a_plant_step_but_2_or_1_ms(context, tmp_path, cls):
    with pytest.raises(ConfigError) as info:
        _node(cls, context, "-p", "vehicle.dt:=0.0013", "-p", f"out:={tmp_path / 'bag'}")
    assert info.value.field == "vehicle.dt"


def test_main_exits_2_with_the_name_of_a_bad_parameter(capsys):
    from crazyflie_sil.nodes.controller import main

    with private_domain() as domain:
        import os

        os.environ["ROS_DOMAIN_ID"] = str(domain)
        assert main(["controller", "--ros-args", "-p", "pid_rate.roll_kd:=1"]) == 2
    assert "pid_rate.roll_kd" in capsys.readouterr().err


def test_launcher_params_reproduce_the_run_config(context, tmp_path: Path):
    """run_params_yaml → nodes → RunConfig equal to the one given (as the recorder sees it)."""
    plan = load_plan("A")
    cfg = load_config("sysid", "2021.06", 7, {"vehicle.mass": 0.03, "posCtlPid.zKi": 0.5,
                                              "sensing.rate_std_deg_s": 1.5}, plan.gains)
    plan_file = tmp_path / "plan.yaml"
    plan_file.write_text(yaml.safe_dump(plan.to_dict()))
    params = tmp_path / "run.yaml"
    params.write_text(yaml.safe_dump(run_params_yaml(cfg, str(plan_file), {})))
    node = _node(RecorderNode, context, "--params-file", str(params),
                 "-p", f"out:={tmp_path / 'bag'}")
    try:
        assert node.cfg.to_dict() == cfg.to_dict()
        assert node.plan.to_dict() == plan.to_dict()
        assert dataclasses.asdict(node.cfg.vehicle) == dataclasses.asdict(cfg.vehicle)
    finally:
        node.close()
        node.destroy_node()


def test_recorder_needs_an_output(context):
    with pytest.raises(ConfigError, match="out"):
        _node(RecorderNode, context)


@pytest.mark.parametrize(("cls", "args", "hint"), [
    (ControllerNode, ["-p", "posCtlPid.xKpp:=2.0"], "posCtlPid.xKp"),
    (SensorsNode, ["-p", "sensing.position_sd:=0.0"], "sensing.position_std"),
    (PlantNode, ["-p", "vehicel.mass:=0.03"], "vehicle.mass"),
])
def test_a_mistyped_parameter_name_is_refused_with_a_hint(context, cls, args, hint):
    """ROS ignores an override nobody declares: the node would fly the default gain."""
    from crazyflie_sil.nodes.params import check_parameter_names

    node = _node(cls, context, *args)
    try:
        with pytest.raises(ConfigError, match=f"did you mean {hint}") as info:
            check_parameter_names(node)
        assert info.value.field == args[1].split(":=")[0]
    finally:
        node.destroy_node()


def test_every_name_of_the_launchers_params_file_is_known(context, tmp_path: Path):
    """The params file every node gets holds the other nodes' names too: all accepted."""
    from crazyflie_sil.launch import write_run_files
    from crazyflie_sil.nodes.params import check_parameter_names

    plan = load_plan("A")
    params = write_run_files(load_config("sysid", None, 0, None, plan.gains), plan, tmp_path,
                             {"record": True})
    for cls in (PlantNode, SensorsNode, ControllerNode, CommanderNode):
        node = _node(cls, context, "--params-file", str(params))
        try:
            check_parameter_names(node)
        finally:
            node.destroy_node()


def test_a_malformed_params_file_is_one_line_exit_2(tmp_path, capsys):
    from crazyflie_sil.nodes.controller import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("/**: {ros__parameters: [\n")
    assert main(["controller", "--ros-args", "--params-file", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad ROS arguments" in err and "Traceback" not in err


def test_a_node_started_alone_says_what_it_waits_for(context, monkeypatch):
    """``sensors`` alone waited for ever without a word (issue 12, item 11)."""
    from rclpy.executors import SingleThreadedExecutor

    from crazyflie_sil.nodes import base
    from crazyflie_sil.nodes.testing import spin_until

    monkeypatch.setattr(base, "WAIT_NOTICE_S", 0.05)
    node = _node(SensorsNode, context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    try:
        spin_until(ex, lambda: node._next_notice > 0.05, timeout_s=30.0,
                   what="the waiting notice")
        assert node._next_notice == 0.1  # said once, next after twice as long
    finally:
        ex.remove_node(node)
        node.destroy_node()


@pytest.mark.parametrize("cls", [PlantNode, SensorsNode, ControllerNode, CommanderNode,
                                 RecorderNode])
def test_every_parameter_a_node_declares_is_a_known_name(context, tmp_path, cls):
    """``config.NODE_PARAMETERS`` is kept by hand: a parameter a node declares but the list
    lacks would make every other node refuse the shared params file."""
    from rclpy.node import Node

    from crazyflie_sil.config import known_parameter_names

    plain = Node("plain", context=context)  # rclpy's own parameters, declared by every node
    builtin = set(plain._parameters)
    plain.destroy_node()
    node = _node(cls, context, "-p", f"out:={tmp_path / 'bag'}")
    try:
        assert set(node._parameters) - builtin - known_parameter_names() == set()
    finally:
        node.destroy_node()


def test_rclpys_own_parameters_are_accepted(context):
    from crazyflie_sil.nodes.params import check_parameter_names

    node = _node(SensorsNode, context, "-p", "start_type_description_service:=false")
    try:
        check_parameter_names(node)
    finally:
        node.destroy_node()
