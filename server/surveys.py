"""Published surveys as the request handlers need them: parsed manifest and key, cached per bundle digest."""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass

from sqlalchemy import select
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


# survey_id, bundle digest -> parsed documents. A replaced bundle has a new digest: a new entry, never a stale one.
_CACHE: dict[tuple[str, str], SurveyDocs] = {}
_CACHE_MAX = 64
_LOCK = threading.Lock()  # gthread workers share the cache


def _remember(survey: Survey) -> SurveyDocs:
    key = (survey.survey_id, survey.bundle_sha256)
    docs = _CACHE.get(key)
    if docs is None:
        docs = SurveyDocs(survey.survey_id, json.loads(survey.manifest_json), json.loads(survey.key_json))
        with _LOCK:
            if len(_CACHE) >= _CACHE_MAX:
                _CACHE.pop(next(iter(_CACHE)))
            _CACHE[key] = docs
    return docs


def docs_for(survey: Survey) -> SurveyDocs:
    return _remember(survey)


def docs(session: Session, survey_id: str) -> SurveyDocs | None:
    """The survey's parsed documents, reading only the digest from the database once they are cached.

    A request needs the manifest on every call; loading its 40 KB of JSON (and the key's) from the database and
    hashing it for the cache each time was most of a ranking PUT's cost.
    """
    digest = session.scalar(select(Survey.bundle_sha256).where(Survey.survey_id == survey_id))
    if digest is None:
        return None
    cached = _CACHE.get((survey_id, digest))
    if cached is not None:
        return cached
    survey = session.get(Survey, survey_id)
    return None if survey is None else _remember(survey)


def load(session: Session, survey_id: str) -> tuple[Survey, SurveyDocs] | None:
    survey = session.get(Survey, survey_id)
    if survey is None:
        return None
    return survey, docs_for(survey)
