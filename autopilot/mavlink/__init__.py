"""The autopilot's wire side: commands decoded into typed requests, the mission and parameter
protocols, telemetry, camera messages and the plant link. Pure, except the plant link's socket."""
