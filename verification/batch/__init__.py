"""Batches beyond one process: random-task campaigns and many-file verification, on local
processes or a Ray cluster."""

from __future__ import annotations

from ctc.core.lazy import lazy_exports

_HOMES = {
    "CampaignSettings": "verification.batch.tasks",
    "CampaignTask": "verification.batch.tasks",
    "TaskRecord": "verification.batch.records",
    "CampaignTally": "verification.batch.summary",
    "run_campaign": "verification.batch.campaign",
    "EngineKind": "verification.batch.engine",
    "make_engine": "verification.batch.engine",
    "FileCheck": "verification.batch.files",
    "verify_files": "verification.batch.files",
}

__all__ = sorted(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
