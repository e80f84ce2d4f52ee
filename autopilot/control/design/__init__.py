"""Offline controller design (may import `sim`): trim/linearise, LMI gain, tube sets, terminal sets."""
