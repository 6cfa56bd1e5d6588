"""Sensor models and sensing algorithms (force/torque helpers, contact location)."""
