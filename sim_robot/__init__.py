"""The simulated home: pybullet apartment built from a household, the resident living a day,
the activity-recognition stand-in, the stand-in robot with its sensors, and the household clock.

    from sim_robot.sim import HomeSim           # the core: no bus dependency
    from sim_robot.bridge import SimService     # the same on the bus (`hearth run sim`)

See sim_robot/README.md.
"""
