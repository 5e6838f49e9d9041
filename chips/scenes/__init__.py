"""Scenes: build particles and walls for the engine, run the phases, collect the metrics."""
