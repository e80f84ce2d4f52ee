"""Tests of autopilot.control: controllers, QP back ends, the offline design and its CLI."""
