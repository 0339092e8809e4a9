"""Verification: checks of trajectories against a spec, reports, visualisation, the CLI.

May use ``ctc`` and ``ur5e``; nothing imports it.
"""

__all__: list[str] = []
