"""Researcher accounts (werkzeug password hashes) and the login form (CSRF-protected by flask-wtf)."""

from __future__ import annotations

from flask import redirect, render_template, request, session, url_for
from flask_wtf import FlaskForm
from sqlalchemy import select
from sqlalchemy.orm import Session
from werkzeug.security import check_password_hash, generate_password_hash
from wtforms import PasswordField, StringField
from wtforms.validators import DataRequired, Length

from server.admin import bp
from server.db import reading
from server.models import Researcher

# A constant hash to compare against when the user does not exist, so both failures take the same time.
_DUMMY_HASH = generate_password_hash("not-a-password")


class LoginForm(FlaskForm):
    username = StringField("Username", validators=[DataRequired(), Length(max=80)])
    password = PasswordField("Password", validators=[DataRequired(), Length(max=256)])


class LogoutForm(FlaskForm):
    pass


def create_researcher(session: Session, username: str, password: str, exist_ok: bool = False) -> bool:
    """Add an account; True when created, False when it existed and ``exist_ok`` (its password is kept)."""
    if not username or len(username) > 80:
        raise ValueError("--username must be 1 to 80 characters")
    if len(password) < 8:
        raise ValueError("--password must be at least 8 characters")
    password_hash = generate_password_hash(password)  # slow (scrypt): before the transaction takes the lock
    existing = session.scalars(select(Researcher).where(Researcher.username == username)).first()
    if existing is not None:
        if exist_ok:
            return False
        raise ValueError(f"--username: researcher {username!r} already exists (pass --exist-ok to accept that)")
    session.add(Researcher(username=username, password_hash=password_hash))
    session.commit()
    return True


def _safe_next(target: str | None) -> str:
    # Only redirect inside /admin: never to another site named in the query string.
    if target and target.startswith("/admin") and not target.startswith("//"):
        return target
    return url_for("admin.surveys")


@bp.route("/login", methods=["GET", "POST"])
def login():  # type: ignore[no-untyped-def]
    form = LoginForm()
    error = None
    if form.validate_on_submit():
        with reading() as db:
            user = db.execute(select(Researcher.id, Researcher.password_hash)
                              .where(Researcher.username == form.username.data)).first()
        # The slow part (scrypt) runs with no transaction open: on SQLite a guesser must not hold the write lock.
        ok = check_password_hash(user.password_hash if user else _DUMMY_HASH, form.password.data or "")
        if user is not None and ok:
            session.clear()
            session["researcher_id"] = user.id
            return redirect(_safe_next(request.args.get("next")))
        error = "Unknown username or wrong password."
    elif request.method == "POST":
        error = "The form was incomplete or expired; try again."
    status = 401 if error else 200
    return render_template("admin/login.html", form=form, error=error, logout=LogoutForm()), status


@bp.post("/logout")
def logout():  # type: ignore[no-untyped-def]
    form = LogoutForm()
    if form.validate_on_submit():
        session.clear()
    return redirect(url_for("admin.login"))
