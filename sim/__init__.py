"""cropwing plant simulator: 6-DOF fixed-wing aircraft, atmosphere, wind, sensors, MAVLink HIL server."""
