"""Hearth: proactive household assistance (SLaTe-PRO on Zenoh)."""

__version__ = "0.1.0"
