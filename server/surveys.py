"""Published surveys as the request handlers need them: parsed manifest and key, cached per bundle digest."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache

from sqlalchemy.orm import Session

from server.models import Survey


@dataclass(frozen=True)
class SurveyDocs:
    survey_id: str
    manifest: dict
    key: dict

    @property
    def labels(self) -> list[str]:
        return list(self.manifest["labels"])

    def set_index(self) -> dict[str, tuple[dict, dict]]:
        """set_id -> (section, set) of the manifest, training excluded."""
        return {st["set_id"]: (sec, st) for sec in self.manifest["sections"] for st in sec["sets"]}


@lru_cache(maxsize=64)
def _parse(survey_id: str, bundle_sha256: str, manifest_json: str, key_json: str) -> SurveyDocs:
    # Keyed by the bundle digest: a replaced bundle is a new cache entry, never a stale one.
    return SurveyDocs(survey_id, json.loads(manifest_json), json.loads(key_json))


def docs_for(survey: Survey) -> SurveyDocs:
    return _parse(survey.survey_id, survey.bundle_sha256, survey.manifest_json, survey.key_json)


def load(session: Session, survey_id: str) -> tuple[Survey, SurveyDocs] | None:
    survey = session.get(Survey, survey_id)
    if survey is None:
        return None
    return survey, docs_for(survey)
