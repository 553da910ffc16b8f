"""The researcher's study actions on the dashboard: open, pause or close a survey, and delete a participant who
withdrew (after a confirmation page). Each is a CSRF-protected POST; the same as ``jitterlab survey`` and
``jitterlab participant delete``."""

from __future__ import annotations

from flask import abort, redirect, render_template, url_for
from flask_wtf import FlaskForm
from sqlalchemy import func, select
from wtforms import HiddenField, StringField
from wtforms.validators import AnyOf, DataRequired, Length

from server import study, withdraw
from server.admin.auth import LogoutForm
from server.admin.blueprint import bp
from server.db import get_session, writing
from server.models import Participant, Survey

# The dashboard's buttons, as verbs, and the state each sets.
ACTIONS = {"open": "open", "pause": "paused", "close": "closed"}


class StateForm(FlaskForm):
    action = HiddenField(validators=[DataRequired(), AnyOf(list(ACTIONS))])


class WithdrawForm(FlaskForm):
    prolific_pid = StringField("Prolific id", validators=[DataRequired(), Length(max=200)])
    confirm = HiddenField()


def _survey(survey_id: str) -> Survey:
    survey = get_session().get(Survey, survey_id)
    if survey is None:
        abort(404)
    return survey


@bp.post("/surveys/<survey_id>/state")
def set_state(survey_id: str):
    _survey(survey_id)
    form = StateForm()
    if not form.validate_on_submit():
        abort(400)
    session = get_session()
    session.rollback()
    with writing():
        study.set_state(session, survey_id, ACTIONS[form.action.data])
        session.commit()
    return redirect(url_for("admin.dashboard", survey_id=survey_id))


@bp.post("/surveys/<survey_id>/withdraw")
def withdraw_participant(survey_id: str):
    """First POST: a page that says what will be deleted and asks again; the second (``confirm=yes``) deletes."""
    _survey(survey_id)
    form = WithdrawForm()
    if not form.validate_on_submit():
        abort(400)
    pid = form.prolific_pid.data.strip()
    session = get_session()
    if form.confirm.data != "yes":
        n = session.scalar(select(func.count()).select_from(Participant)
                           .where(Participant.survey_id == survey_id, Participant.prolific_pid == pid))
        form.confirm.data = "yes"
        return render_template("admin/withdraw.html", survey_id=survey_id, pid=pid, n=n, form=form,
                               logout=LogoutForm())
    session.rollback()
    with writing():
        try:
            deleted = withdraw.delete_participant(session, survey_id, pid)
        except ValueError:
            deleted = 0
        session.commit()
    return redirect(url_for("admin.dashboard", survey_id=survey_id, deleted=deleted))
