"""Gait events, cycles, spatiotemporal parameters, bone lengths and normative comparison."""
