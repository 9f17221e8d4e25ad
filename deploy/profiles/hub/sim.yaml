# The simulated home instead of a real one (docker compose --profile hub --profile sim): resident,
# robot, sensors, clock and activity stand-in (sim_robot/bridge.py has the contract).
router: tcp/hub-router:7447
household: builtin
speed: 120            # household seconds per wall second
