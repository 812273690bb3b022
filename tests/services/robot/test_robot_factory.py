"""`open_robot` / `make_robot` pick the implementation the configuration asks for."""

from __future__ import annotations

import pytest

from services.robot.driver.pioneer import PioneerRobot
from services.robot.factory import make_robot, open_robot
from services.robot.interface import BaseCommand
from services.robot.sim.in_process import SimRobot
from tests.services.robot.conftest import fast_config


@pytest.mark.parametrize("url", ["sim", "sim+pty"])
def test_port_url_sim_drives_an_embedded_simulator_through_the_real_link(url):
    robot = open_robot(fast_config(port_url=url))
    try:
        assert isinstance(robot, PioneerRobot) and robot.url != url
        assert robot.get_observation().connected
        assert robot.send_action(BaseCommand(0.0, 0.0)) == BaseCommand(0.0, 0.0)
    finally:
        robot.close()
    # close() stopped the embedded simulator too: nothing answers at that URL any more.
    again = PioneerRobot(
        fast_config(connect_timeout_secs=0.5, sync_attempts=1, sync_timeout_secs=0.1), url=robot.url
    )
    with pytest.raises(ConnectionError):
        again.connect()


def test_robot_type_sim_is_the_in_process_simulator():
    robot = make_robot(fast_config(robot_type="sim"))
    assert isinstance(robot, SimRobot) and not robot.is_connected
    with robot:
        assert robot.get_observation().connected
    assert not robot.is_connected
