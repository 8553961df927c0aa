"""Reference grasping scenarios."""

from .flask import WhirlingFlask, whirling_flask

__all__ = ["WhirlingFlask", "whirling_flask"]
