"""cropwing ground side: survey planner, MAVLink client, fly/replay/report tools."""
