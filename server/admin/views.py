"""Surveys, live counts, CSV export, the report and the researcher preview."""

from __future__ import annotations

from flask import Response, abort, current_app, jsonify, render_template, request
from sqlalchemy import select

from server import study
from server import surveys as survey_store
from server.admin.auth import LogoutForm
from server.admin.blueprint import bp
from server.admin.dashboard import survey_counts
from server.assignment import stimulus_url
from server.db import get_session
from server.errors import ApiError
from server.models import Survey
from server.report.tidy import rows_from_db, to_csv
from server.webapp import index_response


def _docs(survey_id: str) -> survey_store.SurveyDocs:
    found = survey_store.load(get_session(), survey_id)
    if found is None:
        abort(404)
    return found[1]


@bp.get("/")
def surveys():
    session = get_session()
    rows = [(s, survey_counts(session, survey_store.docs_for(s)))
            for s in session.scalars(select(Survey).order_by(Survey.survey_id))]
    return render_template("admin/surveys.html", rows=rows, logout=LogoutForm())


@bp.get("/surveys/<survey_id>")
def dashboard(survey_id: str):
    from server.admin.study_views import StateForm, WithdrawForm
    from server.report.cache import cached

    session = get_session()
    found = survey_store.load(session, survey_id)
    if found is None:
        abort(404)
    survey, docs = found
    return render_template("admin/dashboard.html", docs=docs, counts=survey_counts(session, docs), survey=survey,
                           status=study.status(session, survey), report=cached(session, survey_id),
                           deleted=request.args.get("deleted", type=int), state_form=StateForm(),
                           withdraw_form=WithdrawForm(), logout=LogoutForm())


@bp.get("/api/surveys/<survey_id>/counts")
def counts_json(survey_id: str):
    found = survey_store.load(get_session(), survey_id)
    if found is None:
        raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
    return jsonify(survey_counts(get_session(), found[1]))


@bp.get("/surveys/<survey_id>/export.csv")
def export_csv(survey_id: str):
    from server.admin.exports import maybe_pseudonymised

    _docs(survey_id)
    text = to_csv(maybe_pseudonymised(rows_from_db(get_session(), survey_id)))
    return Response(text, mimetype="text/csv",
                    headers={"Content-Disposition": f'attachment; filename="{survey_id}-responses.csv"'})


def _cached_report(survey_id: str):
    # Computed in a process of its own (server.report.cache), never in this request's thread.
    from server.report import cache

    _docs(survey_id)
    return cache.request(get_session(), survey_id, current_app.config)


@bp.get("/surveys/<survey_id>/report")
def report(survey_id: str):
    row, fresh = _cached_report(survey_id)
    resp = Response(render_template("admin/report.html", survey_id=survey_id, report=row, fresh=fresh,
                                    logout=LogoutForm()))
    if not fresh:
        resp.headers["Refresh"] = "5"
    return resp


@bp.get("/surveys/<survey_id>/report.zip")
def report_zip(survey_id: str):
    row, fresh = _cached_report(survey_id)
    if row is None or row.zip_data is None or not fresh:
        return Response("The report of the current answers is being computed; try again in a few seconds.\n",
                        status=503, mimetype="text/plain", headers={"Retry-After": "5"})
    return Response(row.zip_data, mimetype="application/zip",
                    headers={"Content-Disposition": f'attachment; filename="{survey_id}-report.zip"'})


@bp.get("/surveys/<survey_id>/preview")
def preview(survey_id: str):
    _docs(survey_id)
    return index_response()


@bp.get("/api/surveys/<survey_id>/preview")
def preview_json(survey_id: str):
    found = survey_store.load(get_session(), survey_id)
    if found is None:
        raise ApiError(404, "unknown_survey", f"no published survey {survey_id!r}")
    docs = found[1]
    sets = []
    sections = list(docs.manifest["sections"])
    if docs.manifest.get("training"):
        sections.insert(0, {"section_id": "training", "sets": [docs.manifest["training"]]})
    for sec in sections:
        for st in sec["sets"]:
            kset = docs.key["sets"].get(st["set_id"], {})
            stimuli = []
            for s in st["stimuli"]:
                k = docs.key["stimuli"][s["stimulus_id"]]
                stimuli.append({"stimulus_id": s["stimulus_id"], "variant": k["variant"],
                                "method": k.get("method", k["variant"]), "params": k.get("params") or {},
                                "url": stimulus_url(s["stimulus_id"]),
                                "is_ground_truth": bool(k.get("is_ground_truth"))})
            sets.append({"section_id": sec["section_id"], "set_id": st["set_id"], "clip": kset.get("clip"),
                         "priority": kset.get("priority"), "stimuli": stimuli})
    return jsonify({"sets": sets})
