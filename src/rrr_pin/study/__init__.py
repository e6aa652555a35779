"""The paper's study (`rrr-pin reproduce`) and its figures."""

from .paper import reproduce, scenarios

__all__ = ["reproduce", "scenarios"]
