"""Clip generation: simulators in, labelled clip folders out."""
