"""The handover motion database: build it from passer → receiver clips, save and load it, and
synthesise the receiver's motion for an observed passer (``mmm handover``)."""

from ._mmm import Database

__all__ = ["Database"]
