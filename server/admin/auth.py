"""Researcher accounts (werkzeug password hashes) and the login form (CSRF-protected by flask-wtf)."""

from __future__ import annotations

from flask import current_app, g, redirect, render_template, request, session, url_for
from flask_wtf import FlaskForm
from sqlalchemy import select
from sqlalchemy.orm import Session
from werkzeug.security import check_password_hash, generate_password_hash
from wtforms import PasswordField, StringField
from wtforms.validators import DataRequired, Length

from server.admin.blueprint import bp
from server.admin.passwords import DEMO_ENV, demo_mode, weakness
from server.db import get_session, reading
from server.models import Researcher

# A constant hash to compare against when the user does not exist, so both failures take the same time.
_DUMMY_HASH = generate_password_hash("not-a-password")


class LoginForm(FlaskForm):
    username = StringField("Username", validators=[DataRequired(), Length(max=80)])
    password = PasswordField("Password", validators=[DataRequired(), Length(max=256)])


class LogoutForm(FlaskForm):
    pass


def check_password(username: str, password: str, allow_weak: bool) -> None:
    """ValueError naming ``--password`` and why, when it is too weak for a server and weak ones are not allowed."""
    if len(password) < 8:
        raise ValueError("--password must be at least 8 characters")
    why = weakness(password, username)
    if why and not allow_weak:
        raise ValueError(f"--password is too weak: {why}. Weak passwords are allowed only for a local demo "
                         f"({DEMO_ENV}=1), never on a server others can reach")


def create_researcher(session: Session, username: str, password: str, exist_ok: bool = False,
                      allow_weak: bool | None = None) -> bool:
    """Add an account; True when created, False when it existed and ``exist_ok`` (its password is kept).

    ``allow_weak`` defaults to the demo setting (``JITTERLAB_DEMO=1``); otherwise the password must pass
    :func:`server.admin.passwords.weakness`.
    """
    if not username or len(username) > 80:
        raise ValueError("--username must be 1 to 80 characters")
    check_password(username, password, demo_mode() if allow_weak is None else allow_weak)
    password_hash = generate_password_hash(password)  # slow (scrypt): before the transaction takes the lock
    existing = session.scalars(select(Researcher).where(Researcher.username == username)).first()
    if existing is not None:
        if exist_ok:
            return False
        raise ValueError(f"--username: researcher {username!r} already exists (pass --exist-ok to accept that)")
    session.add(Researcher(username=username, password_hash=password_hash))
    session.commit()
    return True


def set_password(session: Session, username: str, password: str, allow_weak: bool | None = None) -> None:
    """Give ``username`` a new password (checked as in :func:`create_researcher`)."""
    check_password(username, password, demo_mode() if allow_weak is None else allow_weak)
    password_hash = generate_password_hash(password)  # before the transaction takes the lock
    user = session.scalars(select(Researcher).where(Researcher.username == username)).first()
    if user is None:
        raise ValueError(f"--username: no researcher {username!r}")
    user.password_hash = password_hash
    user.session_version += 1  # every session of the account ends
    session.commit()


def _safe_next(target: str | None) -> str:
    # Only redirect inside /admin: never to another site named in the query string.
    if target and target.startswith("/admin") and not target.startswith("//"):
        return target
    return url_for("admin.surveys")


@bp.route("/login", methods=["GET", "POST"])
def login():
    form = LoginForm()
    error = None
    if form.validate_on_submit():
        with reading() as db:
            user = db.execute(select(Researcher.id, Researcher.password_hash, Researcher.session_version)
                              .where(Researcher.username == form.username.data)).first()
        # The slow part (scrypt) runs with no transaction open: on SQLite a guesser must not hold the write lock.
        ok = check_password_hash(user.password_hash if user else _DUMMY_HASH, form.password.data or "")
        if user is not None and ok and not demo_mode(current_app.config) and weakness(form.password.data or "",
                                                                                   form.username.data or ""):
            # The right password, but one a guesser would find (the demo's admin / jitterlab on a real server).
            error = ("This account's password is too weak for a server that is not in demo mode; set a strong one "
                     "with `jitterlab admin passwd --username NAME`.")
            return render_template("admin/login.html", form=form, error=error, logout=LogoutForm()), 403
        if user is not None and ok:
            session.clear()
            session["researcher_id"] = user.id
            session["session_version"] = user.session_version
            return redirect(_safe_next(request.args.get("next")))
        error = "Unknown username or wrong password."
    elif request.method == "POST":
        error = "The form was incomplete or expired; try again."
    status = 401 if error else 200
    return render_template("admin/login.html", form=form, error=error, logout=LogoutForm()), status


@bp.post("/logout")
def logout():
    form = LogoutForm()
    if form.validate_on_submit():
        if g.researcher is not None:
            # Ends every session of this researcher, not just this browser's: a copied cookie stops working too.
            g.researcher.session_version += 1
            get_session().commit()
        session.clear()
    return redirect(url_for("admin.login"))
