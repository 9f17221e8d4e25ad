"""sim: the simulated home (pybullet apartment, resident, activity stand-in, robot, sensors) on the bus.

The code lives in sim_robot/ (the core has no bus dependency; sim_robot/bridge.py is the wiring);
this file only lets `hearth run sim` find it. The contract is in sim_robot/bridge.py's docstring.
"""

from sim_robot.bridge import SimService, SimServiceConfig

SERVICE = SimService
__all__ = ["SERVICE", "SimService", "SimServiceConfig"]
