"""cropwing autopilot: the flight software process (MAVLink vehicle, navigator, guidance, control)."""
