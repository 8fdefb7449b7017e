"""Batched simulation of N perturbed plants at once (filled below)."""
