"""Tuning controllers from preferences: GLISp (Eq. 17-26 of the AR10 paper), preference sources, sessions."""
