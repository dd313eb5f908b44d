"""Checking and showing a plan: playback, simulated validation, rendering (and its GL backend), export."""
